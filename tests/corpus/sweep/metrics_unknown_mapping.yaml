vehicle: ../vehicle_ok.yaml
metrics: [{fly: ../mission/duration_negative.yaml, extra: 1}]
parameters: {mass: {values: [80 mg, 90 mg]}}
