vehicle: ../vehicle_ok.yaml
batch_size: -1
parameters: {mass: {values: [80 mg, 90 mg]}}
