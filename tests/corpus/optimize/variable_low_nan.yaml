vehicle: ../vehicle_ok.yaml
variables:
  wing.length: {low: .nan, high: 20 mm}
objective: {minimize: hover_power_W}
