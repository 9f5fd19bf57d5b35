vehicle: ../vehicle_ok.yaml
parameters: {mass: {values: [80 mg, 90 mg]}}
plots: hover_power_W
