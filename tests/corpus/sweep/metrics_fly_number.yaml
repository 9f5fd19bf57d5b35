vehicle: ../vehicle_ok.yaml
metrics: [{fly: 5}]
parameters: {mass: {values: [80 mg, 90 mg]}}
