vehicle: ../vehicle_ok.yaml
variables:
  wing.length: {low: 10 mm, high: 20 mm}
objective: {minimize: hover_power_W}
constraints:
  - {metric: hover_frequency_hz, max: .inf}
