"""Bare numbers are SI (issue 21 item 2, issue 22 item 6): where that is probably a slip,
flapcli says so, naming the key and the unit it assumed."""

import pytest
from typer.testing import CliRunner

from flapcli.cli import app

from ..conftest import CONFIGS

runner = CliRunner()


def _mission(tmp_path, waypoint_extra="", controller_extra=""):
    (tmp_path / "veh.yaml").write_text((CONFIGS / "paper_vehicle.yaml").read_text())
    f = tmp_path / "m.yaml"
    f.write_text(
        "vehicle: veh.yaml\nduration: 1 s\n"
        f"waypoints:\n  - {{time: 0 s, position: [0 mm, 0 mm, 0 mm]{waypoint_extra}}}\n"
        f"controller: {{type: wingbeat, allocation: hover{controller_extra}}}\n"
    )
    return f


def _validate(f):
    return runner.invoke(app, ["validate", str(f)])


@pytest.mark.parametrize("heading", ["-90", "7", "400"])
def test_a_bare_heading_beyond_a_turn_is_refused_naming_the_key_and_radians(tmp_path, heading):
    res = _validate(_mission(tmp_path, f", heading: {heading}"))
    assert res.exit_code == 2
    assert "waypoints[0].heading" in res.stderr and "radians" in res.stderr
    assert f"write '{heading} deg'" in res.stderr and "Traceback" not in res.output


@pytest.mark.parametrize("heading", ["-90 deg", "1.5", "-6.2"])
def test_headings_with_a_unit_or_within_a_turn_pass(tmp_path, heading):
    res = _validate(_mission(tmp_path, f", heading: {heading}"))
    assert res.exit_code == 0, res.output
    assert "radians" not in res.output


def test_a_bare_angle_beyond_a_turn_warns_at_other_keys(tmp_path):
    """eta_max: 7 is 7 rad (401 deg): refused by its bound, and the error says it was read as
    radians; alpha: 45 likewise."""
    text = (CONFIGS / "paper_vehicle.yaml").read_text()
    f = tmp_path / "v.yaml"
    f.write_text(text.replace("alpha: 45 deg", "alpha: 45"))
    res = _validate(f)
    assert res.exit_code == 2
    assert "wing.alpha" in res.stderr and "2578" in res.stderr
    assert "the bare number 45 was read in SI, as radians; write '45 deg'" in res.stderr


def test_a_bare_tolerance_outside_its_plausible_range_warns_naming_the_unit(tmp_path):
    res = _validate(_mission(tmp_path, controller_extra=", tolerance: {attitude: 5}"))
    assert res.exit_code == 0, res.output  # admissible, probably not meant
    assert "controller.tolerance.attitude" in res.stderr and "a bare 5 is read in rad" in res.stderr
    ok = _validate(_mission(tmp_path, controller_extra=", tolerance: {attitude: 5 deg}"))
    assert "tolerance" not in ok.stderr


def test_bare_bounds_and_std_that_are_slips_warn(tmp_path):
    (tmp_path / "veh.yaml").write_text((CONFIGS / "paper_vehicle.yaml").read_text())
    s = tmp_path / "s.yaml"
    s.write_text(
        "vehicle: veh.yaml\ndesign: lhs\nsamples: 8\nparameters:\n"
        "  mass: {distribution: normal, mean: 90 mg, std: 3}\n  wing.chord: {low: 3 mm, high: 5 mm}\n"
        "metrics: [power]\n"
    )
    res = _validate(s)
    assert "parameters.mass.std" in res.stderr and "3 kg" in res.stderr
    o = tmp_path / "o.yaml"
    o.write_text(
        "vehicle: veh.yaml\nvariables:\n  wing.length: {low: 10, high: 20}\n"
        "objective: {minimize: hover_power_W}\n"
    )
    res = _validate(o)
    assert "variables.wing.length.low" in res.stderr and "10 m" in res.stderr
    # in SI and plausible: silent
    o.write_text(
        "vehicle: veh.yaml\nvariables:\n  wing.length: {low: 0.01, high: 0.02}\n"
        "objective: {minimize: hover_power_W}\n"
    )
    assert "bare" not in _validate(o).stderr
