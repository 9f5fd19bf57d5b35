vehicle: ../vehicle_ok.yaml
duration: 0.05 s
sensors: {rate_noise: 5 deg/s, delay_cycles: 1.5}
