vehicle: ../vehicle_ok.yaml
duration: 601 s
