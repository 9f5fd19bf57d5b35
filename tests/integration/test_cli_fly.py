"""`flapcli fly` end to end: outputs, JSON contract, divergence, bad missions."""

import json

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from flapcli.cli import app

from ..conftest import CONFIGS

runner = CliRunner()


def _mission(tmp_path, body: str):
    (tmp_path / "veh.yaml").write_text((CONFIGS / "paper_vehicle.yaml").read_text())
    f = tmp_path / "m.yaml"
    f.write_text("vehicle: veh.yaml\n" + body)
    return f


def test_fly_open_loop_hover(tmp_path):
    out = tmp_path / "f"
    res = runner.invoke(app, ["fly", str(CONFIGS / "open_loop_hover.yaml"), "--out", str(out), "--json"])
    assert res.exit_code == 0, res.output
    data = json.loads(res.stdout)
    assert data["status"] == "ok"
    assert data["simulated_time_s"] == 0.25 and data["cycles"] == 30
    assert data["wall_time_s"] > 0
    ts = pd.read_csv(out / "timeseries.csv")
    for col in (
        "time",
        "X",
        "Y",
        "Z",
        "u",
        "v",
        "w",
        "roll_deg",
        "pitch_deg",
        "yaw_deg",
        "p",
        "q",
        "r",
        "phi_R_deg",
        "phi_L_deg",
        "Fx",
        "Fy",
        "Fz",
        "Mx",
        "My",
        "Mz",
    ):
        assert col in ts.columns
    ctl = pd.read_csv(out / "controls.csv")
    assert list(ctl.columns[:8]) == [
        "cycle",
        "t_start",
        "omega_R",
        "omega_L",
        "delta_R",
        "delta_L",
        "eta_R",
        "eta_L",
    ]
    assert ctl["complete"].sum() == 30  # 0.25 s x 120.05 Hz: a 31st cycle has just begun
    for fig in ("position.png", "attitude.png", "wing_forces.png"):
        assert (out / fig).exists()
    man = json.loads((out / "manifest.json").read_text())
    assert man["status"] == "complete" and not man["partial"]


def test_diverging_flight_exit_1_partial(tmp_path):
    m = _mission(
        tmp_path,
        "duration: 1 s\ncontroller: {type: open_loop, eta: 8 deg}\nsimulation: {max_tilt_deg: 20}\n",
    )
    out = tmp_path / "f"
    res = runner.invoke(app, ["fly", str(m), "--out", str(out), "--json"])
    assert res.exit_code == 1
    data = json.loads(res.stdout)
    assert data["status"] == "diverged" and data["partial"]
    assert "diverged" in res.stderr
    man = json.loads((out / "manifest.json").read_text())
    assert man["status"] == "diverged" and man["partial"]
    ts = pd.read_csv(out / "timeseries.csv")
    assert 0 < ts["time"].iloc[-1] < 1.0


def test_bad_mission_exit_2_nothing_written(tmp_path):
    m = _mission(
        tmp_path,
        "duration: 2 kg\nsimulation: {model: magic, steps_per_cycle: 0}\n"
        "controller: {type: open_loop, delta: 500 rad/s}\n",
    )
    out = tmp_path / "f"
    res = runner.invoke(app, ["fly", str(m), "--out", str(out)])
    assert res.exit_code == 2
    err = res.stderr
    for key in ("duration", "simulation.model", "simulation.steps_per_cycle"):
        assert key in err
    assert len(err.strip().splitlines()) >= 3  # every problem, one line each
    assert not out.exists()


def _fly(args, out):
    res = runner.invoke(app, ["fly", *args, "--out", str(out), "--json"])
    assert res.exit_code == 0, res.output
    return json.loads(res.stdout)


