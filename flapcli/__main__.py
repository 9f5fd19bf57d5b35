"""``python -m flapcli``: the command line."""

from .cli import app

app(prog_name="flapcli")
