vehicle: ../vehicle_ok.yaml
parameters: {mass: {start: 80 mg, num: 5}}
