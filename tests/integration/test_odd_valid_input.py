"""Valid inputs that look hostile: names with markup, escape sequences, NUL bytes, newlines,
bidi overrides, mathtext or 100k characters run cleanly (exit 0) and print as plain, visible
text; odd but valid units, paths and extreme vehicles get a defined outcome, never a traceback."""

import json
import re
from pathlib import Path

import pytest
from typer.testing import CliRunner

from flapcli.cli import app

CORPUS = Path(__file__).resolve().parents[1] / "corpus"
VEHICLE = (CORPUS / "vehicle_ok.yaml").read_text().replace("name: paper-2011\n", "")
runner = CliRunner()
RAW_CONTROL = re.compile(r"[\x00-\x08\x0b-\x1f\x7f-\x9f\u202a-\u202e\u2066-\u2069]")

NAMES = {  # name -> how it must appear on the terminal
    "brackets": ("[/]", "[/]"),
    "markup": ("[bold red]x", "[bold red]x"),
    "ansi": ("\x1b[31mred\x1b[0m\x1b]0;title\x07", "\\x1b[31mred\\x1b[0m\\x1b]0;title\\x07"),
    "nul": ("a\x00b", "a\\x00b"),
    "newline": ("two\nlines", "two\\x0alines"),
    "bidi": ("abc\u202edcba", "abc\\u202edcba"),
    "mathtext": ("$\\undefinedcmd{x}$", "$\\undefinedcmd{x}$"),
}


def _vehicle(tmp_path: Path, name: str) -> Path:
    f = tmp_path / "v.yaml"
    f.write_text(f"name: {json.dumps(name)}\n{VEHICLE}")
    return f


def _clean(res) -> None:
    assert res.exit_code == 0, res.output[-3000:]
    assert "Traceback" not in res.output
    assert not RAW_CONTROL.search(res.stdout.replace("\n", "")), res.stdout[:500]
    assert not RAW_CONTROL.search(res.stderr.replace("\n", "")), res.stderr[:500]
    assert "Glyph" not in res.stderr  # control characters never reach a figure's font


@pytest.mark.parametrize("case", sorted(NAMES))
def test_names_print_as_plain_visible_text(tmp_path, case):
    name, shown = NAMES[case]
    out = tmp_path / "out"
    res = runner.invoke(app, ["derivatives", str(_vehicle(tmp_path, name)), "--out", str(out)])
    _clean(res)
    assert res.stdout.startswith(f"{shown}: hover frequency"), res.stdout[:300]
    assert (out / "B_A1.png").exists()
    assert json.loads((out / "manifest.json").read_text())["config_si"]["vehicle"]["name"] == name


def test_names_in_a_flight_and_a_sweep(tmp_path):
    name, shown = NAMES["ansi"]
    v = _vehicle(tmp_path, "veh")
    m = tmp_path / "m.yaml"
    m.write_text(f"name: {json.dumps(name)}\nvehicle: {v.name}\nduration: 0.05 s\n")
    res = runner.invoke(app, ["fly", str(m), "--out", str(tmp_path / "f"), "--format", "none"])
    _clean(res)
    assert res.stdout.startswith(f"{shown}: status ok")
    s = tmp_path / "s.yaml"
    s.write_text(
        f"name: {json.dumps(NAMES['markup'][0])}\nvehicle: {v.name}\n"
        "parameters: {mass: {values: [80 mg, 90 mg]}}\nmetrics: [derivatives]\n"
    )
    res = runner.invoke(app, ["sweep", str(s), "--out", str(tmp_path / "s"), "--workers", "1"])
    _clean(res)
    assert res.stdout.startswith("[bold red]x: 2 designs")


def test_mathtext_name_in_the_rank_figure(tmp_path):
    """'$\\undefinedcmd{x}$' once reached matplotlib's mathtext parser: ValueError, exit 70."""
    out = tmp_path / "out"
    res = runner.invoke(
        app, ["rank", str(_vehicle(tmp_path, NAMES["mathtext"][0])), "--scheme", "bias", "--out", str(out)]
    )
    _clean(res)
    assert (out / "singular_values.png").exists()


