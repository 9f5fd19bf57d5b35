vehicle: ../vehicle_ok.yaml
parameters: {mass: {values: [80 mg, banana]}}
