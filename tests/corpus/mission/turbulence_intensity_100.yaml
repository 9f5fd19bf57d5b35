vehicle: ../vehicle_ok.yaml
duration: 0.05 s
environment: {turbulence: {intensity: 100 m/s, length_scale: 1 m}}
