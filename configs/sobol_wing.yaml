# Which design parameters the hover power and frequency are sensitive to: Sobol' indices
# (first order and total) over wing length, chord, hinge angle and a manufacturing spread of
# the mass. Saltelli's design: samples x (parameters + 2) = 512 x 6 = 3072 designs (closed
# forms, a few seconds); sensitivity.csv and the bar chart beside results.csv.
name: sobol-wing
vehicle: paper_vehicle.yaml
design: sobol
samples: 512                  # N, a power of two
seed: 1
parameters:
  wing.length: {low: 12 mm, high: 18 mm}
  wing.chord: {low: 3 mm, high: 5 mm}
  wing.alpha: {low: 35 deg, high: 55 deg}
  mass: {distribution: normal, mean: 90 mg, std: 5 mg}
metrics: [derivatives, rank, power]
plots: [hover_power_W, hover_frequency_hz, reynolds_number]   # the metrics of scatter.png
