"""`flapcli validate` exits 1 when a warning says a valid vehicle cannot be flown (issue 21):
a hover frequency outside the range the controller can be designed for. `fly` of a bare
`length: 12` (12 m, 0.006 Hz) fails in the controller's identification flights after a minute,
so these tests check validate's verdict, not the flight."""

from pathlib import Path

import pytest
from typer.testing import CliRunner

from flapcli.cli import app
from flapcli.config.files import FLYABLE_HOVER_FREQUENCY_HZ

runner = CliRunner()
CORPUS = Path(__file__).resolve().parents[1] / "corpus"


def _vehicle(tmp_path, old, new, name="v.yaml"):
    text = (CORPUS / "vehicle_ok.yaml").read_text()
    assert old in text
    f = tmp_path / name
    f.write_text(text.replace(old, new))
    return f


def _validate(*files):
    return runner.invoke(app, ["validate", *map(str, files)])


def test_a_bare_12_m_wing_is_valid_but_cannot_be_flown(tmp_path):
    f = _vehicle(tmp_path, "length: 15 mm", "length: 12")
    res = _validate(f)
    assert res.exit_code == 1, res.output
    err = res.stderr.strip().splitlines()
    assert any("a unit slip?" in ln for ln in err)
    assert any("hover frequency" in ln and "cannot be flown" in ln for ln in err)
    assert err[-1].startswith("error: 1 of 1 file(s) valid, but a vehicle cannot be flown")
    assert res.stdout.strip() == f"cannot be flown: {f} (vehicle)"


def test_a_mission_flying_it_cannot_be_flown_either(tmp_path):
    _vehicle(tmp_path, "length: 15 mm", "length: 12")
    m = tmp_path / "m.yaml"
    m.write_text("vehicle: v.yaml\nduration: 0.05 s\n")
    res = _validate(m)
    assert res.exit_code == 1 and "cannot be flown" in res.stderr.splitlines()[-1], res.output


def test_a_unit_slip_warning_alone_leaves_validate_at_0(tmp_path):
    """A 0.5 mm chord warns (outside 1 mm - 1 m) but hovers at a few hundred Hz: flyable."""
    f = _vehicle(tmp_path, "chord: 4 mm", "chord: 0.5 mm")
    res = _validate(f)
    assert res.exit_code == 0, res.output
    assert "a unit slip?" in res.stderr and "cannot be flown" not in res.stderr
    assert res.stdout.startswith("ok: ")


def test_an_invalid_file_still_exits_2(tmp_path):
    fly = _vehicle(tmp_path, "length: 15 mm", "length: 12", "a.yaml")
    bad = _vehicle(tmp_path, "mass: 90 mg", "mass: -1 mg", "b.yaml")
    res = _validate(fly, bad)
    assert res.exit_code == 2, res.output
    assert res.stderr.strip().splitlines()[-1] == "1 of 2 file(s) invalid"


@pytest.mark.parametrize("scale, flyable", [(0.5, True), (2.0, True), (1e-6, False), (1e6, False)])
def test_the_verdict_follows_the_hover_frequency_range(tmp_path, scale, flyable):
    """Mass scales the hover frequency as sqrt(m) (lift ~ omega^2 balances m g): 90 mg hovers
    near 110 Hz, so x0.5 and x2 stay inside 10 Hz - 2 kHz, 1e-6 (0.11 Hz) and 1e6 (110 kHz)
    do not."""
    f = _vehicle(tmp_path, "mass: 90 mg", f"mass: {90 * scale:g} mg")
    res = _validate(f)
    assert res.exit_code == (0 if flyable else 1), res.output
    lo, hi = FLYABLE_HOVER_FREQUENCY_HZ
    assert (lo, hi) == (10.0, 2000.0)  # the range validate --help states


def test_the_help_says_when_validate_exits_1():
    text = " ".join(runner.invoke(app, ["validate", "--help"], terminal_width=200).stdout.split())
    assert "1 when all are valid but a warning says a vehicle cannot be flown" in text
