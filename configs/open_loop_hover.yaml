# Open-loop hover at the trim frequency: the vehicle is unstable open loop (MODEL.md), so the
# flight is short. Starts on the periodic orbit (initial.on_orbit, default true).
name: open-loop-hover
vehicle: paper_vehicle.yaml
duration: 0.25 s
initial: {position: [0 mm, 0 mm, 0 mm], attitude_deg: [0, 0, 0], velocity: [0, 0, 0]}
controller: {type: open_loop}      # trim: omega0 on both wings, no split cycle, no bias
simulation: {model: truth, blade_elements: 12, steps_per_cycle: 48}
