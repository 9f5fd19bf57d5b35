vehicle: ../vehicle_ok.yaml
variables:
  wing.length: {low: 10 mm, high: 20 mm}
pareto:
  objectives: [{minimize: hover_power_W}, {maximize: hover_power_W}]
