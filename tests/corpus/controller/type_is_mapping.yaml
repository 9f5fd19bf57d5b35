vehicle: ../vehicle_ok.yaml
duration: 0.05 s
controller: {type: {a: 1}}