def test_streamed_history_is_the_file_kept_in_memory_writes(tmp_path, monkeypatch):
    """A long flight streams its history to disk as it goes (memory bounded) and keeps only
    every n-th row in memory: the file is byte for byte the one a flight that keeps
    everything writes, the summary is the same (the tracking errors cover every row), and
    the manifest says the history was streamed."""
    import flapcli.report.fly_job as fly_job

    mission = str(CONFIGS / "hover_short.yaml")
    whole = _fly([mission], tmp_path / "whole")
    monkeypatch.setattr(fly_job, "STREAM_ROWS", 100)
    monkeypatch.setattr(fly_job, "KEEP_ROWS", 50)
    streamed = _fly([mission], tmp_path / "streamed")
    a = (tmp_path / "whole" / "timeseries.csv").read_bytes()
    assert a == (tmp_path / "streamed" / "timeseries.csv").read_bytes()
    assert len(a.splitlines()) - 1 > 8 * 50  # the test streams several chunks' worth
    for k in ("max_position_error_m", "final_position_error_m", "mean_aero_power_W", "cycles"):
        assert streamed[k] == whole[k], k
    assert abs(streamed["rms_position_error_m"] / whole["rms_position_error_m"] - 1) < 1e-12
    man = json.loads((tmp_path / "streamed" / "manifest.json").read_text())
    h = man["history"]
    assert h["streamed"] is True and h["kept_every"] > 1
    assert h["rows_written"] == len(a.splitlines()) - 1
    assert "history" not in json.loads((tmp_path / "whole" / "manifest.json").read_text())
    for name in ("position.png", "controls.png"):
        assert (tmp_path / "streamed" / name).stat().st_size > 0


@pytest.mark.skipif(not hasattr(__import__("os"), "fork"), reason="a fork")
@pytest.mark.parametrize("case", ["plain", "sensed", "diverging"])
def test_history_formatted_beside_the_flight_is_the_file_written_after_it(tmp_path, monkeypatch, case):
    """A flight's history formatted by a forked process as the flight records it (in chunks,
    the commanded and, behind sensors, the measured histories beside them) is byte for byte
    the file written from the flight's result after it, and the summary is the same; for a
    flight that diverges too (its partial history)."""
    import flapcli.report.fly_job as fly_job
    import flapcli.report.tables as tables
    import flapcli.sim as sim

    text = (CONFIGS / "hover_short.yaml").read_text().replace("duration: 2 s", "duration: 0.6 s")
    if case != "plain":  # a draught read through noisy sensors: the readings come as it flies
        text += "environment: {wind: [0 m/s, 0.1 m/s, 0.2 m/s]}\n"
        delay = 1 if case == "diverging" else 0  # (a wingbeat late, it tumbles)
        text += f"sensors: {{position_noise: 0.1 mm, attitude_noise: 0.2 deg, delay_cycles: {delay}}}\n"
    (tmp_path / "paper_vehicle.yaml").write_text((CONFIGS / "paper_vehicle.yaml").read_text())
    mission = tmp_path / "m.yaml"
    mission.write_text(text)
    monkeypatch.setattr(sim.Recorder, "CHUNK", 97)  # many chunks, boundaries anywhere in a wingbeat
    forked = []

    class Spy(tables.ForkedTableWriter):
        def __init__(self, *args, **kwargs):
            forked.append(1)
            super().__init__(*args, **kwargs)

    monkeypatch.setattr(tables, "ForkedTableWriter", Spy)
    summaries = {}
    for fork in (True, False):
        monkeypatch.setattr(fly_job, "fork_is_safe", lambda fork=fork: fork)
        out = tmp_path / str(fork)
        res = runner.invoke(app, ["fly", str(mission), "--format", "csv,none", "--out", str(out), "--json"])
        assert res.exit_code == (1 if case == "diverging" else 0), res.output
        summaries[fork] = json.loads(res.stdout)
    assert forked == [1]  # the first flight's history was formatted beside it
    assert summaries[True]["status"] == ("diverged" if case == "diverging" else "ok")
    a, b = ((tmp_path / str(f) / "timeseries.csv").read_bytes() for f in (True, False))
    assert a == b and len(a.splitlines()) > 10 * 97
    if case != "plain":
        assert b"X_meas" in a.split(b"\n", 1)[0]
    for k in summaries[True]:
        if k not in ("wall_time_s", "real_time_factor", "out_dir"):
            assert summaries[True][k] == summaries[False][k], k
    assert sorted(p.name for p in (tmp_path / "True").iterdir()) == sorted(
        p.name for p in (tmp_path / "False").iterdir()
    )


