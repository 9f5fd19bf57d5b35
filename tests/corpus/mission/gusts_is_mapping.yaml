vehicle: ../vehicle_ok.yaml
duration: 0.05 s
environment: {gusts: {start: 0 s}}
