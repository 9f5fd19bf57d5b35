vehicle: ../vehicle_ok.yaml
duration: 0.05 s
initial: {attitude_deg: [0, 100, 0], velocity: [0, 25 m/s, 0]}