def test_parquet_tables_hold_the_csv_numbers(tmp_path):
    pytest.importorskip("pyarrow")
    from flapcli.averaging import hover_frequency
    from flapcli.control.open_loop import OpenLoop
    from flapcli.report.flight import write_flight_tables
    from flapcli.sim import SimulationSettings, simulate
    from flapcli.vehicle import paper_vehicle

    v = paper_vehicle()
    w0 = hover_frequency(v)
    res = simulate(v, OpenLoop((w0,), (w0,)), 0.05, settings=SimulationSettings(model="quasi_steady"))
    write_flight_tables(tmp_path, res, "csv")
    write_flight_tables(tmp_path, res, "parquet")
    for name in ("timeseries", "controls"):
        c = pd.read_csv(tmp_path / f"{name}.csv")
        p = pd.read_parquet(tmp_path / f"{name}.parquet")
        assert list(c.columns) == list(p.columns)
        num = [k for k in c.columns if c[k].dtype.kind == "f"]
        np.testing.assert_allclose(c[num].to_numpy(), p[num].to_numpy(), rtol=6e-10)  # CSV: 10 digits


def test_figures_are_drawn_in_process_when_the_worker_cannot_start(tmp_path, monkeypatch):
    import flapcli.report.figure_worker as fw

    monkeypatch.delenv("FLAPCLI_FIGURE_PROCESSES")

    def no_child(*a, **k):
        raise OSError("no more processes")

    monkeypatch.setattr(fw.subprocess, "Popen", no_child)
    out = tmp_path / "f"
    _fly([str(CONFIGS / "open_loop_hover.yaml")], out)
    man = json.loads((out / "manifest.json").read_text())
    assert "figures_drawing" not in man["timings_s"]  # drawn here, not by the child
    for name in ("position", "attitude", "controls", "wing_forces"):
        assert (out / f"{name}.png").stat().st_size > 0


def test_no_figure_processes_draws_the_figures_in_this_process(tmp_path, monkeypatch):
    """FLAPCLI_FIGURE_PROCESSES=0 (the suite's setting): no child is started for the figures
    (the command once started one per CPU when the variable said 0)."""
    import flapcli.report.figure_worker as fw

    monkeypatch.setenv("FLAPCLI_FIGURE_PROCESSES", "0")

    def no_child(*a, **k):
        raise AssertionError("a figure child was started")

    monkeypatch.setattr(fw, "FigurePool", no_child)
    out = tmp_path / "f"
    _fly([str(CONFIGS / "open_loop_hover.yaml")], out)
    man = json.loads((out / "manifest.json").read_text())
    assert "figures_drawing" not in man["timings_s"]  # drawn here, not by a child
    for name in ("trajectory", "position", "attitude", "controls", "wing_forces"):
        assert (out / f"{name}.png").stat().st_size > 0


def test_a_failing_figure_worker_is_reported_and_keeps_the_tables(tmp_path, monkeypatch):
    """The child breaks (here: it is handed something it cannot draw): exit 1, one line, the
    tables and summary written, the manifest failed."""
    import flapcli.report.figure_worker as fw

    monkeypatch.delenv("FLAPCLI_FIGURE_PROCESSES")
    real = fw.FigureWorker.submit

    def broken(self, folder, res, mission, formats):
        return real(self, folder, None, mission, formats)

    monkeypatch.setattr(fw.FigureWorker, "submit", broken)
    out = tmp_path / "f"
    res = runner.invoke(app, ["fly", str(CONFIGS / "open_loop_hover.yaml"), "--out", str(out)])
    assert res.exit_code == 1, res.output
    assert "drawing the flight's figures failed" in res.stderr and "Traceback" not in res.output
    assert (out / "timeseries.csv").exists() and (out / "summary.json").exists()
    assert json.loads((out / "manifest.json").read_text())["status"] == "failed"


