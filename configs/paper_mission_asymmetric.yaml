# The paper mission flown by the asymmetric vehicle (left chord -3 %, CG 0.2 mm along z).
# The paper's Sec. VII flight (Fig. 6 is missing from the transcription; legs chosen here):
#   0 -> 1: roll about body x to face +Y while translating 40 mm along Y;
#   1 -> 2: heading back to +Z, climbing 20 mm while moving 40 mm along Z;
#   2 -> 3: constant altitude, 40 mm along +Z;
#   3 -> 4: constant altitude, 40 mm along -Y (heading turns to face -Y);
#   4 -> 5: descend 20 mm to the final waypoint, then hold.
# Legs of about three body lengths (the body is 14 mm tall).
name: paper-mission-asymmetric
vehicle: paper_vehicle_asymmetric.yaml
duration: 14 s
waypoints:
  - {time: 0 s, position: [0 mm, 0 mm, 0 mm]}
  - {time: 3 s, position: [0 mm, 40 mm, 0 mm]}
  - {time: 6 s, position: [20 mm, 40 mm, 40 mm]}
  - {time: 8 s, position: [20 mm, 40 mm, 80 mm]}
  - {time: 10.5 s, position: [20 mm, 0 mm, 80 mm]}
  - {time: 12.5 s, position: [0 mm, 0 mm, 80 mm]}
controller: {type: wingbeat, allocation: hover}
simulation: {model: truth, blade_elements: 12, steps_per_cycle: 48}
