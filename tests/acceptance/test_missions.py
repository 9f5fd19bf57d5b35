"""Acceptance: the paper's Sec. VII flight with the truth model (issue 7's "done when").

Source of the targets: the paper (Oppenheimer, Doman & Sigthorsson 2011, Sec. VII: trim about
120 Hz, bias about 3 deg) and the project's mission criteria.
"""

import json

import pytest
from typer.testing import CliRunner

from flapcli.cli import app

from ..conftest import CONFIGS, KICK_YAML

runner = CliRunner()


def _fly(tmp_path, path, allocation=None):
    f = path
    if allocation:
        text = path.read_text().replace("allocation: hover", f"allocation: {allocation}")
        text = text.replace("vehicle: paper_vehicle.yaml", f"vehicle: {CONFIGS / 'paper_vehicle.yaml'}")
        f = tmp_path / f"m_{allocation}.yaml"
        f.write_text(text)
    # no figures: the claims are the flight's (tests/integration/test_flight_figures.py draws them;
    # drawing the paper mission's five costs more than flying it)
    res = runner.invoke(app, ["fly", str(f), "--json", "--out", str(tmp_path / "out"), "--format", "none"])
    assert res.exit_code == 0, res.output
    return json.loads(res.stdout)


@pytest.mark.slow
@pytest.mark.parametrize("allocation", ["hover", "scheduled"])
def test_paper_mission(tmp_path, allocation):
    d = _fly(tmp_path, CONFIGS / "paper_mission.yaml", allocation)
    assert d["status"] == "ok"
    assert d["trim_frequency_hz"] == pytest.approx(120.0, abs=1.0)
    assert d["max_position_error_m"] <= 5e-3
    assert d["final_position_error_m"] <= 1e-3
    assert d["max_attitude_error_deg"] <= 5.0
    assert d["max_abs_bias_deg"] < 10.0
    for key in ("rms_position_error_m", "simulated_time_s", "wall_time_s", "cycles"):
        assert key in d


@pytest.mark.slow
def test_box_mission_and_hover(tmp_path):
    d = _fly(tmp_path, CONFIGS / "box_mission.yaml")
    assert d["status"] == "ok" and d["max_position_error_m"] <= 5e-3
    assert d["max_attitude_error_deg"] <= 5.0 and d["final_position_error_m"] <= 1e-3
    # the hover starts with a small asymmetric kick (a tilt and a rate)
    text = (CONFIGS / "hover.yaml").read_text()
    text = text.replace("vehicle: paper_vehicle.yaml", f"vehicle: {CONFIGS / 'paper_vehicle.yaml'}")
    (tmp_path / "hover.yaml").write_text(text + KICK_YAML)
    h = _fly(tmp_path / "h", tmp_path / "hover.yaml")
    assert h["status"] == "ok" and h["max_position_error_m"] <= 0.5e-3


@pytest.mark.slow
def test_controller_on_the_quasi_steady_model_uses_its_own_derivatives():
    """The design model follows the model flown: on the quasi-steady plant (no body-motion
    aerodynamics) the phase loads are zero (not identified there: the quasi-steady loads do
    not depend on the wings' phase; identified anyway they are ~8e-12 N m/rad) and the
    attitude is held as on truth."""
    from dataclasses import replace

    from flapcli.config import load_mission
    from flapcli.fly_mission import build_controller
    from flapcli.sim import simulate

    m = load_mission(CONFIGS / "paper_mission.yaml")
    m = replace(m, settings=replace(m.settings, model="quasi_steady"))
    c = build_controller(m)
    # truth model: dFy/dtheta ~ 5.4e-6 N/rad, dMz/dtheta ~ 8.6e-7 N m/rad; here none
    assert abs(c.phase_wrench[1]) < 5.4e-8 and abs(c.phase_wrench[5]) < 8.6e-9
    r = simulate(m.vehicle, c, m.duration, m.initial, m.settings)
    s = c.summary(r)
    assert r.status == "ok" and s["max_attitude_error_deg"] < 5.0
    assert s["max_position_error_m"] < 5e-3 and c.closed_loop_radius < 1.0
