vehicle: /etc/passwd
duration: 0.05 s
