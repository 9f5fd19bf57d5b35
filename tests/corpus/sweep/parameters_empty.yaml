vehicle: ../vehicle_ok.yaml
parameters: {}
