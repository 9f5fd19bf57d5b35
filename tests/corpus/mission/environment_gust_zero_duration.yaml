vehicle: ../vehicle_ok.yaml
duration: 0.05 s
environment:
  gusts:
    - {start: 2 s, duration: 0 s, velocity: [0, 0, 0.5 m/s]}
