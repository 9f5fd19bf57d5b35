"""A flying sweep loads scipy's BLAS alone (flapcli.procs.load_blas_alone) before numba sets up:
its process never imports the rest of scipy.linalg, its compiled control law still calls BLAS,
and its rows are the same bytes as in a process that imported scipy.linalg first (numba's own
way); scipy.linalg imports and works after it, its cython_blas attribute the module loaded."""

import subprocess
import sys

from ..conftest import write_nominal_fly_sweep

#: the sweep command in a process that reports which scipy modules it loaded
PROBE = (
    "import json, sys\n"
    "if sys.argv[1] == 'scipy-first':\n"
    "    import scipy.linalg\n"
    "import flapcli.cli\n"
    "from flapcli.cli_support import run_app\n"
    "sys.argv = ['flapcli', *sys.argv[2:]]\n"
    "code = run_app(flapcli.cli.app)\n"
    "loaded = sorted(m for m in ('scipy.linalg', 'scipy.linalg.cython_blas') if m in sys.modules)\n"
    "sys.stderr.write('LOADED ' + json.dumps(loaded) + '\\n')\n"
    "sys.exit(code)\n"
)


def _sweep(tmp_path, how: str, out: str) -> list[str]:
    args = [how, "sweep", str(tmp_path / "s.yaml"), "--workers", "1", "--out", str(tmp_path / out), "--json"]
    res = subprocess.run([sys.executable, "-c", PROBE, *args], capture_output=True, text=True, cwd=tmp_path)
    assert res.returncode == 0, res.stderr[-2000:]
    return next(ln for ln in res.stderr.splitlines() if ln.startswith("LOADED "))[7:]


def test_a_flying_sweep_loads_blas_alone_and_flies_the_same_rows(tmp_path):
    # closed loop: the compiled law's np.dot calls BLAS every wingbeat; kicked, so it works
    write_nominal_fly_sweep(tmp_path, "0.3 s")
    assert _sweep(tmp_path, "plain", "a") == '["scipy.linalg.cython_blas"]'
    assert _sweep(tmp_path, "scipy-first", "b") == '["scipy.linalg", "scipy.linalg.cython_blas"]'
    a, b = ((tmp_path / f / "results.csv").read_text() for f in "ab")
    assert a == b and a.count("\n") == 3 and ",ok," in a


def test_scipy_linalg_imports_and_works_after_blas_was_loaded_alone():
    code = (
        "import sys\n"
        "from flapcli.procs import load_blas_alone\n"
        "assert load_blas_alone() and load_blas_alone()\n"  # twice: the second finds it loaded
        "assert 'scipy.linalg' not in sys.modules\n"
        "from flapcli.sim import warm_up; warm_up()\n"
        "import numpy as np, scipy.linalg\n"
        "from scipy.linalg import cython_blas\n"
        "assert cython_blas is sys.modules['scipy.linalg.cython_blas'] is scipy.linalg.cython_blas\n"
        "assert 'dgemv' in cython_blas.__pyx_capi__\n"
        "assert abs(scipy.linalg.det(np.eye(3) * 2.0) - 8.0) < 1e-12\n"
        "print('ok')\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.returncode == 0 and out.stdout.strip() == "ok", out.stderr
