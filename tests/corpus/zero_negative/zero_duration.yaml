vehicle: ../vehicle_ok.yaml
duration: 0 s
