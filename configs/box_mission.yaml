# Another mission of the paper's kind: a climb, a square at constant altitude with a heading
# turn at every corner, and a descent back over the start.
name: box-mission
vehicle: paper_vehicle.yaml
duration: 14 s
waypoints:
  - {time: 0 s, position: [0 mm, 0 mm, 0 mm]}
  - {time: 2 s, position: [30 mm, 0 mm, 0 mm]}
  - {time: 4.5 s, position: [30 mm, 0 mm, 40 mm]}
  - {time: 7 s, position: [30 mm, 40 mm, 40 mm]}
  - {time: 9.5 s, position: [30 mm, 40 mm, 0 mm]}
  - {time: 12 s, position: [0 mm, 0 mm, 0 mm]}
controller: {type: wingbeat, allocation: hover}
simulation: {model: truth, blade_elements: 12, steps_per_cycle: 48}
