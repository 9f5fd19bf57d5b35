vehicle: ../vehicle_ok.yaml
parameters: {fly.seed: {values: [1, 2]}}
