"""``python -m flapcli``: the command line."""

from .cli import run

run()
