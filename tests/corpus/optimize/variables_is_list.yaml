vehicle: ../vehicle_ok.yaml
variables: [wing.length]
objective: {minimize: hover_power_W}
