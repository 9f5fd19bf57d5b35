vehicle: ../vehicle_ok.yaml
metrics: derivatives
parameters: {mass: {values: [80 mg, 90 mg]}}
