vehicle: ../vehicle_ok.yaml
design: sobol
samples: 64
parameters: {mass: {low: 80 mg, high: 100 mg}}
