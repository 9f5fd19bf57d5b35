vehicle: ../vehicle_ok.yaml
design: lhs
seed: abc
parameters: {mass: {low: 80 mg, high: 100 mg}}
