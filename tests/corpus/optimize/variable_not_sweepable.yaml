vehicle: ../vehicle_ok.yaml
variables: {inertia: {low: 1e-9, high: 2e-9}}
objective: {minimize: hover_power_W}
