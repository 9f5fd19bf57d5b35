vehicle: /dev/zero
duration: 0.05 s
