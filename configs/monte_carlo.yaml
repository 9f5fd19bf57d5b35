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
plots: [hover_frequency_hz, dMy_deta_persistent, condition_number_scaled_bias, attainable_My_Nm,
        fly_max_position_error_m, fly_max_attitude_error_deg]   # the figures' metrics (default: each metric's key columns)
