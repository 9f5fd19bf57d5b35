vehicle: ../vehicle_ok.yaml
duration: 0.05 s
controller: {type: open_loop, omega_R: [120 Hz, 400 Hz]}
