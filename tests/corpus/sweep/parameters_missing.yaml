vehicle: ../vehicle_ok.yaml
design: grid
