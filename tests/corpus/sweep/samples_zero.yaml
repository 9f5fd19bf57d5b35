vehicle: ../vehicle_ok.yaml
design: lhs
samples: 0
parameters: {mass: {low: 80 mg, high: 90 mg}}
