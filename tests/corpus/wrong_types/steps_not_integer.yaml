vehicle: ../vehicle_ok.yaml
duration: 1 s
simulation: {steps_per_cycle: 48.5}
