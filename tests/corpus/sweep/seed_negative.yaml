vehicle: ../vehicle_ok.yaml
design: lhs
seed: -1
parameters: {mass: {low: 80 mg, high: 100 mg}}
