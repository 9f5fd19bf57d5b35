vehicle: ../vehicle_ok.yaml
batch_size: 200000
parameters: {mass: {values: [80 mg, 90 mg]}}
