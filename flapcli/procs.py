"""Child processes that die with their parent and leave Ctrl-C to it."""

from __future__ import annotations

import os


def die_with_parent(parent: int) -> None:
    """In a child process: die with the parent process ``parent`` (Linux PR_SET_PDEATHSIG,
    else a watchdog thread), and leave Ctrl-C to the parent, which stops the run cleanly."""
    import signal
    import threading

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if os.getppid() != parent:  # orphaned while starting up
        os._exit(1)
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        if libc.prctl(1, signal.SIGTERM, 0, 0, 0) == 0:  # PR_SET_PDEATHSIG
            if os.getppid() != parent:  # the parent died before prctl took effect
                os._exit(1)
            return
    except (OSError, AttributeError):
        pass

    def watch() -> None:
        import time

        while os.getppid() == parent:
            time.sleep(0.5)
        os._exit(1)

    threading.Thread(target=watch, daemon=True).start()


def usable_cpus() -> int:
    """The CPUs this process may run on (its affinity where the OS tells it, else all)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def start_numba_without_scipy() -> None:
    """Initialise numba's CPU target now without importing ``scipy.linalg`` (0.15 s).

    numba imports ``scipy.linalg.cython_blas`` while it sets up its CPU target, only to learn
    whether ``np.dot`` and friends can call BLAS in compiled code; flapcli's kernels call none.
    For a command line process that will run compiled kernels (``fly``), the import is blocked
    for that moment (numba then implements such calls without BLAS) and unblocked after, so a
    later ``import scipy.linalg`` works as ever. Not for library use: a notebook may compile
    its own ``np.dot``.
    """
    import sys

    key = "scipy.linalg.cython_blas"
    if "numba.np.arraymath" in sys.modules or key in sys.modules:
        return  # already set up, or scipy.linalg is loaded anyway
    from numba.core.registry import cpu_target

    sys.modules[key] = None  # type: ignore[assignment]  # "import" now raises ImportError
    try:
        cpu_target.target_context.refresh()
    finally:
        if sys.modules.get(key, 0) is None:
            del sys.modules[key]
