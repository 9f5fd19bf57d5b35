vehicle: ~/vehicle.yaml
duration: 0.05 s
