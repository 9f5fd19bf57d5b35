vehicle: ../vehicle_ok.yaml
parameters:
  mass: {start: 80 mg, stop: 100 mg, num: 100}
  wing.chord: {start: 3 mm, stop: 5 mm, num: 100}
  wing.length: {start: 12 mm, stop: 18 mm, num: 100}
  wing.alpha: {start: 30 deg, stop: 60 deg, num: 100}
