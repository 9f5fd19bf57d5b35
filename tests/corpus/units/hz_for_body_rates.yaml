vehicle: ../vehicle_ok.yaml
duration: 0.05 s
initial: {rates: [10 Hz, 0, 0]}
