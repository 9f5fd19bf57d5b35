vehicle: ../vehicle_ok.yaml
variables:
  wing.length: {values: [10 mm, 20 mm]}
objective: {minimize: hover_power_W}
