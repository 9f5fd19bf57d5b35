vehicle: ../vehicle_ok.yaml
parameters: {mass: {values: [90 mg]}}
workers: 4
