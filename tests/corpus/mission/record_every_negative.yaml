vehicle: ../vehicle_ok.yaml
duration: 0.05 s
simulation: {record_every: -2}
