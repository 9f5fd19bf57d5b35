vehicle: ../vehicle_ok.yaml
design: lhs
parameters: {mass: {distribution: poisson, mean: 90 mg, std: 3 mg}}
