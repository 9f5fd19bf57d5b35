"""Start-up: each command imports what it uses and nothing else (issue 14). Measured in a
fresh interpreter per command: the heavy libraries a command leaves alone must not be in
``sys.modules`` when it exits."""

import json
import subprocess
import sys

import pytest

from ..conftest import CONFIGS

HEAVY = {"numba", "llvmlite", "scipy", "pandas", "matplotlib", "pyarrow", "dask", "distributed", "SALib"}

PROBE = """
import atexit, json, runpy, sys
def report():
    sys.stderr.write("MODULES " + json.dumps(sorted({m.split('.')[0] for m in sys.modules})) + "\\n")
    names = sorted(m for m in sys.modules if m.startswith("scipy."))
    sys.stderr.write("SCIPY " + json.dumps(names) + "\\n")
atexit.register(report)
sys.argv = ["flapcli", *sys.argv[1:]]
runpy.run_module("flapcli", run_name="__main__")
"""


def _modules(args, cwd):
    out = subprocess.run([sys.executable, "-c", PROBE, *args], capture_output=True, text=True, cwd=cwd)
    assert out.returncode == 0, out.stderr
    lines = {
        ln.split(" ", 1)[0]: json.loads(ln.split(" ", 1)[1]) for ln in out.stderr.splitlines() if " [" in ln
    }
    return set(lines["MODULES"]), lines["SCIPY"]


@pytest.mark.parametrize(
    "args, allowed",
    [
        (["validate", str(CONFIGS / "paper_vehicle.yaml")], set()),
        (["validate", str(CONFIGS / "paper_mission.yaml")], set()),
        (["--help"], set()),
        # the figure needs matplotlib; the closed forms and the quadrature need nothing compiled
        (["derivatives", "--out", "{tmp}/d", "--json"], {"matplotlib"}),
    ],
)
def test_commands_import_only_what_they_use(tmp_path, args, allowed):
    mods, _ = _modules([a.format(tmp=tmp_path) for a in args], tmp_path)
    assert mods & HEAVY <= allowed, mods & HEAVY - allowed


def test_fly_leaves_the_plotting_and_tables_stack_to_its_figure_worker(tmp_path):
    """The flight's process runs numba (which loads scipy's BLAS for itself) but neither
    pandas nor matplotlib (the figures are drawn by a child process) nor the scipy modules
    flapcli used to call (special functions, optimisation, statistics)."""
    mods, scipy = _modules(
        ["fly", str(CONFIGS / "open_loop_hover.yaml"), "--out", str(tmp_path / "f")], tmp_path
    )
    assert mods & HEAVY <= {"numba", "llvmlite", "scipy"}
    assert not [m for m in scipy if m.startswith(("scipy.special", "scipy.optimize", "scipy.stats"))]
    assert (tmp_path / "f" / "position.png").exists()
