vehicle: ../vehicle_ok.yaml
duration: 0.05 s
waypoints: [0 s]
