"""Acceptance: the paper mission flown in air that moves and behind noisy sensors (issue 19,
items 3 and 4). The controller is designed for the paper vehicle in still air as always; each
flight adds one thing to configs/paper_mission.yaml and must stay ``ok`` within the mission's
tolerances (10 mm, 5 deg), measured with ``flapcli fly --json``."""

import json

import pytest
from typer.testing import CliRunner

from flapcli.cli import app

from ..conftest import CONFIGS

runner = CliRunner()

CASES = {
    # a steady 0.3 m/s along +Y: holding station leans the body about 4.7 deg into it once the
    # heading faces +Y (fore/aft drag); the controller trims against it (feedback.wind_trim)
    "steady_wind": "environment: {wind: [0 m/s, 0.3 m/s, 0 m/s]}",
    # a 1-cosine gust of 0.5 m/s peak along +Z lasting 50 ms at t = 2 s, unknown to the controller
    "gust": "environment:\n  gusts: [{start: 2 s, duration: 50 ms, velocity: [0 m/s, 0 m/s, 0.5 m/s],"
    " shape: one_minus_cosine}]",
    # motion capture of 0.1 mm and 0.2 deg, a gyro of 5 deg/s, read once per wingbeat
    "sensor_noise": "sensors: {position_noise: 0.1 mm, attitude_noise: 0.2 deg, rate_noise: 5 deg/s,"
    " seed: 1}",
}


@pytest.mark.slow
@pytest.mark.parametrize("case", sorted(CASES))
def test_paper_mission_in_the_real_world(tmp_path, case):
    text = (CONFIGS / "paper_mission.yaml").read_text()
    text = text.replace("vehicle: paper_vehicle.yaml", f"vehicle: {CONFIGS / 'paper_vehicle.yaml'}")
    f = tmp_path / f"{case}.yaml"
    f.write_text(text + "\n" + CASES[case] + "\n")
    # no figures: the claims are the flight's (test_flight_figures.py draws them)
    args = ["fly", str(f), "--json", "--out", str(tmp_path / "out"), "--format", "csv,none"]
    res = runner.invoke(app, args)
    assert res.exit_code == 0, res.output
    d = json.loads(res.stdout)
    assert d["status"] == "ok", d["warnings"]
    assert d["max_position_error_m"] <= 10e-3
    assert d["max_attitude_error_deg"] <= 5.0
    assert ("environment" in d) == (case != "sensor_noise")
    assert ("sensors" in d) == (case == "sensor_noise")
