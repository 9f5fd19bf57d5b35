vehicle: ../vehicle_ok.yaml
duration: 0.05 s
sensors: {rate_noise: 1 m}
