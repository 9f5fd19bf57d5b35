vehicle: ../vehicle_ok.yaml
duration: .nan
