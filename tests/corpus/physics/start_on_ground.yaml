vehicle: ../vehicle_ok.yaml
duration: 0.05 s
initial: {position: [-0.5 m, 0 m, 0 m]}
simulation: {ground_altitude: -0.5 m}
