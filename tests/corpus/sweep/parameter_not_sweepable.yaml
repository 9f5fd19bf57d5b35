vehicle: ../vehicle_ok.yaml
parameters: {inertia: {values: [1e-9, 2e-9]}}
