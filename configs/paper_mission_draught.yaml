# The paper mission (paper_mission.yaml) in a draught, read through noisy sensors: a steady
# 0.2 m/s horizontal wind (along +Z here; the tolerance study turns it to a random heading per
# flight with fly.wind_heading) that the controller does not know (wind_trim: false), and
# motion-capture noise of 0.1 mm on the position and 0.2 deg on the attitude (filtered).
name: paper-mission-draught
vehicle: paper_vehicle.yaml
duration: 14 s
waypoints:
  - {time: 0 s, position: [0 mm, 0 mm, 0 mm]}
  - {time: 3 s, position: [0 mm, 40 mm, 0 mm]}
  - {time: 6 s, position: [20 mm, 40 mm, 40 mm]}
  - {time: 8 s, position: [20 mm, 40 mm, 80 mm]}
  - {time: 10.5 s, position: [20 mm, 0 mm, 80 mm]}
  - {time: 12.5 s, position: [0 mm, 0 mm, 80 mm]}
controller: {type: wingbeat, allocation: hover, feedback: {wind_trim: false}}
simulation: {model: truth, blade_elements: 12, steps_per_cycle: 48}
environment:
  wind: [0 m/s, 0 m/s, 0.2 m/s]
sensors: {position_noise: 0.1 mm, attitude_noise: 0.2 deg, seed: 1}
