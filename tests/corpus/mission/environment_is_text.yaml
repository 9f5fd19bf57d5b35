vehicle: ../vehicle_ok.yaml
duration: 0.05 s
environment: windy
