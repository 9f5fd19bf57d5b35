vehicle: vehicle_is_itself.yaml
duration: 0.05 s
