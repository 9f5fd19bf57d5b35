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


def pytest_configure(config):
    """Python children (every ``flapcli`` a test starts, the figure children, the pool workers,
    xdist's workers) keep their bytecode in pytest's cache folder when the environment says
    PYTHONDONTWRITEBYTECODE: otherwise each of them compiles flapcli's modules from source again
    (and, in a venv installed without bytecode, numpy's and pandas'). Nothing is written into
    the source tree; a user's own PYTHONPYCACHEPREFIX is kept."""
    cache = getattr(config, "cache", None)  # None under -p no:cacheprovider
    if cache is None or os.environ.get("PYTHONPYCACHEPREFIX"):
        return
    if sys.flags.dont_write_bytecode or os.environ.get("PYTHONDONTWRITEBYTECODE"):
        os.environ["PYTHONPYCACHEPREFIX"] = str(cache.mkdir("pycache"))
        os.environ.pop("PYTHONDONTWRITEBYTECODE", None)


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
