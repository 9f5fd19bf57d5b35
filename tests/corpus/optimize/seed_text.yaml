vehicle: ../vehicle_ok.yaml
variables:
  wing.length: {low: 10 mm, high: 20 mm}
objective: {minimize: hover_power_W}
seed: forty-two
