vehicle: ../vehicle_ok.yaml
duration: 0.05 s
initial: {rates: [1 mm, 0, 0]}
