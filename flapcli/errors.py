"""The failures flapcli reports to a user, by what they mean (the CLI maps them to exit codes).

* bad input (exit 2): :class:`flapcli.config.ConfigError` (files, options),
  :class:`OutputError` (an output folder that cannot be used);
* a run that could not finish (exit 1): :class:`RunError`;
* a request to stop (exit 130): :class:`StopFlag` is set by Ctrl-C or SIGTERM and the loops
  check it between steps, so that no exception lands in the middle of a computation or a write.
"""

from __future__ import annotations

import contextlib
import warnings
from collections.abc import Callable, Iterator

#: The exit statuses of the ``flapcli`` command (a contract: docs/reference and the tests name
#: them): success, a run that failed, bad input, an internal error, an interrupt.
EXIT_OK, EXIT_RUN_FAILED, EXIT_BAD_INPUT, EXIT_INTERNAL, EXIT_INTERRUPTED = 0, 1, 2, 70, 130


class OutputError(Exception):
    """An output folder or file cannot be used (bad input: exit status 2)."""


class RunError(Exception):
    """A run that started but could not finish (exit status 1)."""


class PlausibilityWarning(UserWarning):
    """An input that is admissible but probably not what was meant (90 kg, a 4 Mm chord)."""


class UnflyableWarning(PlausibilityWarning):
    """A valid vehicle that cannot be flown: the controller cannot be designed for it (its
    identification flights diverge). ``flapcli validate`` exits 1 on one."""


class OutsideFolderNote(UserWarning):
    """A file read from outside the folder of the file that names it."""


def warn(message: str, category: type[Warning] = PlausibilityWarning) -> None:
    """Issue a one-line warning (printed by the CLI as ``warning: ...`` or ``note: ...``)."""
    warnings.warn(message, category, stacklevel=2)


class StopFlag:
    """Set when the user asked to stop (Ctrl-C, SIGTERM); checked by long loops."""

    def __init__(self) -> None:
        self.signal: int | None = None

    def set(self, signum: int) -> None:
        self.signal = signum

    def __bool__(self) -> bool:
        return self.signal is not None

    def __call__(self) -> bool:
        return self.signal is not None


#: The stop requests of this process that code not handed one polls (:func:`stop_requested`)
_REQUESTS: list[Callable[[], bool]] = []


@contextlib.contextmanager
def stop_requests(flag: Callable[[], bool]) -> Iterator[None]:
    """While open, :func:`stop_requested` is true once ``flag()`` is: the flights a controller
    design makes for itself (identification, trim) stop with the run that asked for them.

    The code inside writes nothing, so a stop may also cut it short anywhere
    (:func:`stop_may_raise`): the command's signal handler then raises KeyboardInterrupt at
    once, also while numba or a library is being imported (seconds on a loaded machine)."""
    _REQUESTS.append(flag)
    try:
        yield
    finally:
        _REQUESTS.remove(flag)


def stop_may_raise() -> bool:
    """Whether a stop request may raise KeyboardInterrupt where it lands (inside
    :func:`stop_requests`: computation that writes nothing)."""
    return bool(_REQUESTS)


def stop_requested() -> bool:
    """Whether a stop request open in this process (:func:`stop_requests`) is set."""
    if not _REQUESTS:  # (the common case, polled at every wing cycle of a flight)
        return False
    return any(f() for f in _REQUESTS)
