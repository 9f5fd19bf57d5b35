vehicle: ../vehicle_ok.yaml
duration: 4 s
waypoints:
  - {time: 0 s, position: [0, 0, 0]}
  - {time: 2 s, position: [0, 1 mm, 0]}
  - {time: 1 s, position: [0, 2 mm, 0]}
