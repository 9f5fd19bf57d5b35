vehicle: ../vehicle_ok.yaml
duration: 2001-12-14
