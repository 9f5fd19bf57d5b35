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
