vehicle: ../vehicle_ok.yaml
duration: 0.05 s
initial: {position: [0, 0, 0, 0]}
