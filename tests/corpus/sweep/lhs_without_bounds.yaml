vehicle: ../vehicle_ok.yaml
design: lhs
parameters: {mass: {}}
