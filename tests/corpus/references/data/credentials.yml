# not a flapcli file: another tool's settings
database:
  host: db.internal
  user: admin
password: hunter2-SECRET-VALUE
api_token: tok-SECRET-VALUE
