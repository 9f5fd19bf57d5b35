vehicle: ../vehicle_ok.yaml
duration: 0.05 s
simulation: {max_speed: 3 s}
