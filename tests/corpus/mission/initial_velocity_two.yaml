vehicle: ../vehicle_ok.yaml
duration: 0.05 s
initial: {velocity: [0, 0]}
