vehicle: ../vehicle_ok.yaml
metrics: []
parameters: {mass: {values: [80 mg, 90 mg]}}
