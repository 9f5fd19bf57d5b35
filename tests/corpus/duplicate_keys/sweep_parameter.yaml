vehicle: ../vehicle_ok.yaml
parameters:
  mass: {values: [80 mg]}
  mass: {values: [90 mg]}
