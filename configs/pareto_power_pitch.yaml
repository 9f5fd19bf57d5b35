# What pitch authority costs in hover power: the front between the least power and the
# largest attainable pitching moment (bias scheme), for the paper's 90 mg vehicle with its
# wingbeat at 110 Hz or more. The epsilon-constraint method: both anchors, then the power
# minimised with the moment held at evenly spaced levels between them (pareto.csv, pareto.png).
name: pareto-power-pitch
vehicle: paper_vehicle.yaml
variables:
  wing.length: {low: 10 mm, high: 20 mm}
  wing.chord: {low: 3 mm, high: 6 mm}
constraints:
  - {metric: hover_frequency_hz, min: 110}
pareto:
  objectives: [{minimize: hover_power_W}, {maximize: attainable_My_Nm}]
  points: 7
seed: 1
