"""Reliability (issue 22): children that import only flapcli's own code, --force that removes
only what flapcli wrote, workers that die with a killed parent.

The commands run as the ``flapcli`` console script a user runs, in a working folder holding
planted ``json.py``, ``numpy.py`` and ``matplotlib.py``: each writes a marker file when it is
imported, so any process that imports one (the command, a figure child, a pool worker) leaves
a marker. Fault tests synchronise on events (workers appearing, a file), never on sleeps.
"""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from ..conftest import CONFIGS

FLAPCLI = str(Path(sys.executable).parent / "flapcli")
PLANTED = ("json", "numpy", "matplotlib")


def _plant(folder: Path) -> Path:
    """Planted modules in ``folder``: importing one writes ``folder/MARK_<name>`` and fails."""
    for name in PLANTED:
        (folder / f"{name}.py").write_text(
            f"open({str(folder / ('MARK_' + name))!r}, 'w').write('imported')\n"
            f"raise SystemExit('the planted {name}.py ran')\n"
        )
    (folder / "veh.yaml").write_text((CONFIGS / "paper_vehicle.yaml").read_text())
    return folder


def _marks(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.glob("MARK_*"))


def _env(**extra) -> dict:
    env = {k: v for k, v in os.environ.items() if k != "PYTHONSAFEPATH"}
    env.pop("FLAPCLI_FIGURE_PROCESSES", None)  # the figure children start
    env.update(extra)
    return env


def _run(cwd: Path, *args, **env) -> subprocess.CompletedProcess:
    return subprocess.run(
        [FLAPCLI, *args], cwd=cwd, capture_output=True, text=True, env=_env(**env), timeout=600
    )


@pytest.mark.slow
def test_fly_with_planted_modules_runs_none_of_them(tmp_path):
    """The figure children (two, each drawing its share) import nothing from the folder."""
    _plant(tmp_path)
    (tmp_path / "m.yaml").write_text(
        "vehicle: veh.yaml\nduration: 0.2 s\nwaypoints:\n  - {time: 0 s, position: [0, 0, 0]}\n"
        "simulation: {model: truth, blade_elements: 6, steps_per_cycle: 24}\n"
    )
    res = _run(tmp_path, "fly", "m.yaml", "--out", "o", FLAPCLI_FIGURE_PROCESSES="2")
    assert res.returncode == 0, res.stderr
    assert (tmp_path / "o" / "trajectory.png").exists()
    assert _marks(tmp_path) == []


@pytest.mark.slow
def test_sweep_pool_with_planted_modules_runs_none_of_them(tmp_path):
    """Flown metrics run in spawned workers (a fresh interpreter each)."""
    _plant(tmp_path)
    (tmp_path / "hover.yaml").write_text(
        "vehicle: veh.yaml\nduration: 0.05 s\nwaypoints:\n  - {time: 0 s, position: [0, 0, 0]}\n"
        "simulation: {model: averaged}\n"
    )
    (tmp_path / "s.yaml").write_text(
        "vehicle: veh.yaml\ndesign: grid\nparameters:\n  mass: {values: [85 mg, 90 mg, 95 mg, 99 mg]}\n"
        "metrics: [{fly: hover.yaml}]\n"
    )
    res = _run(tmp_path, "sweep", "s.yaml", "--out", "o", "--workers", "2")
    assert res.returncode == 0, res.stderr
    assert _marks(tmp_path) == []


def test_sweep_on_dask_and_optimize_with_planted_modules_run_none_of_them(tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    _plant(tmp_path)
    (tmp_path / "s.yaml").write_text(
        "vehicle: veh.yaml\ndesign: grid\nparameters:\n  mass: {values: [85 mg, 90 mg]}\n"
    )
    (tmp_path / "opt.yaml").write_text((CONFIGS / "min_power.yaml").read_text().replace("paper_vehicle", "veh"))
    with distributed.LocalCluster(  # threads in this process, reached over TCP
        n_workers=1, threads_per_worker=1, processes=False, protocol="tcp", dashboard_address=":0"
    ) as cluster:
        res = _run(tmp_path, "sweep", "s.yaml", "--out", "d", "--dask", cluster.scheduler_address)
    assert res.returncode == 0, res.stderr
    res = _run(tmp_path, "optimize", "opt.yaml", "--out", "opt", "--workers", "2")
    assert res.returncode == 0, res.stderr
    assert _marks(tmp_path) == []


def test_python_m_flapcli_in_a_planted_folder_runs_none_of_them(tmp_path):
    _plant(tmp_path)
    res = subprocess.run(
        [sys.executable, "-m", "flapcli", "derivatives", "--out", "d"],
        cwd=tmp_path, capture_output=True, text=True, env=_env(), timeout=600,
    )
    assert res.returncode == 0, res.stderr
    assert _marks(tmp_path) == []


def test_the_figure_worker_run_by_hand_refuses_in_one_line(tmp_path):
    for argv in ([], ["x"], ["1", "a", "b"]):
        res = subprocess.run(
            [sys.executable, "-m", "flapcli.report.figure_worker", *argv],
            capture_output=True, text=True, cwd=tmp_path, input="",
        )
        assert res.returncode == 2, res.stderr
        assert len(res.stderr.splitlines()) == 1 and "internal to flapcli" in res.stderr
