vehicle: ../vehicle_ok.yaml
parameters: {mass: {values: [.nan]}}