def test_format_parquet_writes_parquet_tables_and_png_figures(tmp_path):
    pytest.importorskip("pyarrow")
    out = tmp_path / "f"
    data = _fly([str(CONFIGS / "open_loop_hover.yaml"), "--format", "parquet,svg"], out)
    assert data["status"] == "ok"
    names = {p.name for p in out.iterdir()}
    assert {"timeseries.parquet", "controls.parquet", "trajectory.svg", "wing_forces.svg"} <= names
    assert not {"timeseries.csv", "controls.csv", "trajectory.png"} & names
    ts = pd.read_parquet(out / "timeseries.parquet")
    assert ts["time"].iloc[-1] == pytest.approx(data["simulated_time_s"], abs=1e-9)


@pytest.mark.parametrize(
    "fmt, says", [("csv,parquet", "one table format"), ("png,xlsx", "'xlsx'"), ("json", "'json'")]
)
def test_bad_format_exit_2_nothing_written(tmp_path, fmt, says):
    out = tmp_path / "f"
    res = runner.invoke(
        app, ["fly", str(CONFIGS / "open_loop_hover.yaml"), "--out", str(out), "--format", fmt]
    )
    assert res.exit_code == 2 and says in res.stderr and "--format" in res.stderr
    assert len(res.stderr.strip().splitlines()) == 1 and "Traceback" not in res.output
    assert not out.exists()


def test_format_parquet_without_pyarrow_exit_2(tmp_path, monkeypatch):
    import flapcli.report.tables as tables

    monkeypatch.setattr(tables, "parquet_available", lambda: False)
    out = tmp_path / "f"
    res = runner.invoke(
        app, ["fly", str(CONFIGS / "open_loop_hover.yaml"), "--out", str(out), "--format", "parquet"]
    )
    assert res.exit_code == 2 and "pip install 'flapcli[parquet]'" in res.stderr
    assert not out.exists()


def test_format_none_writes_the_tables_and_no_figures(tmp_path):
    out = tmp_path / "f"
    data = _fly([str(CONFIGS / "open_loop_hover.yaml"), "--format", "csv,none"], out)
    assert data["status"] == "ok"
    names = {p.name for p in out.iterdir()}
    assert {"timeseries.csv", "controls.csv", "summary.json", "manifest.json"} <= names
    assert not [n for n in names if n.endswith((".png", ".pdf", ".svg"))]
    res = runner.invoke(
        app,
        ["fly", str(CONFIGS / "open_loop_hover.yaml"), "--out", str(tmp_path / "g"), "--format", "none,png"],
    )
    assert res.exit_code == 2 and "'none'" in res.stderr and not (tmp_path / "g").exists()


@pytest.mark.parametrize("n", ["1", "2"])
def test_figure_children_share_the_figures_out(tmp_path, monkeypatch, n):
    """FLAPCLI_FIGURE_PROCESSES children draw the five figures between them, in parallel with
    the tables; each figure is written once."""
    monkeypatch.setenv("FLAPCLI_FIGURE_PROCESSES", n)
    out = tmp_path / "f"
    _fly([str(CONFIGS / "open_loop_hover.yaml")], out)
    man = json.loads((out / "manifest.json").read_text())
    assert man["timings_s"]["figures_drawing"] > 0  # drawn by the children
    pngs = sorted(p.name for p in out.glob("*.png"))
    assert pngs == sorted(
        f"{k}.png" for k in ("trajectory", "position", "attitude", "controls", "wing_forces")
    )


def test_figure_groups_cover_every_figure_once():
    from flapcli.report.flight import FLIGHT_FIGURE_NAMES, figure_groups

    for n in range(1, 7):
        groups = figure_groups(n)
        assert len(groups) == min(n, 5) and all(groups)
        assert sorted(x for g in groups for x in g) == sorted(FLIGHT_FIGURE_NAMES)


@pytest.mark.parametrize("value", ["-1", "6", "two", "1.5"])
def test_bad_figure_processes_exit_2_nothing_written(tmp_path, monkeypatch, value):
    monkeypatch.setenv("FLAPCLI_FIGURE_PROCESSES", value)
    out = tmp_path / "f"
    res = runner.invoke(app, ["fly", str(CONFIGS / "open_loop_hover.yaml"), "--out", str(out)])
    assert res.exit_code == 2 and "FLAPCLI_FIGURE_PROCESSES" in res.stderr, res.output
    assert not out.exists()
