vehicle: ../vehicle_ok.yaml
duration: 0.05 s
simulation: {blade_elements: 12.5}
