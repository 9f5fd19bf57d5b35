vehicle: ../vehicle_ok.yaml
duration: 0.05 s
initial: {velocity: [100 km/h, 0, 0]}
