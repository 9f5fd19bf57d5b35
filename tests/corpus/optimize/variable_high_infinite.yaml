vehicle: ../vehicle_ok.yaml
variables: {wing.length: {low: 10 mm, high: .inf}}
objective: {minimize: hover_power_W}
