# A 2 s closed-loop hover (the Monte Carlo sweep flies it for every design).
name: hover-short
vehicle: paper_vehicle.yaml
duration: 2 s
waypoints:
  - {time: 0 s, position: [0 mm, 0 mm, 0 mm]}
controller: {type: wingbeat, allocation: hover}
simulation: {model: truth, blade_elements: 12, steps_per_cycle: 48}
