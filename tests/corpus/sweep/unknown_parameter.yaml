vehicle: ../vehicle_ok.yaml
parameters: {wing.span: {values: [10 mm]}}
