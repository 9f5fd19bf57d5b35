vehicle: ../vehicle_ok.yaml
duration: 0.05 s
sensors: {position_nois: 1 mm}
