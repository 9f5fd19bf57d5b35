vehicle: ../vehicle_ok.yaml
design: sobol
parameters: {mass: {values: [80 mg, 90 mg]}}
