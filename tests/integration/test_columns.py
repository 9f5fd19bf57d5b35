"""Units in every name or in the one registry: every column and JSON key each command writes
has its unit and meaning in flapcli.report.columns, its folder's columns.json says them, and
docs/reference/outputs.md is generated from the same registry."""

import json

import pytest
from typer.testing import CliRunner

from flapcli.cli import app
from flapcli.report.columns import (
    COMMAND_FILES,
    FILES,
    UNDOCUMENTED,
    csv_columns,
    describe,
    json_keys,
    page,
)

from ..conftest import CONFIGS, ROOT

runner = CliRunner()

MISSION = """vehicle: veh.yaml
duration: 0.3 s
waypoints: [{time: 0 s, position: [0 mm, 0 mm, 0 mm]}, {time: 0.25 s, position: [0.2 mm, 0 mm, 0 mm]}]
"""


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """One folder per command and kind of run."""
    tmp = tmp_path_factory.mktemp("runs")
    (tmp / "veh.yaml").write_text((CONFIGS / "paper_vehicle.yaml").read_text())
    (tmp / "m.yaml").write_text(MISSION)
    (tmp / "grid.yaml").write_text(
        "vehicle: veh.yaml\nparameters:\n  wing.length: {values: [14 mm, 16 mm]}\n"
        "  wing.chord: {values: [3 mm, 4 mm]}\n"
    )
    (tmp / "lhs.yaml").write_text(
        "vehicle: veh.yaml\ndesign: lhs\nsamples: 6\nparameters: {mass: {low: 85 mg, high: 95 mg}}\n"
        "metrics: [power, {fly: m.yaml}]\n"
    )
    (tmp / "sobol.yaml").write_text(
        "vehicle: veh.yaml\ndesign: sobol\nsamples: 8\n"
        "parameters: {wing.length: {low: 14 mm, high: 16 mm}, wing.alpha: {low: 40 deg, high: 50 deg}}\n"
        "metrics: [derivatives, power]\n"
    )
    (tmp / "opt.yaml").write_text(
        (CONFIGS / "min_power.yaml").read_text().replace("paper_vehicle.yaml", "veh.yaml")
    )
    (tmp / "front.yaml").write_text(
        "vehicle: veh.yaml\nvariables: {wing.length: {low: 12 mm, high: 18 mm}}\n"
        "pareto: {objectives: [{minimize: hover_power_W}, {maximize: hover_frequency_hz}], points: 3}\n"
    )
    jobs = {
        "derivatives": ["derivatives", "--stability"],
        "rank": ["rank"],
        "fly": ["fly", str(tmp / "m.yaml")],
        "fly-open": ["fly", str(CONFIGS / "open_loop_hover.yaml")],
        "sweep-grid": ["sweep", str(tmp / "grid.yaml"), "--workers", "1"],
        "sweep-lhs": ["sweep", str(tmp / "lhs.yaml"), "--workers", "1"],
        "sweep-sobol": ["sweep", str(tmp / "sobol.yaml"), "--workers", "1"],
        "optimize": ["optimize", str(tmp / "opt.yaml")],
        "pareto": ["optimize", str(tmp / "front.yaml")],
    }
    out = {}
    for name, args in jobs.items():
        folder = tmp / name
        res = runner.invoke(app, [*args, "--out", str(folder), "--json"])
        assert res.exit_code == 0, (name, res.output)
        out[name] = (args[0], folder, json.loads(res.stdout))
    return out


def _written(folder):
    for p in sorted(folder.iterdir()):
        if p.suffix == ".csv":
            yield p.name, csv_columns(p)
        elif p.suffix == ".json" and p.name != "columns.json":
            yield p.name, json_keys(json.loads(p.read_text()))


def test_every_column_and_key_is_documented_and_in_columns_json(runs):
    seen = set()
    for name, (command, folder, stdout) in runs.items():
        side = json.loads((folder / "columns.json").read_text())
        assert side["command"] == command
        written = dict(_written(folder))
        assert set(side["files"]) == set(written), name
        for file, cols in written.items():
            assert list(side["files"][file]) == cols, (name, file)  # every column, in order
            for c in cols:
                entry = side["files"][file][c]
                assert entry["meaning"] != UNDOCUMENTED and entry["unit"], (name, file, c)
            seen.add((command, file))
        for key in json_keys(stdout):  # what --json prints (out_dir and all)
            if command in ("fly", "derivatives", "sweep"):
                assert describe(command, "summary.json", key), (name, key)
    for cmd, files in COMMAND_FILES.items():
        for f in files:
            assert (cmd, f) in FILES
            assert cmd == "*" or (cmd, f) in seen, (cmd, f)  # no file documented that none writes


def test_units_are_the_ones_of_the_numbers(runs):
    _, folder, _ = runs["fly"]
    side = json.loads((folder / "columns.json").read_text())["files"]
    assert side["controls.csv"]["eta_R"]["unit"] == "deg"  # not SI: the sidecar says so
    assert side["controls.csv"]["omega_R"]["unit"] == "rad/s"
    assert side["timeseries.csv"]["roll_deg"]["unit"] == "deg" and side["timeseries.csv"]["X"]["unit"] == "m"
    assert side["summary.json"]["cycles_left"]["meaning"].startswith("complete left-wing cycles")
    assert side["summary.json"]["tolerance.attitude"]["unit"] == "rad"
    _, folder, _ = runs["sweep-grid"]
    res = json.loads((folder / "columns.json").read_text())["files"]["results.csv"]
    assert res["wing.length"]["unit"] == "m" and res["kL"]["unit"] == "N s^2/rad^2"
    assert res["hover_power_W"]["unit"] == "W" and res["sv_bias_6"]["unit"] == "1"
    _, folder, _ = runs["derivatives"]
    d = json.loads((folder / "columns.json").read_text())["files"]
    assert d["stability.csv"]["u"]["unit"] == "(unit_uvw)" and "unit_uvw" in d["stability.csv"]
    assert d["summary.json"]["kL_N_s2"]["unit"] == "N s^2/rad^2"


def test_an_unknown_column_is_marked_not_documented():
    assert describe("fly", "timeseries.csv", "no_such_column") is None
    assert describe("sweep", "results.csv", "sv_bias_7")["unit"] == "1"
    assert describe("sweep", "results.csv", "sv_nope_1") is None


def test_the_outputs_page_is_generated_from_the_registry():
    committed = (ROOT / "docs" / "reference" / "outputs.md").read_text()
    assert committed == page(), "regenerate: python -m flapcli.report.columns > docs/reference/outputs.md"
    for cmd, files in COMMAND_FILES.items():  # every documented file has its table on the page
        for f in files:
            assert f"`{f}`**" in committed, (cmd, f)


def test_every_file_a_run_writes_is_one_force_may_remove(runs):
    """``--force`` removes only names the output registry knows (issue 22): every file of
    every kind of run must be among them, or a rerun with --force would refuse."""
    from flapcli.report.columns import written_by

    for name, (command, folder, _) in runs.items():
        listed = json.loads((folder / "manifest.json").read_text())["files"]
        assert listed, name
        for f in listed:
            assert written_by(command, f), (name, f)
