# The least hover power for the paper's 90 mg vehicle with a wingbeat of at least 110 Hz:
# wing span and chord within their bounds, everything else as in Table 2 (closed forms; about
# a second). `flapcli optimize configs/min_power.yaml` writes optimum.yaml, a vehicle file.
name: min-power
vehicle: paper_vehicle.yaml
variables:                      # dotted paths into the vehicle, as in sweeps, with bounds
  wing.length: {low: 10 mm, high: 20 mm}
  wing.chord: {low: 3 mm, high: 6 mm}
objective: {minimize: hover_power_W}          # or {maximize: METRIC}; any sweep metric
constraints:
  - {metric: hover_frequency_hz, min: 110}    # min and/or max, in the metric's unit
method: auto                   # auto | slsqp | differential_evolution
seed: 1
