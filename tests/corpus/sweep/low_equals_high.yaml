vehicle: ../vehicle_ok.yaml
design: lhs
parameters: {mass: {low: 90 mg, high: 90 mg}}
