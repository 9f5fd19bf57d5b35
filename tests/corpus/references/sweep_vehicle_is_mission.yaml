vehicle: ../mission/model_magic.yaml
parameters: {mass: {values: [80 mg, 90 mg]}}