def test_name_of_100k_characters_without_out(tmp_path):
    """The default folder is named after the config: its slug is cut short (a file name is at
    most 255 bytes), and the figure title too (laying out 100k characters took 96 s)."""
    res = runner.invoke(app, ["derivatives", str(_vehicle(tmp_path, "n" * 100_000))])
    _clean(res)
    (folder,) = (tmp_path / "reports").iterdir()
    assert folder.name.startswith("derivatives-nnnn") and len(folder.name) < 100
    assert (folder / "B_A1.png").exists()


# --------------------------------------------------------------------------- odd, valid units
@pytest.mark.parametrize(
    "edit, key, value",
    [
        (("chord: 4 mm", "chord: 4000 µm"), ("wing", "chord"), 4e-3),
        (("chord: 4 mm", "chord: 4000 μm"), ("wing", "chord"), 4e-3),  # Greek mu, not the micro sign
        (("alpha: 45 deg", "alpha: 45 °"), ("wing", "alpha"), 0.7853981633974483),
        (("mass: 90 mg", "mass: 9e-5"), ("mass",), 9e-5),  # unquoted YAML 1.1 exponent: a number
        (("mass: 90 mg", "mass: 9E-5 kg"), ("mass",), 9e-5),
        (("eta_max: 10 deg", "eta_max: 0.174533 rad"), ("limits", "eta_max"), 0.174533),
        (("gravity: 9.81 m/s^2", "gravity: 9.81 m·s**-2"), ("gravity",), 9.81),
        (("air_density: 1.225 kg/m^3", "air_density: 1.225 kg/(m*m*m)"), ("air_density",), 1.225),
    ],
)
def test_valid_unit_spellings(tmp_path, edit, key, value):
    f = tmp_path / "v.yaml"
    text = (CORPUS / "vehicle_ok.yaml").read_text()
    assert edit[0] in text
    f.write_text(text.replace(*edit))
    res = runner.invoke(app, ["validate", str(f)])
    assert res.exit_code == 0, res.output
    from flapcli.config import load_vehicle, vehicle_to_dict

    got = vehicle_to_dict(load_vehicle(f))
    for k in key:
        got = got[k]
    assert got == pytest.approx(value, rel=1e-12)


@pytest.mark.parametrize(
    "value, deg", [("45", 45.0), ("45 deg", 45.0), ("0.5 rad", 28.64788975654116), ("90 °", 90.0)]
)
def test_a_deg_key_takes_degrees_or_an_angle_with_its_unit(tmp_path, value, deg):
    from flapcli.config import load_mission

    (tmp_path / "v.yaml").write_text((CORPUS / "vehicle_ok.yaml").read_text())
    m = tmp_path / "m.yaml"
    m.write_text(
        "vehicle: v.yaml\nduration: 0.05 s\n"
        f"initial: {{attitude_deg: [{value}, 0, 0]}}\nsimulation: {{max_tilt_deg: {value}}}\n"
    )
    mission = load_mission(m)
    assert mission.settings.max_tilt_deg == pytest.approx(deg)
    assert mission.initial.attitude_deg[0] == pytest.approx(deg)


def test_a_bom_before_a_valid_file(tmp_path):
    f = tmp_path / "v.yaml"
    f.write_bytes(b"\xef\xbb\xbf" + (CORPUS / "vehicle_ok.yaml").read_bytes())
    res = runner.invoke(app, ["validate", str(f)])
    assert res.exit_code == 0 and "ok: " in res.stdout, res.output


