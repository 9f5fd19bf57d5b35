vehicle: ../vehicle_ok.yaml
variables:
  wing.alpha: {low: 30 deg, high: 95 deg}
objective: {minimize: hover_power_W}
