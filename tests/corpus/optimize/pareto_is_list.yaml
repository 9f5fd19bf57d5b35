vehicle: ../vehicle_ok.yaml
variables: {wing.length: {low: 10 mm, high: 20 mm}}
pareto: [hover_power_W, kL]
