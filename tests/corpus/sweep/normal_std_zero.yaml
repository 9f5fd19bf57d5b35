vehicle: ../vehicle_ok.yaml
design: random
parameters: {mass: {distribution: normal, mean: 90 mg, std: 0 mg}}
