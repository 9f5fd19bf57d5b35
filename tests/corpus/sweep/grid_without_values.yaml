vehicle: ../vehicle_ok.yaml
design: grid
parameters: {mass: {low: 80 mg, high: 100 mg}}
