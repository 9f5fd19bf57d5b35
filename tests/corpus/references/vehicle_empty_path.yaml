vehicle: ""
duration: 0.05 s
