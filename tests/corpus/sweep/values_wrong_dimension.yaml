vehicle: ../vehicle_ok.yaml
parameters: {wing.chord: {values: [1 kg, 2 kg]}}
