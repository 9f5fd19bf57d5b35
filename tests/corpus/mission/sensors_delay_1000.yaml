vehicle: ../vehicle_ok.yaml
duration: 0.05 s
sensors: {delay_cycles: 1000}
