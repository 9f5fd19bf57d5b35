vehicle: ../vehicle_ok.yaml
parameters: {mass: {start: 80 mg, stop: 90 mg, num: 0}}
