"""Design studies: determinism, physics trend, invalid/failed rows, Dask, kill and resume."""

import json
import signal
import subprocess
import sys
import time

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from flapcli.cli import app
from flapcli.study.designs import generate_designs
from flapcli.study.specs import ParameterSpec, SweepSpec
from flapcli.vehicle import paper_vehicle

from ..conftest import CONFIGS

runner = CliRunner()


def _write(tmp_path, body: str, name="s.yaml"):
    (tmp_path / "veh.yaml").write_text((CONFIGS / "paper_vehicle.yaml").read_text())
    f = tmp_path / name
    f.write_text("vehicle: veh.yaml\n" + body)
    return f


def _rows(path):
    df = pd.read_csv(path, keep_default_na=False, na_values=[""])
    return df.sort_values("design_id").reset_index(drop=True)


def test_same_seed_same_designs_and_lhs_strata():
    spec = SweepSpec(
        "t",
        paper_vehicle(),
        (ParameterSpec("mass", low=80e-6, high=100e-6), ParameterSpec("wing.chord", low=3e-3, high=5e-3)),
        design="lhs",
        samples=50,
        seed=3,
    )
    a, b = generate_designs(spec), generate_designs(spec)
    assert a == b
    m = np.array([d["mass"] for d in a])
    # Latin hypercube: one sample in each of the 50 equal strata
    strata = np.floor((m - 80e-6) / (20e-6 / 50)).astype(int)
    assert sorted(strata) == list(range(50))


def test_grid_sweep_physics_invalid_rows_and_outputs(tmp_path):
    f = _write(
        tmp_path,
        "design: grid\nparameters:\n"
        "  wing.length: {values: [2 mm, 12 mm, 15 mm, 18 mm]}\n"
        "  wing.chord: {values: [3 mm, 4 mm]}\nmetrics: [derivatives, rank]\n",
    )
    out = tmp_path / "o"
    res = runner.invoke(app, ["sweep", str(f), "--out", str(out), "--workers", "1", "--json"])
    assert res.exit_code == 0, res.output
    df = pd.read_csv(out / "results.csv")
    assert len(df) == 8 and list(df["design_index"]) == list(range(8))
    for c in (
        "design_id",
        "wing.length",
        "wing.chord",
        "status",
        "reason",
        "hover_frequency_hz",
        "omega0_rad_s",
        "IA_m4",
        "kL",
        "kD",
        "rank_bias",
        "rank_sccpfm",
        "rank_bobweight",
        "condition_number_scaled_bias",
        "attainable_My_Nm",
    ):
        assert c in df.columns
    bad = df[df["wing.length"] == 0.002]
    assert (bad["status"] == "invalid").all()
    assert bad["reason"].str.contains("taper_start").all()
    ok = df[df["status"] == "ok"]
    assert (ok["rank_bias"] == 6).all() and (ok["rank_sccpfm"] == 4).all()
    for _chord, g in ok.groupby("wing.chord"):
        g = g.sort_values("wing.length")
        # omega0 = sqrt(m g / kL), kL ~ IA grows with R: hover frequency falls with length
        assert np.all(np.diff(g["hover_frequency_hz"].to_numpy()) < 0)
    assert list(out.glob("heatmap_*.png"))
    man = json.loads((out / "manifest.json").read_text())
    assert man["status"] == "complete" and man["seeds"] == {"design": 1}


def test_failed_evaluation_becomes_a_row(monkeypatch):
    from dataclasses import replace

    import flapcli.study.metrics as mt
    import flapcli.study.sweep as sw

    real = mt.METRICS["derivatives"]

    def flaky(ctx, spec):
        if any(abs(v.mass - 85e-6) < 1e-12 for v in ctx.vehicles):
            raise RuntimeError("boom")
        return real.evaluate(ctx, spec)

    monkeypatch.setitem(mt.METRICS, "derivatives", replace(real, evaluate=flaky))
    spec = SweepSpec("t", paper_vehicle(), (ParameterSpec("mass", values=(80e-6, 85e-6, 90e-6)),))
    rows = sw.evaluate_batch(spec.base, list(enumerate(generate_designs(spec))), ("derivatives",), spec)
    st = {r["mass"]: (r["status"], r["reason"]) for r in rows}
    assert st[85e-6] == ("failed", "RuntimeError: boom")
    assert st[80e-6][0] == "ok" and st[90e-6][0] == "ok"


def test_dask_local_cluster_equals_local_run(tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    f = _write(
        tmp_path,
        "design: lhs\nsamples: 300\nseed: 5\nbatch_size: 64\nparameters:\n"
        "  wing.length: {low: 10 mm, high: 20 mm}\n  wing.alpha: {low: 20 deg, high: 70 deg}\n",
    )
    assert (
        runner.invoke(app, ["sweep", str(f), "--out", str(tmp_path / "local"), "--workers", "2"]).exit_code
        == 0
    )
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=2, processes=False, dashboard_address=":0"
    ) as cluster:
        res = runner.invoke(
            app, ["sweep", str(f), "--out", str(tmp_path / "dask"), "--dask", cluster.scheduler_address]
        )
    assert res.exit_code == 0, res.output
    a, b = _rows(tmp_path / "local" / "results.csv"), _rows(tmp_path / "dask" / "results.csv")
    pd.testing.assert_frame_equal(a, b)