def test_a_vehicle_up_the_tree_is_allowed_and_noted(tmp_path):
    (tmp_path / "v.yaml").write_text((CORPUS / "vehicle_ok.yaml").read_text())
    (tmp_path / "missions").mkdir()
    m = tmp_path / "missions" / "m.yaml"
    m.write_text("vehicle: ../v.yaml\nduration: 0.05 s\n")
    res = runner.invoke(app, ["validate", str(m)])
    assert res.exit_code == 0, res.output
    assert res.stderr.startswith("note: ") and "outside this file's folder" in res.stderr
    out = tmp_path / "out"
    res = runner.invoke(app, ["fly", str(m), "--out", str(out), "--format", "none"])
    assert res.exit_code == 0, res.output
    assert json.loads((out / "manifest.json").read_text())["inputs"]["vehicle_path_escapes"] is True


# --------------------------------------------------------------------------- extreme vehicles
def test_a_vehicle_of_1e_30_kg_is_admissible_with_warnings(tmp_path):
    f = tmp_path / "v.yaml"
    f.write_text((CORPUS / "vehicle_ok.yaml").read_text().replace("mass: 90 mg", "mass: 1e-30 kg"))
    res = runner.invoke(app, ["derivatives", str(f), "--out", str(tmp_path / "out")])
    assert res.exit_code == 0, res.output
    warnings = [ln for ln in res.stderr.splitlines() if ln.startswith("warning: ")]
    assert any("a unit slip?" in w for w in warnings) and any("hover frequency" in w for w in warnings)


def test_rank_of_a_4_megametre_chord_fails_in_one_line(tmp_path):
    """The SVD does not converge: a run that failed (exit 1), one error line, no traceback."""
    f = tmp_path / "v.yaml"
    f.write_text((CORPUS / "vehicle_ok.yaml").read_text().replace("chord: 4 mm", "chord: 4 Mm"))
    out = tmp_path / "out"
    res = runner.invoke(app, ["rank", str(f), "--out", str(out)])
    assert res.exit_code == 1, res.output
    assert "Traceback" not in res.output
    errors = [ln for ln in res.stderr.splitlines() if ln.startswith("error: ")]
    assert len(errors) == 1 and "SVD did not converge" in errors[0]
    assert json.loads((out / "manifest.json").read_text())["status"] == "failed"
    # the error points at the warnings only when there are some (a 4 Mm chord gets them)
    warned = any(ln.startswith("warning: ") for ln in res.stderr.splitlines())
    assert ("see the warnings above" in errors[0]) == warned


def test_a_failed_computation_without_warnings_does_not_point_at_any(tmp_path, monkeypatch):
    import numpy as np

    import flapcli.analysis

    def broken(*a, **k):
        raise np.linalg.LinAlgError("SVD did not converge")

    monkeypatch.setattr(flapcli.analysis, "rank_analysis", broken)
    res = runner.invoke(app, ["rank", "--out", str(tmp_path / "out")])
    assert res.exit_code == 1, res.output
    assert not [ln for ln in res.stderr.splitlines() if ln.startswith("warning: ")]
    (error,) = [ln for ln in res.stderr.splitlines() if ln.startswith("error: ")]
    assert "SVD did not converge" in error and "warnings above" not in error


def test_names_in_an_optimisation(tmp_path):
    """An optimisation's name is in its figures' titles (mathtext once) and in optimum.yaml."""
    name = NAMES["mathtext"][0] + " " + NAMES["ansi"][0]
    v = _vehicle(tmp_path, "veh")
    o = tmp_path / "o.yaml"
    o.write_text(
        f"name: {json.dumps(name)}\nvehicle: {v.name}\n"
        "variables: {wing.length: {low: 10 mm, high: 20 mm}}\n"
        "objective: {minimize: hover_power_W}\nmax_iterations: 5\n"
    )
    out = tmp_path / "out"
    res = runner.invoke(app, ["optimize", str(o), "--out", str(out)])
    _clean(res)
    assert res.stdout.startswith(f"{NAMES['mathtext'][1]} {NAMES['ansi'][1]}: ")
    assert (out / "convergence.png").exists()
    res = runner.invoke(app, ["validate", str(out / "optimum.yaml")])
    assert res.exit_code == 0, res.output
