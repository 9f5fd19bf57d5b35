vehicle: ../vehicle_ok.yaml
duration: 0.05 s
environment:
  wind: [0, 0.3 m/s, 0]
  turbulance: {intensity: 0.1 m/s, length_scale: 0.1 m}
