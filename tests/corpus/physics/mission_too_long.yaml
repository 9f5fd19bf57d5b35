vehicle: ../vehicle_ok.yaml
duration: 2 h
