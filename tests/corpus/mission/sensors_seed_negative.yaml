vehicle: ../vehicle_ok.yaml
duration: 0.05 s
sensors: {seed: -1}
