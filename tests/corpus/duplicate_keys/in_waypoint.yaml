vehicle: ../vehicle_ok.yaml
duration: 1 s
waypoints:
  - {time: 0 s, position: [0, 0, 0]}
  - {time: 1 s, position: [0, 0, 0], time: 0.5 s}
