vehicle: ../vehicle_ok.yaml
fly_design: nominl
parameters: {mass: {values: [80 mg, 90 mg]}}
