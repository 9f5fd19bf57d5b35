vehicle: ../vehicle_ok.yaml
design: lhs
samples: 1000000000000
parameters: {mass: {low: 80 mg, high: 100 mg}}
