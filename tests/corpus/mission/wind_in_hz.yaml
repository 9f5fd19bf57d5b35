vehicle: ../vehicle_ok.yaml
duration: 0.05 s
environment: {wind: [0, 1 Hz, 0]}
