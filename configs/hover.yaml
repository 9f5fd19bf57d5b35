# Closed-loop hover at the origin with the per-wingbeat controller (truth model).
name: hover
vehicle: paper_vehicle.yaml
duration: 4 s
waypoints:
  - {time: 0 s, position: [0 mm, 0 mm, 0 mm]}
controller: {type: wingbeat, allocation: hover}
simulation: {model: truth, blade_elements: 12, steps_per_cycle: 48}
