vehicle: ../vehicle_ok.yaml
controller: {type: open_loop}
