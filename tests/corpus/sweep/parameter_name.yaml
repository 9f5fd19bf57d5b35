vehicle: ../vehicle_ok.yaml
parameters: {name: {values: [a, b]}}
