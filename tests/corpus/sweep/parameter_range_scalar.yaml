vehicle: ../vehicle_ok.yaml
parameters: {mass: 90 mg}
