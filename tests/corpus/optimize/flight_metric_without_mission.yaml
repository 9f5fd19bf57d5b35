vehicle: ../vehicle_ok.yaml
variables:
  wing.length: {low: 10 mm, high: 20 mm}
objective: {minimize: hover_power_W}
constraints:
  - {metric: fly_max_position_error_m, max: 0.001}
