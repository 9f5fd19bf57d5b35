vehicle: ../vehicle_ok.yaml
parameters: {mass: {values: [80 mg, 90 mg]}}
metrics: [{fly: m.yaml, extra: 1}]
