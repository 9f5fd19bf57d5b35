"""Start-up: each command imports what it uses and nothing else (issue 14). Measured in a
fresh interpreter per command: the heavy libraries a command leaves alone must not be in
``sys.modules`` when it exits."""

import json
import os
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
import flapcli.cli
flapcli.cli._leave = sys.exit  # the console script's quick exit would skip the report
sys.argv = ["flapcli", *sys.argv[1:]]
runpy.run_module("flapcli", run_name="__main__")
"""


def _modules(args, cwd):
    env = {k: v for k, v in os.environ.items() if k != "FLAPCLI_FIGURE_PROCESSES"}  # the default
    out = subprocess.run(
        [sys.executable, "-c", PROBE, *args], capture_output=True, text=True, cwd=cwd, env=env
    )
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
    """The flight's process runs numba but neither pandas nor matplotlib (the figures are drawn
    by child processes) nor scipy's modules, but for the table of BLAS functions that numba's
    compiled ``np.dot`` calls, loaded on its own (importing it the usual way imports the whole
    of scipy.linalg; the controller's linear algebra is flapcli.linalg). numba imports the bare
    ``scipy`` package (13 ms) to read its version."""
    mods, scipy = _modules(
        ["fly", str(CONFIGS / "open_loop_hover.yaml"), "--out", str(tmp_path / "f")], tmp_path
    )
    assert mods & HEAVY <= {"numba", "llvmlite", "scipy"}, mods & HEAVY
    assert "pydantic" not in mods  # (typer's coercion of its options: the quick route)
    loaded = [m for m in scipy if m.startswith(("scipy.linalg", "scipy.special", "scipy.optimize"))]
    assert loaded in ([], ["scipy.linalg.cython_blas"]), scipy
    assert (tmp_path / "f" / "position.png").exists()


def test_fly_json_draws_no_progress_and_imports_no_rich(tmp_path):
    """``fly --json`` (and any run off a terminal) shows no progress bar, so it imports no
    rich (a tenth of a second of start-up); the run is the same."""
    mods, _ = _modules(
        [
            "fly",
            str(CONFIGS / "open_loop_hover.yaml"),
            "--out",
            str(tmp_path / "f"),
            "--json",
            "--format",
            "csv,none",
        ],
        tmp_path,
    )
    assert "rich" not in mods
    assert (tmp_path / "f" / "timeseries.csv").exists()


def test_fly_starts_its_figure_children_before_it_loads_numpy(tmp_path):
    """The figure children start first, before flapcli's own process imports numpy (and numba,
    and the mission): they load matplotlib while it loads the rest."""
    probe = (
        "import json, subprocess, sys\n"
        "seen = []\n"
        "real = subprocess.Popen.__init__\n"
        "def spy(self, args, *a, **k):\n"
        "    if 'flapcli.report.figure_worker' in ' '.join(map(str, args)):\n"
        "        seen.append(sorted(m for m in ('numpy', 'numba', 'flapcli.config') if m in sys.modules))\n"
        "    real(self, args, *a, **k)\n"
        "subprocess.Popen.__init__ = spy\n"
        "import flapcli.cli\n"
        "from flapcli.cli_support import run_app\n"
        "sys.argv = ['flapcli', *sys.argv[1:]]\n"
        "code = run_app(flapcli.cli.app)\n"
        "sys.stderr.write('SEEN ' + json.dumps(seen) + '\\n')\n"
        "sys.exit(code)\n"
    )
    env = {k: v for k, v in os.environ.items() if k != "FLAPCLI_FIGURE_PROCESSES"}
    args = ["fly", str(CONFIGS / "open_loop_hover.yaml"), "--out", str(tmp_path / "f"), "--json"]
    out = subprocess.run(
        [sys.executable, "-c", probe, *args], capture_output=True, text=True, cwd=tmp_path, env=env
    )
    assert out.returncode == 0, out.stderr
    seen = json.loads(next(ln for ln in out.stderr.splitlines() if ln.startswith("SEEN "))[5:])
    assert seen and seen[0] == [], seen  # a child started, before any of them was loaded
    assert (tmp_path / "f" / "position.png").exists()


def test_numba_started_without_scipy_leaves_scipy_importable():
    """numba set up without the package scipy.linalg: flapcli's kernels run, a compiled
    ``np.dot`` calls BLAS (numpy's product to round-off) without importing the package, and
    scipy.linalg imports and works after it, its ``cython_blas`` the module loaded on its own."""
    code = (
        "import sys\n"
        "from flapcli.procs import start_numba_without_scipy\n"
        "start_numba_without_scipy()\n"
        "assert 'scipy.linalg' not in sys.modules\n"
        "from flapcli.sim import warm_up; warm_up()\n"
        "import numba, numpy as np\n"
        "dot = numba.njit(lambda a, x: np.dot(a, x))\n"
        "a, x = np.random.default_rng(1).random((5, 7)), np.random.default_rng(2).random(7)\n"
        # sums of 7 products in [0, 1): any order of summation rounds within 7 eps of each other
        "assert np.allclose(dot(a, x), a @ x, rtol=8 * np.finfo(float).eps, atol=0.0)\n"
        "assert 'scipy.linalg' not in sys.modules\n"
        "blas = sys.modules.get('scipy.linalg.cython_blas')\n"
        "import scipy.linalg\n"
        "assert abs(scipy.linalg.det(np.eye(3) * 2.0) - 8.0) < 1e-12\n"
        "from scipy.linalg import cython_blas, blas as fblas\n"
        "assert blas is not None and cython_blas is blas\n"
        "assert np.allclose(fblas.dgemv(1.0, a, x), a @ x)\n"
        "print('ok')\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.returncode == 0 and out.stdout.strip() == "ok", out.stderr


@pytest.mark.parametrize(
    "args, code",
    [
        (["fly", str(CONFIGS / "open_loop_hover.yaml"), "--json", "--format", "csv,none"], 0),
        (["fly", str(CONFIGS / "open_loop_hover.yaml"), "--json", "--format", "xlsx"], 2),
    ],
)
def test_console_script_exits_with_the_commands_status_and_flushed_output(tmp_path, args, code):
    """``python -m flapcli`` leaves through the quick exit: the status is the command's and
    everything printed arrives (the JSON object whole)."""
    out = subprocess.run(
        [sys.executable, "-m", "flapcli", *args, "--out", str(tmp_path / "f")],
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )
    assert out.returncode == code, out.stderr
    if code == 0:
        assert json.loads(out.stdout)["status"] == "ok"
    else:
        assert out.stderr.startswith("error: --format") and not (tmp_path / "f").exists()
