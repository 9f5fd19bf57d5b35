vehicle: ../vehicle_ok.yaml
duration: 0.05 s
initial: {attitude_deg: [0, 2 rad, 0]}
