vehicle: ../vehicle_ok.yaml
design: sobol
samples: 64
parameters:
  mass: {}
  wing.chord: {low: 3 mm, high: 5 mm}
