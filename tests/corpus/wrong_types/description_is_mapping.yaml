# The vehicle of the paper's Table 2 (Oppenheimer, Doman, Sigthorsson, JGCD 2011).
name: paper-2011
mass: 90 mg
body: {height: 14 mm, width: 8 mm, depth: 3 mm}   # x, y, z extents; CG at the centre
wing:
  chord: 4 mm          # c, constant out to taper_start
  taper_start: 3 mm    # b
  length: 15 mm        # R
  alpha: 45 deg        # chord to stroke plane, set by the passive hinge
wing_root: {x: 2 mm, y: 4 mm, z: 0 mm}   # right root from the CG; the left is mirrored in y
air_density: 1.225 kg/m^3
gravity: 9.81 m/s^2
description: {a: 1}
limits:                 # actuator limits (allocation, attainable wrench, controllers)
  delta_max_fraction: 0.15    # |delta| <= 0.15 omega (sigma is singular at omega/2)
  omega_range_fraction: 0.3   # omega within omega0 * (1 -/+ 0.3)
  eta_max: 10 deg             # |bias|
