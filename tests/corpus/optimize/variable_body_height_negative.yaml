vehicle: ../vehicle_ok.yaml
variables:
  body.height: {low: -1 mm, high: 20 mm}
objective: {minimize: hover_power_W}
