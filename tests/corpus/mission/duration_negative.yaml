vehicle: ../vehicle_ok.yaml
duration: -1 s
