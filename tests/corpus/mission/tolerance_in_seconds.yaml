vehicle: ../vehicle_ok.yaml
duration: 1 s
waypoints:
  - {time: 0 s, position: [0 mm, 0 mm, 0 mm]}
controller: {type: wingbeat, tolerance: {position: 2 s, attitude: -5 deg}}
