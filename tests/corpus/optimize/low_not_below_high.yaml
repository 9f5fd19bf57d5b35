vehicle: ../vehicle_ok.yaml
variables:
  wing.chord: {low: 6 mm, high: 3 mm}
objective: {minimize: hover_power_W}
