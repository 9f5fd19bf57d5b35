vehicle: data/credentials.yml
duration: 0.05 s
