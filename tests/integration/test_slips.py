"""Admissible but absurd inputs warn, naming the key (issue 22 item 6): dimensions, roots,
inertia, air, gravity, scaling and durations a unit slip away from a vehicle; numpy's
floating-point warnings are said once, in the user's terms; a study whose every design is
invalid is an error; an empty --out is refused in one line. Each goes through ``validate``
and the command that runs it, in this process."""

import pytest
from typer.testing import CliRunner

from flapcli.cli import app

from ..conftest import CONFIGS

runner = CliRunner()
PAPER = (CONFIGS / "paper_vehicle.yaml").read_text()


def _vehicle(tmp_path, old: str, new: str):
    assert old in PAPER, old
    f = tmp_path / "v.yaml"
    f.write_text(PAPER.replace(old, new))
    return f


def _warnings(res) -> list[str]:
    return [ln for ln in res.stderr.splitlines() if ln.startswith("warning: ")]


G = "gravity: 9.81 m/s^2"
SLIPS = {  # name -> (replace, by, the key named, words of the warning)
    "body height 1e-9 mm": ("height: 14 mm", "height: 1e-9 mm", "body.height", "0.1 mm - 1 m"),
    "body width 1 km": ("width: 8 mm", "width: 1 km", "body.width", "0.1 mm - 1 m"),
    "body depth 3 m": ("depth: 3 mm", "depth: 3", "body.depth", "0.1 mm - 1 m"),
    "wing root 1 km out": ("x: 2 mm", "x: 1 km", "wing_root", "beyond 1 m"),
    "wing root y 5 m": ("y: 4 mm", "y: 5 m", "wing_root", "beyond 1 m"),
    "left root 2 m out": (G, G + "\nwing_root_left: {x: 2 mm, y: -2 m, z: 0 mm}", "wing_root_left", "1 m"),
    "inertia 1e-30": (G, G + "\ninertia: [1e-30 kg m^2, 1e-30 kg m^2, 1e-30 kg m^2]", "inertia", "box"),
    "inertia 1 kg m^2": (G, G + "\ninertia: [1, 1, 1]", "inertia", "box"),
    "viscosity 1e-300": (G, G + "\nair_viscosity: 1e-300 Pa s", "air_viscosity", "Pa s"),
    "viscosity of honey": (G, G + "\nair_viscosity: 10 Pa s", "air_viscosity", "Pa s"),
    "density of water": ("air_density: 1.225 kg/m^3", "air_density: 1000 kg/m^3", "air_density", "kg/m^3"),
    "density 1e-3": ("air_density: 1.225 kg/m^3", "air_density: 1e-3 kg/m^3", "air_density", "kg/m^3"),
    "gravity in g": (G, "gravity: 1000 m/s^2", "gravity", "m/s^2"),
    "inertia scale 50": (G, G + "\ninertia_scale: 50", "inertia_scale", "factor"),
    "inertia scale 0.01": (G, G + "\ninertia_scale: 0.01", "inertia_scale", "factor"),
    "moment scale 1e9": (G, G + "\nscaling: {moment: 1e9 N m}", "scaling.moment", "N m"),
    "force scale 1 MN": (G, G + "\nscaling: {force: 1 MN}", "scaling.force", "N"),
    "bobweight 1 m": (G, G + "\nscaling: {bobweight_travel: 1 m}", "scaling.bobweight_travel", "m"),
}


@pytest.mark.parametrize("case", sorted(SLIPS))
def test_an_absurd_but_admissible_vehicle_warns_naming_the_key(tmp_path, case):
    old, new, key, words = SLIPS[case]
    f = _vehicle(tmp_path, old, new)
    res = runner.invoke(app, ["validate", str(f)])
    assert res.exit_code in (0, 1), res.output  # 1: valid but it cannot be flown (said too)
    hits = [w for w in _warnings(res) if f": {key}: " in w]
    assert hits and words in hits[0] and "a unit slip?" in hits[0], res.stderr
    res = runner.invoke(app, ["derivatives", str(f), "--out", str(tmp_path / "o")])
    assert "Traceback" not in res.output and res.exit_code in (0, 1), res.output
    assert any(f": {key}: " in w for w in _warnings(res)), res.stderr
    for ln in res.stderr.splitlines():  # numpy's own words never stand alone
        assert not ln.startswith("warning: overflow encountered"), ln


def test_the_paper_vehicle_and_every_shipped_config_warn_of_nothing():
    res = runner.invoke(app, ["validate", *map(str, sorted(CONFIGS.glob("*.yaml")))])
    assert res.exit_code == 0 and _warnings(res) == [], res.stderr


@pytest.mark.parametrize("duration", ["1e-9 s", "1 us", "0.001"])
def test_a_mission_shorter_than_a_wingbeat_warns_naming_duration(tmp_path, duration):
    (tmp_path / "v.yaml").write_text(PAPER)
    m = tmp_path / "m.yaml"
    m.write_text(f"vehicle: v.yaml\nduration: {duration}\n")
    for args in (["validate", str(m)], ["fly", str(m), "--out", str(tmp_path / "o")]):
        res = runner.invoke(app, args)
        assert res.exit_code == 0, res.output
        (w,) = [w for w in _warnings(res) if ": duration: " in w]
        assert "shorter than one wingbeat" in w


