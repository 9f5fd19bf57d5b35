vehicle: ../vehicle_ok.yaml
duration: 0.05 s
environment: {turbulence: {intensity: 0.1 m/s, length_scale: 0 m}}
