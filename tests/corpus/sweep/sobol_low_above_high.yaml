vehicle: ../vehicle_ok.yaml
design: sobol
samples: 64
parameters: {mass: {values: [80 mg, 90 mg]}, wing.chord: {low: 5 mm, high: 3 mm}}
