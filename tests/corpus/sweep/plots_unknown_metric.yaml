vehicle: ../vehicle_ok.yaml
parameters: {mass: {values: [80 mg, 90 mg]}}
plots: [no_such_metric]
