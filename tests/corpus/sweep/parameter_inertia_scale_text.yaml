vehicle: ../vehicle_ok.yaml
parameters: {inertia_scale: {values: [big]}}
