vehicle: ../vehicle_ok.yaml
duration: 0.05 s
initial: {velocity: [0, 0, 2 m/s]}
simulation: {max_speed: 1 m/s}
