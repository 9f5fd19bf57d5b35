vehicle: ../vehicle_ok.yaml
duration: 0.05 s
controller: {type: open_loop, eta: [0 deg, 2 deg, 50 deg]}
