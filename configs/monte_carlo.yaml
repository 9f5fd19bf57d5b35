# Monte Carlo over manufacturing uncertainty: mass and wing-root position, each design flown on
# the closed-loop hover mission with the truth model (a few seconds per design).
name: monte-carlo
vehicle: paper_vehicle.yaml
design: lhs
samples: 16
seed: 7
parameters:
  mass: {distribution: normal, mean: 90 mg, std: 3 mg}
  wing_root.x: {distribution: normal, mean: 2 mm, std: 0.2 mm}
  wing_root.z: {distribution: normal, mean: 0 mm, std: 0.1 mm}
metrics: [derivatives, rank, {fly: hover_short.yaml}]
