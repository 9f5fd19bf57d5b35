vehicle: ../vehicle_ok.yaml
variables: {wing.length: {low: 10 mm, high: 20 mm}}
objective: {minimize: fly_simulated_time_s}
