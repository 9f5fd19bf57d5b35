vehicle: ../vehicle_ok.yaml
duration: 0.05 s
controller: {type: open_loop, omega: -120 Hz}
