vehicle: ../vehicle_ok.yaml
design: lhs
parameters: {mass: {distribution: normal, mean: 90 mg, std: -3 mg}}
