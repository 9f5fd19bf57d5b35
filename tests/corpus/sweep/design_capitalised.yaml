vehicle: ../vehicle_ok.yaml
design: Sobol
parameters: {mass: {low: 80 mg, high: 100 mg}, wing.chord: {low: 3 mm, high: 5 mm}}
