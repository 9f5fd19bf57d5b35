"""Child processes that die with their parent, leave Ctrl-C to it, and import only flapcli's
own code (never a ``json.py`` or ``numpy.py`` lying in the folder flapcli was started in)."""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Iterator

#: The package folder's parent: where ``import flapcli`` finds this flapcli.
FLAPCLI_ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def trusted_sys_path() -> list[str]:
    """``sys.path`` without the working folder (``''``, ``'.'`` or the current directory, which
    ``python -m`` and ``python -c`` put first), unless this flapcli itself lives there, and with
    the folder this flapcli is imported from."""
    try:
        cwd = os.path.realpath(os.getcwd())
    except OSError:  # the working folder was removed: nothing can be imported from it
        cwd = None
    root = os.path.realpath(FLAPCLI_ROOT)
    out: list[str] = []
    for p in sys.path:
        here = p in ("", ".") or (cwd is not None and os.path.realpath(p) == cwd)
        if here and cwd != root:
            continue
        out.append(os.path.abspath(p) if here else p)
    if not any(os.path.realpath(p) == root for p in out if p):
        out.insert(0, FLAPCLI_ROOT)
    return out


def drop_working_folder_from_path() -> None:
    """For the command line process: import nothing more from the working folder."""
    sys.path[:] = trusted_sys_path()


@contextlib.contextmanager
def safe_path_children() -> Iterator[None]:
    """While this is open, Python children (multiprocessing's spawn and forkserver workers, its
    resource tracker) start in safe-path mode (``PYTHONSAFEPATH``, Python 3.11+): their
    ``python -c`` bootstrap does not put the working folder first on ``sys.path`` before
    multiprocessing sets the parent's (trusted) path.

    Python 3.10 has no safe-path mode: there the children start isolated (``-I``, among the
    interpreter flags multiprocessing gives every child it starts), so that a ``pickle.py``
    or ``socket.py`` in the working folder is not imported by the bootstrap; multiprocessing
    then sets the parent's ``sys.path`` (flapcli, its libraries) before anything else."""
    old = os.environ.get("PYTHONSAFEPATH")
    os.environ["PYTHONSAFEPATH"] = "1"
    restore = None
    if sys.version_info < (3, 11):
        from multiprocessing import util

        flags = restore = util._args_from_interpreter_flags

        def isolated() -> list[str]:
            args = flags()
            return args if "-I" in args else [*args, "-I"]

        util._args_from_interpreter_flags = isolated  # type: ignore[assignment]
    try:
        yield
    finally:
        if restore is not None:
            from multiprocessing import util

            util._args_from_interpreter_flags = restore  # type: ignore[assignment]
        if old is None:
            os.environ.pop("PYTHONSAFEPATH", None)
        else:
            os.environ["PYTHONSAFEPATH"] = old


def python_module_command(module: str, *args: str) -> list[str]:
    """The command that runs ``python -m module args`` in isolated mode (``-I``: no working
    folder, no user site, no ``PYTHON*`` variables on ``sys.path``), with the parent's trusted
    ``sys.path`` set explicitly."""
    code = (
        f"import sys, runpy; sys.path[:] = {trusted_sys_path()!r}; "
        f"runpy.run_module({module!r}, run_name='__main__', alter_sys=True)"
    )
    return [sys.executable, "-I", "-c", code, *args]


def refuse_direct_run(module: str, what: str) -> None:
    """In an internal module's ``if __name__ == "__main__"`` block run without its parent:
    one line saying what it is for, exit status 2."""
    sys.stderr.write(f"error: {module} is internal to flapcli ({what}); it is not a command\n")
    raise SystemExit(2)


def die_with_parent(parent: int) -> None:
    """In a child process: die with the parent process ``parent`` (Linux PR_SET_PDEATHSIG,
    else a watchdog thread), and leave Ctrl-C to the parent, which stops the run cleanly."""
    import signal
    import threading

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    # a forked child inherits the parent's Python SIGTERM handler (it sets a stop flag nobody
    # polls here): the parent-death signal must kill
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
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


def other_threads() -> list:
    """The threads running beside this one, but for the progress bar's refresh (rich's: it only
    redraws the bar on the terminal, which a forked child never touches)."""
    import threading

    me = threading.current_thread()
    others = [t for t in threading.enumerate() if t is not me and t.is_alive()]
    return [t for t in others if type(t).__name__ != "_RefreshThread"]


def fork_is_safe() -> bool:
    """Whether this process may fork a child that goes on running Python: on Linux (macOS's
    system libraries are not fork-safe once loaded; Windows has no fork), with no other thread
    running (:func:`other_threads`: one that holds a lock at the fork leaves the child holding
    it for ever)."""
    return sys.platform.startswith("linux") and hasattr(os, "fork") and not other_threads()


