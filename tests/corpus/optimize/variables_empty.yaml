vehicle: ../vehicle_ok.yaml
variables: {}
objective: {minimize: hover_power_W}
