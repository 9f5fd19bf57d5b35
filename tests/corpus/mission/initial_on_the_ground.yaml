vehicle: ../vehicle_ok.yaml
duration: 0.05 s
initial: {position: [0 mm, 0, 0]}
simulation: {ground_altitude: 0 mm}
