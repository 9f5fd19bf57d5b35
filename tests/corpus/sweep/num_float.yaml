vehicle: ../vehicle_ok.yaml
parameters: {mass: {start: 80 mg, stop: 100 mg, num: 1e6}}
