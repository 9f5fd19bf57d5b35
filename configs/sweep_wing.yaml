# Wing length x chord grid about the paper vehicle: hover frequency, control authority and
# conditioning of each actuation scheme, hover power (closed forms; thousands of designs per second).
name: sweep-wing
vehicle: paper_vehicle.yaml
design: grid
parameters:
  wing.length: {start: 10 mm, stop: 20 mm, num: 21}
  wing.chord: {start: 3 mm, stop: 5 mm, num: 11}
metrics: [derivatives, rank, power]
