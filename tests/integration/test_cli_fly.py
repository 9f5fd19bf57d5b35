"""`flapcli fly` end to end: outputs, JSON contract, divergence, bad missions."""

import json

import pandas as pd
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
