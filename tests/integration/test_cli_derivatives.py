"""`flapcli derivatives` end to end (CliRunner), outputs and bad input."""

import json

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from flapcli.cli import app

from ..conftest import CONFIGS

runner = CliRunner()

CSV_COLUMNS = ["output", "input", "closed_form", "numerical", "abs_diff", "rel_diff", "unit"]


def test_derivatives_json_and_files(tmp_path):
    out = tmp_path / "d"
    res = runner.invoke(
        app, ["derivatives", str(CONFIGS / "paper_vehicle.yaml"), "--out", str(out), "--json"]
    )
    assert res.exit_code == 0, res.output
    data = json.loads(res.stdout)
    for key in (
        "omega0_rad_s",
        "hover_frequency_hz",
        "IA_m4",
        "xcp_m",
        "ycp_m",
        "kL",
        "kD",
        "rank",
        "singular_values",
        "B_A1",
        "B_A2",
        "max_rel_diff",
        "B_A1_realizable",
        "B_A2_realizable",
    ):
        assert key in data
    assert data["omega0_rad_s"] == pytest.approx(754.28, abs=0.005)
    assert data["rank"] == 6
    assert np.shape(data["B_A1"]) == (6, 6) and np.shape(data["B_A2"]) == (6, 2)
    assert data["max_rel_diff"] < 1e-6
    df = pd.read_csv(out / "derivatives.csv")
    assert list(df.columns[: len(CSV_COLUMNS)]) == CSV_COLUMNS
    assert set(df["output"]) == {"Fx", "Fy", "Fz", "Mx", "My", "Mz"}
    assert len(df[df["timing"] == "paper"]) == 48
    assert (out / "B_A1.png").stat().st_size > 1000
    man = json.loads((out / "manifest.json").read_text())
    assert man["status"] == "complete" and man["partial"] is False
    assert man["config_si"]["vehicle"]["mass"] == pytest.approx(90e-6)


def test_default_vehicle_and_table(tmp_path):
    res = runner.invoke(app, ["derivatives", "--timing", "realizable"])
    assert res.exit_code == 0, res.output
    assert "754.28 rad/s" in res.stdout and "rank B_A1 = 6" in res.stdout
    assert "realizable" in res.stdout
    # without --out each run gets its own folder: running twice never fails
    res2 = runner.invoke(app, ["derivatives"])
    assert res2.exit_code == 0
    folders = list((tmp_path / "reports").iterdir())
    assert len(folders) == 2


def test_explicit_out_with_results_is_refused_without_force(tmp_path):
    out = tmp_path / "d"
    assert runner.invoke(app, ["derivatives", "--out", str(out)]).exit_code == 0
    res = runner.invoke(app, ["derivatives", "--out", str(out)])
    assert res.exit_code == 2 and "--force" in res.stderr
    assert runner.invoke(app, ["derivatives", "--out", str(out), "--force"]).exit_code == 0


def test_shipped_config_equals_packaged_default():
    from flapcli.cli import default_vehicle_path

    assert default_vehicle_path().read_text() == (CONFIGS / "paper_vehicle.yaml").read_text()


@pytest.mark.parametrize(
    "text, field",
    [
        (
            "mass: 90 mg\nbody: {height: 14 mm, width: 8 mm, depth: 3 mm}\n"
            "wing: {chord: 4 kg, taper_start: 3 mm, length: 15 mm, alpha: 45 deg}\n"
            "wing_root: {x: 2 mm, y: 4 mm, z: 0 mm}\n",
            "wing.chord",
        ),
        (
            "mass: -90 mg\nbody: {height: 14 mm, width: 8 mm, depth: 3 mm}\n"
            "wing: {chord: 4 mm, taper_start: 3 mm, length: 15 mm, alpha: 45 deg}\n"
            "wing_root: {x: 2 mm, y: 4 mm, z: 0 mm}\n",
            "mass",
        ),
        (
            "mass: 90 mg\nbody: {height: 14 mm, width: 8 mm, depth: 3 mm}\n"
            # beyond the tip (a rectangular wing, taper_start == length, is admissible)
            "wing: {chord: 4 mm, taper_start: 16 mm, length: 15 mm, alpha: 45 deg}\n"
            "wing_root: {x: 2 mm, y: 4 mm, z: 0 mm}\n",
            "wing.taper_start",
        ),
        (
            "mass: 90 mg\nbody: {height: 14 mm, width: 8 mm, depth: 3 mm}\n"
            "wing: {chord: 4 mm, taper_start: 3 mm, length: 15 mm, alpha: 95 deg}\n"
            "wing_root: {x: 2 mm, y: 4 mm, z: 0 mm}\n",
            "wing.alpha",
        ),
        (
            "mass: 90 mg\nbdy: {height: 14 mm, width: 8 mm, depth: 3 mm}\n"
            "wing: {chord: 4 mm, taper_start: 3 mm, length: 15 mm, alpha: 45 deg}\n"
            "wing_root: {x: 2 mm, y: 4 mm, z: 0 mm}\n",
            "bdy",
        ),
        ("mass: [90 mg\n", "invalid YAML"),
    ],
)
def test_bad_vehicle_exit_2_one_line_nothing_written(tmp_path, text, field):
    f = tmp_path / "bad.yaml"
    f.write_text(text)
    out = tmp_path / "out"
    res = runner.invoke(app, ["derivatives", str(f), "--out", str(out)])
    assert res.exit_code == 2
    assert "Traceback" not in res.output
    assert str(f) in res.stderr and field in res.stderr
    assert not out.exists()
    assert not (tmp_path / "reports").exists()


def test_missing_file(tmp_path):
    res = runner.invoke(app, ["derivatives", str(tmp_path / "nope.yaml")])
    assert res.exit_code == 2 and "file not found" in res.stderr
