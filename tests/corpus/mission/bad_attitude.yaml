vehicle: ../vehicle_ok.yaml
duration: 1 s
initial: {attitude_deg: [0, 0]}
