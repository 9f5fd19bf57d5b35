vehicle: ../vehicle_ok.yaml
parameters: {wing.lenght: {values: [12 mm, 15 mm]}}
