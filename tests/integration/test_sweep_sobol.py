"""`design: sobol` in sweep files: Saltelli's designs, sensitivity.csv beside results.csv,
resume of a cut sweep (designs repeat when a parameter takes discrete values)."""

import json
import shutil

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from flapcli.cli import app
from flapcli.config import load_sweep
from flapcli.study.designs import design_id, generate_designs
from flapcli.study.sensitivity import SOBOL_COLUMNS, sobol_designs

from ..conftest import CONFIGS

runner = CliRunner()

SOBOL = (
    "design: sobol\nsamples: 64\nseed: 3\nparameters:\n"
    "  wing.length: {low: 12 mm, high: 18 mm}\n  wing.chord: {low: 3 mm, high: 5 mm}\n"
    "  mass: {distribution: normal, mean: 90 mg, std: 4 mg}\nmetrics: [derivatives, rank, power]\n"
)


def _write(tmp_path, body: str, name="s.yaml"):
    (tmp_path / "veh.yaml").write_text((CONFIGS / "paper_vehicle.yaml").read_text())
    f = tmp_path / name
    f.write_text("vehicle: veh.yaml\n" + body)
    return f


def _sweep(f, out, *extra):
    return runner.invoke(app, ["sweep", str(f), "--out", str(out), "--workers", "1", *extra])


def test_sobol_designs_are_saltelli_through_the_parameters_distributions(tmp_path):
    spec = load_sweep(_write(tmp_path, SOBOL))
    designs = generate_designs(spec)
    assert len(designs) == 64 * (3 + 2)  # N (D + 2)
    assert designs == sobol_designs(spec.parameters, 64, 3)
    length = np.array([d["wing.length"] for d in designs])
    assert 12e-3 <= length.min() and length.max() <= 18e-3
    mass = np.array([d["mass"] for d in designs])
    assert mass.mean() == pytest.approx(90e-6, rel=0.01) and mass.std() == pytest.approx(4e-6, rel=0.15)


def test_sobol_sweep_writes_sensitivity_csv_for_every_metric_and_parameter(tmp_path):
    out = tmp_path / "o"
    res = _sweep(_write(tmp_path, SOBOL), out, "--json")
    assert res.exit_code == 0, res.output
    results = pd.read_csv(out / "results.csv")
    assert len(results) == 320 and list(results["design_index"]) == list(range(320))
    for c in ("hover_power_W", "power_loading_N_per_W", "reynolds_number", "specific_power_W_per_kg"):
        assert c in results.columns and results[c].notna().all()
    sens = pd.read_csv(out / "sensitivity.csv")
    assert tuple(sens.columns) == SOBOL_COLUMNS
    numeric = [
        c
        for c in results.columns
        if c not in ("design_index", "design_id", "status", "reason", "wing.length", "wing.chord", "mass")
        and results[c].dtype.kind in "fi"
    ]
    assert set(sens["metric"]) == set(numeric)  # every numeric metric
    assert len(sens) == 3 * len(numeric)  # times every parameter
    assert set(sens["parameter"]) == {"wing.length", "wing.chord", "mass"}
    by = sens.set_index(["metric", "parameter"])
    # the frequency goes as 1/sqrt(IA): the span dominates, the mass (sqrt) matters less
    assert by.loc[("hover_frequency_hz", "wing.length"), "ST"] > 0.5
    assert by.loc[("hover_frequency_hz", "wing.length"), "ST"] > by.loc[("hover_frequency_hz", "mass"), "ST"]
    # ycp depends on the span alone
    # ycp depends on the span alone: ST = 1 within its interval (8 replicates of 8 samples)
    ycp = by.loc[("ycp_m", "wing.length")]
    assert abs(ycp["ST"] - 1.0) <= ycp["ST_conf"] and ycp["ST_conf"] < 0.5  # measured 0.35 at N = 64
    assert by.loc[("ycp_m", "wing.chord"), "ST"] == pytest.approx(0.0, abs=1e-9)
    # the rank is 6 everywhere: no variance to share out
    assert (by.loc["rank_bias", ["S1", "ST", "S1_conf", "ST_conf"]] == 0).all().all()
    summary = json.loads(res.stdout)
    s = summary["sensitivity"]
    assert s["evaluations"] == 320 and s["samples"] == 64
    assert "rank_bias" in s["constant_metrics"] and s["undefined_metrics"] == []
    # the CSV holds 10 digits
    assert s["total_indices"]["ycp_m"]["wing.length"] == pytest.approx(ycp["ST"], rel=1e-9)
    for name in ("sensitivity_bars.png", "sensitivity_total.png"):
        assert (out / name).stat().st_size > 10_000 and name in s["files"]
    assert json.loads((out / "summary.json").read_text())["sensitivity"]["files"] == s["files"]


