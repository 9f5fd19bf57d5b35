"""Issue 15's power numbers in `flapcli derivatives` (human and --json) and in `flapcli fly`'s
summary (the flight's mean aerodynamic power and energy, truth model)."""

import json

import pytest
from typer.testing import CliRunner

from flapcli import power
from flapcli.cli import app
from flapcli.config import load_vehicle

from ..conftest import CONFIGS

runner = CliRunner()


def test_derivatives_json_has_power_loading_and_reynolds_number(tmp_path):
    out = tmp_path / "d"
    res = runner.invoke(
        app, ["derivatives", str(CONFIGS / "paper_vehicle.yaml"), "--out", str(out), "--json"]
    )
    assert res.exit_code == 0, res.output
    data = json.loads(res.stdout)
    v = load_vehicle(CONFIGS / "paper_vehicle.yaml")
    assert data["hover_power_W"] == pytest.approx(power.hover_power(v), rel=1e-12)
    # issue 21: profile 4.8095 mW + induced 0.9481 mW (k = 1.2) = 5.7576 mW, to the digits quoted
    assert data["profile_power_W"] == pytest.approx(4.8095e-3, abs=0.00005e-3)
    assert data["induced_power_W"] == pytest.approx(0.9481e-3, abs=0.00005e-3)
    assert data["hover_power_W"] == pytest.approx(5.7576e-3, abs=0.00005e-3)
    parts = data["profile_power_W"] + data["induced_power_W"]
    assert data["hover_power_W"] == pytest.approx(parts, rel=1e-15)
    assert data["power_loading_N_per_W"] == pytest.approx(v.weight / data["hover_power_W"], rel=1e-12)
    assert data["specific_power_W_per_kg"] == pytest.approx(5.7576e-3 / 90e-6, abs=0.01)
    assert data["reynolds_number"] == pytest.approx(power.reynolds_number(v), rel=1e-12)
    assert round(data["reynolds_number"]) == 703
    keys = ("hover_power_W", "profile_power_W", "induced_power_W", "power_loading_N_per_W", "reynolds_number")
    for key in keys:
        assert key in data["units"]
    assert data["units"]["hover_power_W"].startswith("W")
    # the same numbers in summary.json, and every key the command had before is still there
    on_disk = json.loads((out / "summary.json").read_text())
    assert on_disk["hover_power_W"] == data["hover_power_W"]
    for key in ("omega0_rad_s", "B_A1", "B_A2", "rank", "max_rel_diff", "B_A1_realizable"):
        assert key in data


def test_derivatives_human_output_prints_the_power_line():
    res = runner.invoke(app, ["derivatives"])
    assert res.exit_code == 0, res.output
    text = " ".join(res.stdout.split())  # the console may wrap long lines
    assert "hover power 5.7576 mW (profile 4.8095 mW + induced 0.9481 mW)" in text
    assert "power loading 0.1533 N/W" in text and "63.97 W/kg" in text
    assert "Reynolds number 703" in text


def test_fly_summary_has_the_flights_aerodynamic_power_and_energy(tmp_path):
    out = tmp_path / "f"
    res = runner.invoke(
        app, ["fly", str(CONFIGS / "open_loop_hover.yaml"), "--out", str(out), "--json", "--format", "none"]
    )
    assert res.exit_code == 0, res.output
    data = json.loads(res.stdout)
    v = load_vehicle(CONFIGS / "paper_vehicle.yaml")
    # an open-loop hover on its periodic orbit costs the profile power (the body barely moves;
    # the blade-element model has no wake, hence no induced power)
    assert data["mean_aero_power_W"] == pytest.approx(power.profile_power(v), rel=2e-3)
    assert data["aero_energy_J"] == pytest.approx(
        data["mean_aero_power_W"] * data["simulated_time_s"], rel=1e-12
    )
    assert data["mean_aero_power_into_air_W"] == pytest.approx(data["mean_aero_power_W"], rel=1e-3)
    assert data["aero_power_model"] == "truth" and "aero_power_note" not in data
    assert json.loads((out / "summary.json").read_text())["aero_energy_J"] == data["aero_energy_J"]
    for key in ("status", "simulated_time_s", "cycles", "final_position_m", "max_abs_bias_deg"):
        assert key in data


def test_fly_power_of_another_model_is_the_truth_models_and_says_so(tmp_path):
    (tmp_path / "veh.yaml").write_text((CONFIGS / "paper_vehicle.yaml").read_text())
    m = tmp_path / "m.yaml"
    m.write_text(
        "vehicle: veh.yaml\nduration: 0.1 s\ncontroller: {type: open_loop}\n"
        "simulation: {model: quasi_steady}\n"
    )
    res = runner.invoke(app, ["fly", str(m), "--out", str(tmp_path / "f"), "--format", "none"])
    assert res.exit_code == 0, res.output
    text = " ".join(res.stdout.split())
    assert "mean aerodynamic power 4.8" in text and "mJ over 0.100 s" in text
    assert "after the fact: the flight flew quasi_steady" in text
    data = json.loads((tmp_path / "f" / "summary.json").read_text())
    assert data["model"] == "quasi_steady" and data["aero_power_model"] == "truth"
    assert "quasi_steady" in data["aero_power_note"]
