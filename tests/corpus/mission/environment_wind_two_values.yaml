vehicle: ../vehicle_ok.yaml
duration: 0.05 s
environment:
  wind: [0 m/s, 0.3 m/s]
