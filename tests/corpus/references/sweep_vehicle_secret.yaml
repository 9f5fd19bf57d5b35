vehicle: data/credentials.yml
parameters: {mass: {values: [80 mg, 90 mg]}}