def _slow_batch(*args):
    """A batch that takes longer than the sweep's 0.25 s poll of its Dask futures."""
    import flapcli.study.sweep as sw

    time.sleep(0.6)
    return sw._real_evaluate_batch_csv(*args)


def test_dask_batches_slower_than_the_poll_are_waited_for(tmp_path, monkeypatch):
    """dask.distributed.wait raises TimeoutError where concurrent.futures.wait returns: a sweep
    whose batches take longer than the poll interval used to fail with an empty 'error: '."""
    distributed = pytest.importorskip("dask.distributed")
    import flapcli.study.sweep as sw

    monkeypatch.setattr(sw, "_real_evaluate_batch_csv", sw.evaluate_batch_csv, raising=False)
    monkeypatch.setattr(sw, "evaluate_batch_csv", _slow_batch)
    f = _write(
        tmp_path, "design: grid\nbatch_size: 4\nparameters:\n  mass: {values: [80 mg, 85 mg, 90 mg]}\n"
    )
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=False, dashboard_address=":0"
    ) as c:
        res = runner.invoke(
            app, ["sweep", str(f), "--out", str(tmp_path / "d"), "--dask", c.scheduler_address]
        )
    assert res.exit_code == 0, res.output
    assert len(_rows(tmp_path / "d" / "results.csv")) == 3


def _sweep_cmd(f, out, *extra):
    return [sys.executable, "-m", "flapcli.cli", "sweep", str(f), "--out", str(out), "--workers", "1", *extra]


@pytest.fixture(scope="module")
def flown_sweep(tmp_path_factory):
    """A sweep whose designs each fly a short hover (about a second of work a design), and its
    uninterrupted run, which no test changes (run here: the killed runs are processes, and a
    process flies as this one does, bit for bit, tests/unit/test_kernel_cache.py)."""
    tmp = tmp_path_factory.mktemp("flown")
    f = _write(
        tmp,
        "design: grid\nparameters:\n  mass: {start: 84 mg, stop: 96 mg, num: 6}\n"
        "metrics: [derivatives, {fly: hover.yaml}]\n",
    )
    (tmp / "hover.yaml").write_text(
        "vehicle: veh.yaml\nduration: 0.5 s\nwaypoints:\n  - {time: 0 s, position: [0, 0, 0]}\n"
    )
    full = tmp / "full"
    res = runner.invoke(app, ["sweep", str(f), "--out", str(full), "--workers", "1"])
    assert res.exit_code == 0, res.output
    return f, full


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGINT])
def test_killed_sweep_resumes_to_the_same_rows(tmp_path, flown_sweep, sig):
    """Each design flies a short hover (about a second of work), so when the first row is on
    disk the sweep is seconds from its end: the signal lands midway on any machine."""
    f, full = flown_sweep
    cut = tmp_path / "cut"
    proc = subprocess.Popen(_sweep_cmd(f, cut), stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    res_csv = cut / "results.csv"
    deadline = time.time() + 120
    while time.time() < deadline:  # wait until the first row is on disk
        if res_csv.exists() and res_csv.read_bytes().count(b"\n") >= 2:
            break
        time.sleep(0.02)
    proc.send_signal(sig)
    proc.communicate(timeout=60)
    assert proc.returncode == (130 if sig == signal.SIGINT else -9)
    partial = pd.read_csv(res_csv)  # valid CSV after the kill
    assert 0 < len(partial) < 6
    man = json.loads((cut / "manifest.json").read_text())
    assert man["partial"] is True
    # an --out holding results is refused without --resume (what the folder holds decides, not
    # the process: both run here)
    again = runner.invoke(app, ["sweep", str(f), "--out", str(cut), "--workers", "1"])
    assert again.exit_code == 2 and "--resume" in again.stderr
    done = runner.invoke(app, ["sweep", str(f), "--out", str(cut), "--workers", "1", "--resume"])
    assert done.exit_code == 0, done.output
    assert res_csv.read_bytes() == (full / "results.csv").read_bytes()
    man = json.loads((cut / "manifest.json").read_text())
    assert man["status"] == "complete" and man["designs_skipped_on_resume"] == len(partial)


def test_designs_whose_hover_frequency_leaves_their_frequency_limits_are_invalid(tmp_path):
    """A vehicle file with limits.omega_min above its hover frequency is refused at load; the same
    vehicle made by a sweep was evaluated as ok. The paper vehicle hovers at 120 Hz."""
    f = _write(tmp_path, "parameters: {limits.omega_min: {values: [50 Hz, 100 Hz, 130 Hz]}}\n")
    res = runner.invoke(app, ["sweep", str(f), "--out", str(tmp_path / "o"), "--workers", "1"])
    assert res.exit_code == 0, res.output
    df = pd.read_csv(tmp_path / "o" / "results.csv")
    assert list(df["status"]) == ["ok", "ok", "invalid"]
    assert "hover frequency 120 Hz must lie inside the frequency limits" in df["reason"].iloc[2]
