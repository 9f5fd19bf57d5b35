vehicle: ../vehicle_ok.yaml
duration: 0.05 s
controller: {type: open_loop, delta_L: [0 rad/s, 0 rad/s, 200 rad/s]}
