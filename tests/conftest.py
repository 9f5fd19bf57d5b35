import os
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import settings

from flapcli.vehicle import Body, Vehicle, Wing, paper_vehicle

# The suite is deterministic by default (the same examples on every run and machine, so that a
# red CI run means a change, not a lucky draw); `--hypothesis-profile=explore` draws new ones.
settings.register_profile("default", derandomize=True, deadline=None, database=None)
settings.register_profile("explore", deadline=None)
settings.load_profile("default")

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = ROOT / "configs"


def _installed_with_bytecode() -> bool:
    """Whether the libraries came with their bytecode (pip compiles them on install; uv does not
    by default): numpy's, pandas' and matplotlib's first modules have a current ``.pyc``."""
    import importlib.util

    for name in ("numpy", "pandas", "matplotlib"):
        spec = importlib.util.find_spec(name)
        if spec is None or spec.origin is None:
            return False
        try:
            pyc = Path(importlib.util.cache_from_source(spec.origin))
        except (NotImplementedError, ValueError):
            return False
        if not pyc.exists() or pyc.stat().st_mtime < Path(spec.origin).stat().st_mtime:
            return False
    return True


def pytest_configure(config):
    _keep_bytecode(config)
    _warm_kernels_for_workers(config)
    _compile_after_the_warm_up()


def _keep_bytecode(config) -> None:
    """The session's Python processes (xdist's workers, every ``flapcli`` a test starts, the
    figure children, the pool workers) keep their bytecode when the environment says
    PYTHONDONTWRITEBYTECODE: otherwise each of them compiles flapcli's modules from source again
    (about 0.3 s of CPU a process, and the suite starts about 150).

    - Libraries installed with their bytecode (pip): the processes read it, and write flapcli's
      and the tests' beside their sources (``__pycache__``, ignored by git, where numba's kernel
      cache already is), as Python does by default.
    - Libraries without it (uv's default): every process would compile numpy's and pandas'
      again, so all bytecode goes under pytest's cache folder (PYTHONPYCACHEPREFIX).

    A user's own PYTHONPYCACHEPREFIX is kept. Runs once, in the first process: the others
    inherit the environment it leaves."""
    if os.environ.get("PYTHONPYCACHEPREFIX"):
        return
    if not (sys.flags.dont_write_bytecode or os.environ.get("PYTHONDONTWRITEBYTECODE")):
        return
    if not _installed_with_bytecode():
        cache = getattr(config, "cache", None)  # None under -p no:cacheprovider
        if cache is None:
            return
        os.environ["PYTHONPYCACHEPREFIX"] = sys.pycache_prefix = str(cache.mkdir("pycache"))
    os.environ.pop("PYTHONDONTWRITEBYTECODE", None)
    sys.dont_write_bytecode = False  # this process's later imports, pytest's rewritten tests


def _kernel_stamp() -> tuple[Path, str] | None:
    """Where the suite marks flapcli's kernel cache warm, and what the mark says: the kernel
    sources' sizes and times (numba recompiles a kernel whose file was touched, in the same
    folder). None when the kernels have no cache folder."""
    from flapcli.jit import KERNEL_SOURCES, PACKAGE, cache_folder

    folder = cache_folder()
    if folder is None:
        return None
    stats = [(n, (PACKAGE / n).stat().st_size, (PACKAGE / n).stat().st_mtime_ns) for n in KERNEL_SOURCES]
    return Path(folder) / "suite-warm.txt", repr(stats) + "\n"


_WARMING: list = []  # the warm-up child of this session's first process (xdist's controller)
WARM_LOCK = "FLAPCLI_TEST_KERNELS_LOCK"


