vehicle: ../vehicle_ok.yaml
duration: 0.05 s
initial: {velocity: [15 m/s, 15 m/s, 0]}
