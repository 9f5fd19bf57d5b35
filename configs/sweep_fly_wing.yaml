# Wing length from 11 to 20 mm on the paper vehicle (hover 183 to 80 Hz), each design flown on
# the closed-loop hover mission with the truth model: fly_status, errors, limit_cycle_ratio.
name: sweep-fly-wing
vehicle: paper_vehicle.yaml
design: grid
parameters:
  wing.length: {start: 11 mm, stop: 20 mm, num: 10}
metrics: [derivatives, {fly: hover.yaml}]
