vehicle: ../mission/duration_negative.yaml
duration: 0.05 s
