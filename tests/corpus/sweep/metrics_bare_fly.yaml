vehicle: ../vehicle_ok.yaml
metrics: [fly]
parameters: {mass: {values: [80 mg, 90 mg]}}
