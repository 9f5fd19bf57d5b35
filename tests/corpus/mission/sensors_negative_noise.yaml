vehicle: ../vehicle_ok.yaml
duration: 0.05 s
sensors: {position_noise: -0.1 mm, seed: 1}
