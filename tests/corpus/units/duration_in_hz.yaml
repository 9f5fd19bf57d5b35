vehicle: ../vehicle_ok.yaml
duration: 10 Hz
