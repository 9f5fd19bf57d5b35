# The paper's Sec. VII leg sequence (configs/paper_mission.yaml) scaled 12.5 times: legs of
# about 0.5 m flown in about 2 s each (minimum-jerk legs peak at 1.875 x length / time, about
# 0.47 m/s), the climb and the descent 0.25 m. The heading turns to face each horizontal leg.
#   0 -> 1: roll about body x to face +Y while translating 0.5 m along Y;
#   1 -> 2: heading back to +Z, climbing 0.25 m while moving 0.5 m along Z;
#   2 -> 3: constant altitude, 0.5 m along +Z;
#   3 -> 4: constant altitude, 0.5 m along -Y (heading turns to face -Y);
#   4 -> 5: descend 0.25 m to the final waypoint, then hold.
name: fast-mission
vehicle: paper_vehicle.yaml
duration: 12 s
waypoints:
  - {time: 0 s, position: [0 mm, 0 mm, 0 mm]}
  - {time: 2 s, position: [0 mm, 500 mm, 0 mm]}
  - {time: 4.2 s, position: [250 mm, 500 mm, 500 mm]}
  - {time: 6.2 s, position: [250 mm, 500 mm, 1000 mm]}
  - {time: 8.2 s, position: [250 mm, 0 mm, 1000 mm]}
  - {time: 9.8 s, position: [0 mm, 0 mm, 1000 mm]}
controller: {type: wingbeat, allocation: hover}
simulation: {model: truth, blade_elements: 12, steps_per_cycle: 48}