def _warm_kernels_for_workers(config) -> None:
    """Under xdist with a cold kernel cache (a clean clone), compile every kernel once in one
    child (tests/warm_kernels.py) while the workers start and run their tests, a worker
    loading a kernel only once the child is done (:func:`_compile_after_the_warm_up`):
    otherwise both workers, and each ``flapcli`` child started before the cache is written,
    compile the same kernels (about 30 s of CPU each). The child holds an exclusive lock on a
    file for its life; a worker takes a shared lock on it before a kernel's first call."""
    import fcntl
    import subprocess
    import tempfile

    if os.environ.get("PYTEST_XDIST_WORKER") or not getattr(config.option, "numprocesses", None):
        return
    if getattr(config.option, "dist", "no") == "no":
        return
    stamp = _kernel_stamp()
    if stamp is None or (stamp[0].exists() and stamp[0].read_text() == stamp[1]):
        return
    fd, lock = tempfile.mkstemp(prefix="flapcli-kernels-", suffix=".lock")
    fcntl.flock(fd, fcntl.LOCK_EX)  # the child's copy of the descriptor keeps the lock
    env = {k: v for k, v in os.environ.items() if k != WARM_LOCK}
    log = open(Path(lock).with_suffix(".log"), "w")  # noqa: SIM115 - the child writes it
    proc = subprocess.Popen(
        [sys.executable, str(ROOT / "tests" / "warm_kernels.py"), str(stamp[0]), stamp[1]],
        pass_fds=(fd,),
        stdin=subprocess.DEVNULL,
        stdout=log,
        stderr=subprocess.STDOUT,
        env=env,
    )
    os.close(fd)
    log.close()
    _WARMING.append((proc, lock))
    os.environ[WARM_LOCK] = lock  # the workers, started after this hook, inherit it


def _wait_for_the_warm_up(lock: str) -> None:
    import fcntl

    try:
        with open(lock) as fh:
            fcntl.flock(fh, fcntl.LOCK_SH)  # free once the warm-up has exited
    except OSError:
        pass  # no warm-up to wait for: each process compiles what it needs


def _compile_after_the_warm_up() -> None:
    """In an xdist worker while the warm-up runs: a kernel's first call in this process
    (numba's ``Dispatcher.compile``, which loads the kernel from the cache or compiles it)
    waits for the warm-up first, and then loads what it compiled; the tests that call no
    kernel run meanwhile, so that no CPU idles."""
    lock = os.environ.get(WARM_LOCK)
    if not lock or not os.environ.get("PYTEST_XDIST_WORKER"):
        return
    try:
        from numba.core.dispatcher import Dispatcher
    except ImportError:
        return
    real = getattr(Dispatcher, "compile", None)
    if real is None:  # another numba: each process compiles for itself, as before the warm-up
        return
    waited: list = []

    def compile_after_the_warm_up(self, sig):
        if not waited:
            _wait_for_the_warm_up(lock)
            waited.append(True)
        return real(self, sig)

    Dispatcher.compile = compile_after_the_warm_up


def pytest_unconfigure(config):
    for proc, lock in _WARMING:
        if proc.poll() is None:
            proc.terminate()
        if proc.wait() not in (0, -15):  # its tests compiled for themselves: slower, not wrong
            tail = Path(lock).with_suffix(".log").read_text()[-2000:]
            sys.stderr.write(f"tests/warm_kernels.py exited {proc.returncode}:\n{tail}\n")
        for p in (Path(lock), Path(lock).with_suffix(".log")):
            p.unlink(missing_ok=True)
    _WARMING.clear()


def _test_environment(monkeypatch, reports: Path) -> None:
    """Runs without --out write under a temporary reports root, never the repo's."""
    monkeypatch.setenv("FLAPCLI_REPORTS", str(reports))
    # flights draw their figures in the test's process (pytest has matplotlib loaded; a child
    # per CPU would load it again for every flight); the tests of the children unset this
    monkeypatch.setenv("FLAPCLI_FIGURE_PROCESSES", "0")
    # one terminal width for every test, wherever it runs (a terminal, a pipe, an xdist worker):
    # the 150 columns flapcli gives piped output; the tests of 80 columns set their own
    monkeypatch.setenv("COLUMNS", "150")


