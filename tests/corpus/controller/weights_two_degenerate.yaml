vehicle: ../vehicle_ok.yaml
duration: 0.05 s
waypoints: [{time: 0 s, position: [0, 0, 0]}]
controller: {type: wingbeat, weights: {position: 1e30 m, rate: 1e30 rad/s}}
