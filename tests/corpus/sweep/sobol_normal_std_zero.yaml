vehicle: ../vehicle_ok.yaml
design: sobol
samples: 64
parameters: {mass: {distribution: normal, mean: 90 mg, std: 0 mg}, wing.chord: {low: 3 mm, high: 5 mm}}
