vehicle: ../vehicle_ok.yaml
parameters: {body.height: {values: [10 kg, 20 kg]}}
