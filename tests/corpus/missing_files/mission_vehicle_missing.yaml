vehicle: no_such_vehicle.yaml
duration: 1 s
