vehicle: data/named_credentials.yml
duration: 0.05 s
