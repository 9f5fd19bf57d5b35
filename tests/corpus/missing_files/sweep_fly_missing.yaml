vehicle: ../vehicle_ok.yaml
parameters: {mass: {values: [90 mg]}}
metrics: [derivatives, {fly: no_such_mission.yaml}]
