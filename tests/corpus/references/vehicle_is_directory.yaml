vehicle: data
duration: 0.05 s
