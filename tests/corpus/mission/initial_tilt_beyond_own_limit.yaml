vehicle: ../vehicle_ok.yaml
duration: 0.05 s
initial: {attitude_deg: [0, 30, 0]}
simulation: {max_tilt_deg: 20}
