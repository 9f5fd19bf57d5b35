# Manufacturing tolerances of the paper vehicle, flown on the paper mission with ONE controller:
# designed once for the nominal vehicle (fly_design: nominal) and flown by 64 vehicles drawn
# within their tolerances, each in a 0.2 m/s draught from its own random horizontal direction
# and with its own draw of sensor noise (0.1 mm, 0.2 deg: paper_mission_draught.yaml). statistics.csv and summary.json give the share of the flights ok,
# degraded and diverged and the percentiles of their tracking errors; tracking_errors.png draws
# the distribution of the largest errors with the mission's tolerance.
name: tolerance-study
vehicle: paper_vehicle.yaml
design: monte_carlo
samples: 12
seed: 19
fly_design: nominal
parameters:
  mass: {low: 81 mg, high: 99 mg}                    # +-10 %
  inertia_scale: {low: 0.8, high: 1.2}               # +-20 % on every principal moment
  cg.x: {low: -0.2 mm, high: 0.2 mm}                 # centre of mass within +-0.2 mm
  cg.y: {low: -0.2 mm, high: 0.2 mm}
  cg.z: {low: -0.2 mm, high: 0.2 mm}
  wing.chord: {low: 3.88 mm, high: 4.12 mm}          # the right wing: +-3 %
  wing.length: {low: 14.55 mm, high: 15.45 mm}
  wing_left.chord: {low: 3.88 mm, high: 4.12 mm}     # the left wing, independently: +-3 %
  wing_left.length: {low: 14.55 mm, high: 15.45 mm}
  fly.wind_heading: {low: 0 deg, high: 360 deg}      # the draught's direction, uniform
  fly.seed: {low: 0, high: 1000000}                  # each flight's own sensor noise
metrics: [{fly: paper_mission_draught.yaml}]
