vehicle: ../vehicle_ok.yaml
design: lhs
samples: 1e12
parameters: {mass: {low: 80 mg, high: 100 mg}}
