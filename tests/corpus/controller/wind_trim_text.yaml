vehicle: ../vehicle_ok.yaml
duration: 0.5 s
waypoints:
  - {time: 0 s, position: [0 mm, 0 mm, 0 mm]}
controller: {type: wingbeat, feedback: {wind_trim: maybe}}