def test_sobol_human_output_names_the_indices(tmp_path):
    res = _sweep(_write(tmp_path, SOBOL), tmp_path / "o")
    assert res.exit_code == 0, res.output
    assert "Sobol' total indices" in res.stdout and "hover_power_W:" in res.stdout
    assert "sensitivity.csv" in res.stdout


def test_resumed_sobol_sweep_with_repeated_designs_completes_and_matches(tmp_path):
    """With discrete values, Saltelli's design repeats designs (same id, different index);
    resuming by id alone would skip the repeats and leave the analysis short of rows."""
    body = (
        "design: sobol\nsamples: 16\nseed: 1\nbatch_size: 8\nparameters:\n"
        "  wing.length: {values: [12 mm, 15 mm, 18 mm]}\n  wing.chord: {values: [3 mm, 4 mm]}\n"
        "metrics: [derivatives, power]\n"
    )
    f = _write(tmp_path, body)
    designs = generate_designs(load_sweep(f))
    ids = [design_id(d) for d in designs]
    assert len(set(ids)) < len(ids)  # the case at hand: repeats
    full = tmp_path / "full"
    assert _sweep(f, full).exit_code == 0
    cut = tmp_path / "cut"
    shutil.copytree(full, cut)  # the same run, to be cut
    lines = (cut / "results.csv").read_text().splitlines(keepends=True)
    (cut / "results.csv").write_text("".join(lines[: 1 + 21]))  # as if killed after 21 rows
    (cut / "sensitivity.csv").unlink()
    res = _sweep(f, cut, "--resume")
    assert res.exit_code == 0, res.output
    man = json.loads((cut / "manifest.json").read_text())
    assert man["designs_skipped_on_resume"] == 21
    assert (cut / "results.csv").read_bytes() == (full / "results.csv").read_bytes()
    assert (cut / "sensitivity.csv").read_bytes() == (full / "sensitivity.csv").read_bytes()


def test_shipped_sobol_example_costs_n_times_d_plus_2():
    spec = load_sweep(CONFIGS / "sobol_wing.yaml")
    assert spec.design == "sobol" and spec.samples == 512 and len(spec.parameters) == 4
    assert len(generate_designs(spec)) == 512 * 6


def test_a_sample_count_that_is_not_a_power_of_two_is_rounded_up_with_a_warning(tmp_path):
    """samples: 1000 reads as 1024 (Sobol' points balance only at powers of two), saying so;
    fewer than 4 is refused (the intervals need two replicates of two)."""
    f = _write(tmp_path, SOBOL.replace("samples: 64", "samples: 1000"))
    with pytest.warns(UserWarning, match=r"samples.*1000 is not a power of two; rounded up to 1024"):
        spec = load_sweep(f)
    assert spec.samples == 1024
    res = runner.invoke(app, ["validate", str(_write(tmp_path, SOBOL.replace("samples: 64", "samples: 2")))])
    assert res.exit_code == 2 and "samples" in res.stderr and "at least 4" in res.stderr