@pytest.fixture(scope="session", autouse=True)
def _session_environment(tmp_path_factory):
    """The same environment for module- and session-scoped fixtures, which are set up before
    any test's own fixtures (a module fixture's flight would otherwise start figure children)."""
    with pytest.MonkeyPatch.context() as monkeypatch:
        _test_environment(monkeypatch, tmp_path_factory.mktemp("reports"))
        yield


@pytest.fixture
def paper():
    return paper_vehicle()


@pytest.fixture(autouse=True)
def _reports_in_tmp(tmp_path, monkeypatch):
    _test_environment(monkeypatch, tmp_path / "reports")


def make_vehicle(chord, taper_frac, length, alpha_deg, dx=2e-3, hw=4e-3, dz=0.0, mass=90e-6):
    return Vehicle(
        name="random",
        mass=mass,
        body=Body(14e-3, 2 * hw, 3e-3),
        wing=Wing(
            chord=chord,
            taper_start=taper_frac * length,
            length=length,
            alpha=float(np.deg2rad(alpha_deg)),
        ),
        wing_root=(dx, hw, dz),
    )


#: The small asymmetric kick every closed-loop hover of the suite starts with: a tilt (pitch 0.3
#: deg, yaw -0.2 deg; the heading, about x, is the trajectory's start) and a body rate on each
#: axis, so that a mirror-symmetric simulation cannot hide a loop that does not hold (a loop of
#: spectral radius 1.42 held a symmetric hover for a second). Small: within the loops' linear
#: range on every vehicle of the fleet. (Three times these rates, 0.3 rad/s about x, push the
#: 397 Hz corner's wing phase, its heading actuator, past pi/2: it settles in antiphase and
#: diverges although its linear loop is stable, spectral radius 0.9945.)
KICK_ATTITUDE_DEG = (0.0, 0.3, -0.2)
KICK_RATES = (0.1, -0.06, 0.08)  # rad/s
KICK_YAML = "initial: {attitude_deg: [0, 0.3, -0.2], rates: [0.1, -0.06, 0.08]}\n"


def write_nominal_fly_sweep(folder: Path, duration: str) -> Path:
    """A two-design sweep of the paper vehicle's mass with one nominal controller
    (``fly_design: nominal``), each design flying a kicked closed-loop hover of ``duration``
    (text with its unit) on a coarse truth model: writes veh.yaml, m.yaml and s.yaml into
    ``folder`` and returns s.yaml."""
    (folder / "veh.yaml").write_text((CONFIGS / "paper_vehicle.yaml").read_text())
    (folder / "m.yaml").write_text(
        f"vehicle: veh.yaml\nduration: {duration}\nwaypoints:\n  - {{time: 0 s, position: [0, 0, 0]}}\n"
        "controller: {type: wingbeat}\n" + KICK_YAML + "simulation: {model: truth, blade_elements: 6, "
        "steps_per_cycle: 24}\n"
    )
    (folder / "s.yaml").write_text(
        "vehicle: veh.yaml\ndesign: lhs\nsamples: 2\nseed: 4\nfly_design: nominal\n"
        "parameters:\n  mass: {low: 86 mg, high: 94 mg}\nmetrics: [{fly: m.yaml}]\n"
    )
    return folder / "s.yaml"


def kicked(initial):
    """``initial`` (InitialConditions) with :data:`KICK_ATTITUDE_DEG` and :data:`KICK_RATES`."""
    from dataclasses import replace

    return replace(initial, attitude_deg=KICK_ATTITUDE_DEG, rates=KICK_RATES)


def wait_for(predicate, timeout: float, what: str) -> None:
    """Poll ``predicate`` (an event: a file, a manifest stage, a process) until it holds; a
    fault test's only wait. ``timeout`` is a bound for a loaded machine, not a timing claim."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return
        time.sleep(0.02)
    raise AssertionError(f"timed out waiting for {what}")
