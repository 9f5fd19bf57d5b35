vehicle: ../vehicle_ok.yaml
design: random
samples: 8.5
parameters: {mass: {low: 80 mg, high: 90 mg}}
