vehicle: "veh\0icle.yaml"
duration: 0.05 s
