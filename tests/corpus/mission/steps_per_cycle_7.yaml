vehicle: ../vehicle_ok.yaml
duration: 0.05 s
simulation: {steps_per_cycle: 7}
