vehicle: ../optimize/unknown_method.yaml
parameters: {mass: {values: [80 mg]}}
