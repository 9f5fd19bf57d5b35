vehicle: ../vehicle_ok.yaml
design: lhs
samples: 8
parameters: {mass: {distribution: gaussian, mean: 90 mg, std: 1 mg}}
