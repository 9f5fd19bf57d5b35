vehicle: ../vehicle_ok.yaml
variables:
  wing.length: {low: 10 mm, high: 20 mm}
objective: {minimise: hover_power_W}
