vehicle: ../vehicle_ok.yaml
duration: 0.05 s
controller: {type: open_loop, omega: [120 Hz, 120 Hz], delta: [0 rad/s, 380 rad/s]}
