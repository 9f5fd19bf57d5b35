vehicle: ../vehicle_ok.yaml
metrics: [derivatives, {fly: missing.yaml}]
parameters: {mass: {values: [80 mg, 90 mg]}}
