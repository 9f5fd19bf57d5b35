vehicle: ../vehicle_ok.yaml
duration: 0.05 s
environment: {gusts: [{start: -1 s, duration: 0.1 s, velocity: [0, 0.5 m/s, 0]}]}
