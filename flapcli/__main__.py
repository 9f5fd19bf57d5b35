"""``python -m flapcli``: the command line."""

from .procs import drop_working_folder_from_path

drop_working_folder_from_path()  # python -m put the working folder first: import nothing from it

from .cli import run  # noqa: E402

run()
