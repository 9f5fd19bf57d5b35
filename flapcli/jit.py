"""numba's ``njit`` for flapcli's kernels, cached under the content of every kernel source.

numba stamps a cached function with its own source file only (path, mtime, size). A flapcli
kernel that calls a kernel of another file (the flight step in ``dynamics`` calls the wing
loads of ``aero/kernels``) is compiled with that callee inlined, so a change to the callee
alone (an edit, or a ``git pull`` on an editable install) left the caller's cache as it was:
the caller kept running the old callee, silently. Here every kernel is cached in a folder
named by a hash of all the files in :data:`KERNEL_SOURCES` (the kernel modules and the
flapcli modules they read at compile time), so any change to any of them starts a fresh cache.

The folder: inside ``NUMBA_CACHE_DIR`` when the user sets it (as ``flapcli-<hash>``), else
flapcli's own ``__pycache__`` (as ``numba-<hash>``) when it is writable, else the user's cache
folder; failing all of them numba's own choice. Only flapcli's kernels are affected: numba's
setting is restored after each decoration, so a user's own cached functions stay where numba
puts them.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

import numba

PACKAGE = Path(__file__).resolve().parent
_CONFIG: Any = numba.config  # numba's settings (CACHE_DIR: NUMBA_CACHE_DIR), untyped

#: every flapcli file a kernel is compiled from: the modules that define kernels, and the flapcli
#: modules they import (their constants are frozen into the compiled code). A test checks that
#: each module with a kernel, and each flapcli module such a module imports, is listed.
KERNEL_SOURCES = (
    "jit.py",
    "aero/kernels.py",
    "aero/wind.py",
    "aero/models.py",
    "aero/truth.py",
    "aero/coefficients.py",
    "dynamics.py",
    "kinematics.py",
    "control/refkernel.py",
    "control/lawkernel.py",
    "control/healthkernel.py",
)


def sources_hash(root: Path = PACKAGE, sources: Iterable[str] = KERNEL_SOURCES) -> str:
    """A short hash of the kernel sources' bytes (names and contents) under ``root``."""
    h = hashlib.sha256()
    for name in sources:
        h.update(name.encode())
        h.update(b"\0")
        h.update((root / name).read_bytes())
        h.update(b"\0")
    return h.hexdigest()[:16]


def _writable(folder: Path) -> bool:
    try:
        folder.mkdir(parents=True, exist_ok=True)
        tempfile.TemporaryFile(dir=folder).close()
    except OSError:
        return False
    return True


def _user_cache() -> Path:
    base = os.environ.get("XDG_CACHE_HOME") or os.environ.get("LOCALAPPDATA")
    return Path(base) if base else Path.home() / ".cache"


def cache_folder() -> str | None:
    """The folder flapcli's kernels are cached in (see the module's docstring)."""
    tag = sources_hash()
    if _CONFIG.CACHE_DIR:  # the user's NUMBA_CACHE_DIR
        return os.path.join(_CONFIG.CACHE_DIR, f"flapcli-{tag}")
    for folder in (PACKAGE / "__pycache__" / f"numba-{tag}", _user_cache() / "flapcli" / f"numba-{tag}"):
        if _writable(folder):
            return str(folder)
    return None


_FOLDER: list[str | None] = []  # computed once, on the first kernel


def njit(*args: Any, **options: Any) -> Any:
    """``numba.njit`` with flapcli's cache folder; used as ``@njit(cache=True, ...)``."""
    if args and callable(args[0]):  # bare @njit
        return njit(**options)(args[0])

    def decorate(func: Callable) -> Any:
        if not options.get("cache"):
            return numba.njit(**options)(func)
        if not _FOLDER:
            _FOLDER.append(cache_folder())
        before = _CONFIG.CACHE_DIR
        if _FOLDER[0] is not None:
            _CONFIG.CACHE_DIR = _FOLDER[0]
        try:
            return numba.njit(**options)(func)  # numba reads the folder here, once
        finally:
            _CONFIG.CACHE_DIR = before

    return decorate