def usable_cpus() -> int:
    """The CPUs this process may run on (its affinity where the OS tells it, else all)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


#: The one module of scipy.linalg that numba's compiled ``np.dot`` calls into (its BLAS)
CYTHON_BLAS = "scipy.linalg.cython_blas"


def load_blas_alone() -> bool:
    """Load ``scipy.linalg.cython_blas`` (the BLAS functions numba's compiled ``np.dot``
    calls: the control law's) by itself, without the rest of ``scipy.linalg`` (0.15-0.3 s of
    imports: f2py, array-API shims, pydoc, unittest ...), before numba sets up its CPU target.

    numba imports that module by name, once while it sets up (to learn that BLAS is there)
    and once at a kernel's first BLAS call (for the functions' addresses); both then find it
    loaded. The same extension module, so the same BLAS and the same numbers. A later
    ``import scipy.linalg`` works as ever: its extensions import this one by name too, and its
    ``cython_blas`` attribute is set when it is imported (:class:`_LinkBlas`). Returns whether
    it is loaded now.
    """
    import importlib.machinery
    import importlib.util

    if CYTHON_BLAS in sys.modules:
        return True
    if "scipy.linalg" in sys.modules or "numba.np.arraymath" in sys.modules:
        return False  # loaded anyway, or numba has set up without it
    try:
        import scipy

        folder = os.path.join(os.path.dirname(os.path.abspath(scipy.__file__)), "linalg")
        names = [os.path.join(folder, "cython_blas" + s) for s in importlib.machinery.EXTENSION_SUFFIXES]
        path = next((p for p in names if os.path.isfile(p)), None)
        spec = importlib.util.spec_from_file_location(CYTHON_BLAS, path) if path else None
        if spec is None or spec.loader is None:
            return False
        module = importlib.util.module_from_spec(spec)
        sys.modules[CYTHON_BLAS] = module
        try:
            spec.loader.exec_module(module)
        except BaseException:
            del sys.modules[CYTHON_BLAS]
            raise
    except Exception:  # noqa: BLE001 - only a head start: numba imports scipy.linalg as ever
        return False
    sys.meta_path.insert(0, _LinkBlas())
    return True


class _LinkBlas:
    """Import hook, once: when ``scipy.linalg`` is imported after :func:`load_blas_alone`, its
    ``cython_blas`` attribute is set to the module loaded then (Python sets a submodule's
    attribute only when it imports the submodule after its package)."""

    def find_spec(self, name, path=None, target=None):
        if name != "scipy.linalg":
            return None
        import importlib.machinery

        if self in sys.meta_path:
            sys.meta_path.remove(self)
        spec = importlib.machinery.PathFinder.find_spec(name, path, target)
        loader = getattr(spec, "loader", None)
        run = getattr(loader, "exec_module", None)
        if run is None:
            return spec

        def exec_module(module) -> None:
            run(module)
            blas = sys.modules.get(CYTHON_BLAS)
            if blas is not None and not hasattr(module, "cython_blas"):
                module.cython_blas = blas

        loader.exec_module = exec_module  # type: ignore[union-attr]  # this spec's own loader
        return spec


def start_numba_without_scipy() -> None:
    """Initialise numba's CPU target now without importing the package ``scipy.linalg``
    (0.2 s of imports, which ``fly`` does not otherwise need).

    numba imports ``scipy.linalg.cython_blas`` while it sets up its CPU target, to learn
    whether ``np.dot`` and friends can call BLAS in compiled code, and a compiled ``np.dot``
    (the control law's) imports it again the first time it runs, for the BLAS functions'
    addresses; importing it the usual way imports the whole package first. For a command line
    process that will run compiled kernels (``fly``), the module is loaded on its own first
    (:func:`load_blas_alone`: the same module, the same BLAS). Where it cannot be, the import
    is blocked while numba sets up (numba then takes BLAS to be missing), and the first
    compiled ``np.dot`` imports ``scipy.linalg`` as usual. Not for library use.
    """
    if "numba.np.arraymath" in sys.modules:
        return  # already set up
    from numba.core.registry import cpu_target

    if load_blas_alone():
        cpu_target.target_context.refresh()
        return
    sys.modules[CYTHON_BLAS] = None  # type: ignore[assignment]  # "import" now raises ImportError
    try:
        cpu_target.target_context.refresh()
    finally:
        if sys.modules.get(CYTHON_BLAS, 0) is None:
            del sys.modules[CYTHON_BLAS]
