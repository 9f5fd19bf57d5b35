vehicle: ../vehicle_ok.yaml
variables:
  wing.length: {low: 10 mm, high: 20 mm}
constraints:
  - {metric: hover_frequency_hz, min: 110}
