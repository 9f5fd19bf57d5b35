vehicle: ../vehicle_ok.yaml
batch_size: big
parameters: {mass: {values: [80 mg, 90 mg]}}
