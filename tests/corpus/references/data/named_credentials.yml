name: production-SECRET-VALUE
password: hunter2-SECRET-VALUE
