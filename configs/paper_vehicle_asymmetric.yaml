# The paper's Table 2 vehicle as it might come off the bench: the left wing's chord 3 % short
# and the centre of mass 0.2 mm aft along body z (docs/guides/asymmetric-vehicles.md).
name: paper-2011-asymmetric
mass: 90 mg
body: {height: 14 mm, width: 8 mm, depth: 3 mm}   # x, y, z extents
wing:
  chord: 4 mm
  taper_start: 3 mm
  length: 15 mm
  alpha: 45 deg
wing_root: {x: 2 mm, y: 4 mm, z: 0 mm}   # right root from the box centre; the left mirrored
wing_left: {chord: 3.88 mm}              # the left wing: only its chord differs
cg: {x: 0 mm, y: 0 mm, z: 0.2 mm}        # centre of mass from the box centre
air_density: 1.225 kg/m^3
gravity: 9.81 m/s^2
limits:
  delta_max_fraction: 0.15
  omega_range_fraction: 0.3
  eta_max: 10 deg
