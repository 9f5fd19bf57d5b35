vehicle: ../vehicle_ok.yaml
duration: 0.05 s
simulation: {ground_altitude: 1 kg}
