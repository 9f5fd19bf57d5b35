vehicle: ../sweep/zero_samples.yaml
duration: 0.05 s
