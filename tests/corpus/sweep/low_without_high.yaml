vehicle: ../vehicle_ok.yaml
design: lhs
parameters: {mass: {low: 80 mg}}
