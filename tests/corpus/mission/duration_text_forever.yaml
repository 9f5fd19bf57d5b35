vehicle: ../vehicle_ok.yaml
duration: forever
