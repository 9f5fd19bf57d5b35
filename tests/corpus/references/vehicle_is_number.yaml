vehicle: 5
duration: 0.05 s
