vehicle: ../vehicle_ok.yaml
design: random
parameters: {mass: {low: 100 mg, high: 80 mg}}
