vehicle: ../vehicle_ok.yaml
duration: 600 s
simulation: {steps_per_cycle: 4000}
