vehicle: ../optimize/unknown_method.yaml
duration: 0.05 s
