vehicle: ../vehicle_ok.yaml
duration: 0.05 s
environment:
  gusts:
    - {start: 2 s, duration: 50 ms, velocity: [0, 0, 0.5 m/s], shape: sine}
