vehicle: ../vehicle_ok.yaml
duration: 2 m