def test_numpy_floating_point_warnings_are_one_line_in_the_user_s_terms(tmp_path):
    """A 1e200 m chord: numpy said "overflow encountered in square" (and eight more lines);
    now one line says the arithmetic overflowed and names the key warned about."""
    f = _vehicle(tmp_path, "chord: 4 mm", "chord: 1e200 m")
    res = runner.invoke(app, ["derivatives", str(f), "--out", str(tmp_path / "o")])
    assert res.exit_code == 1 and "Traceback" not in res.output, res.output
    lines = res.stderr.splitlines()
    assert not [ln for ln in lines if ln.startswith("warning: overflow") or ln.startswith("warning: invalid")]
    (note,) = [ln for ln in lines if "the arithmetic" in ln]
    assert "overflowed" in note and "wing.chord" in note and "numpy: overflow encountered" in note
    assert lines.index(note) < len(lines) - 1 and lines[-1].startswith("error: ")  # before the error


@pytest.mark.parametrize(
    "design, parameter",
    [
        ("grid", "wing.taper_start: {values: [20 mm, 30 mm]}"),
        ("lhs\nsamples: 8", "wing.taper_start: {low: 20 mm, high: 30 mm}"),
        ("random\nsamples: 8", "mass: {distribution: normal, mean: -90 mg, std: 5 mg}"),
        ("monte_carlo\nsamples: 8", "wing.alpha: {low: 95 deg, high: 100 deg}"),
    ],
    ids=["grid", "lhs", "normal-negative-mass", "monte-carlo"],
)
def test_a_study_whose_every_design_is_invalid_is_an_error(tmp_path, design, parameter):
    (tmp_path / "v.yaml").write_text(PAPER)
    s = tmp_path / "s.yaml"
    s.write_text(f"vehicle: v.yaml\ndesign: {design}\nparameters:\n  {parameter}\nmetrics: [derivatives]\n")
    assert runner.invoke(app, ["validate", str(s)]).exit_code == 0  # each design is checked as it runs
    res = runner.invoke(app, ["sweep", str(s), "--out", str(tmp_path / "o"), "--workers", "1"])
    assert res.exit_code == 1, res.output
    errors = [ln for ln in res.stderr.splitlines() if ln.startswith("error: ")]
    assert len(errors) == 1 and "every one of the" in errors[0] and "is invalid" in errors[0], res.stderr
    assert "Traceback" not in res.output


def test_a_study_with_one_valid_design_is_not_an_error(tmp_path):
    (tmp_path / "v.yaml").write_text(PAPER)
    s = tmp_path / "s.yaml"
    s.write_text(
        "vehicle: v.yaml\ndesign: grid\nparameters:\n  wing.taper_start: {values: [3 mm, 30 mm]}\n"
        "metrics: [derivatives]\n"
    )
    res = runner.invoke(app, ["sweep", str(s), "--out", str(tmp_path / "o"), "--workers", "1"])
    assert res.exit_code == 0, res.output


@pytest.mark.parametrize("command", ["derivatives", "rank", "fly", "sweep", "optimize"])
def test_an_empty_out_is_one_line_naming_out_for_every_command(tmp_path, monkeypatch, command):
    monkeypatch.chdir(tmp_path)
    args = {"fly": [str(CONFIGS / "hover_short.yaml")], "sweep": [str(CONFIGS / "sweep_wing.yaml")]}
    args["optimize"] = [str(CONFIGS / "min_power.yaml")]
    res = runner.invoke(app, [command, *args.get(command, []), "--out", ""])
    assert res.exit_code == 2, res.output
    assert res.stderr.splitlines() == ["error: --out: is empty; give a folder (--out . for the current one)"]
    assert list(tmp_path.iterdir()) == []


# --------------------------------------------------------------------------- libraries' variables
@pytest.mark.parametrize("value", ["0", "-1", "abc", "1.5", "²", ""])
@pytest.mark.parametrize("command", ["derivatives", "fly"])
def test_numba_num_threads_is_input_refused_by_name(tmp_path, command, value):
    """NUMBA_NUM_THREADS=0 was an internal error (numba's ValueError at its first parallel
    call); 'abc' a warning carrying numba's traceback."""
    args = [str(CONFIGS / "hover_short.yaml")] if command == "fly" else []
    res = runner.invoke(app, [command, *args, "--out", str(tmp_path / "o")], env={"NUMBA_NUM_THREADS": value})
    assert res.exit_code == 2, res.output
    (line,) = res.stderr.splitlines()
    assert line.startswith("error: NUMBA_NUM_THREADS: ") and "whole number" in line
    assert not (tmp_path / "o").exists()


def test_a_numba_variable_it_cannot_parse_is_one_warning_line(tmp_path):
    import os
    import subprocess
    import sys
    from pathlib import Path

    flapcli = str(Path(sys.executable).parent / "flapcli")
    env = {**os.environ, "NUMBA_OPT": "fast please"}
    res = subprocess.run(
        [flapcli, "fly", str(CONFIGS / "hover_short.yaml"), "--out", str(tmp_path / "o"), "--format", "none"],
        capture_output=True,
        text=True,
        env=env,
        timeout=600,
    )
    assert res.returncode == 0, res.stderr
    (w,) = [ln for ln in res.stderr.splitlines() if "NUMBA_OPT" in ln]
    assert w.startswith("warning: Environment variable 'NUMBA_OPT'") and w.endswith("It is ignored.")
    assert "Traceback" not in res.stderr
