vehicle: ../vehicle_ok.yaml
duration: 1 s
controller: {type: open_loop, omega: 120 Hz, delta: 380 rad/s}
