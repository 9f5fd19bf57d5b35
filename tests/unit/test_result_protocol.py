"""One result protocol (issue 20): every analysis result answers to_dict (JSON data whose keys
are those of its command's JSON output), to_pandas, summary (text) and a short repr, on real
results of two corners of the test fleet (39 Hz, lightest with the largest wings; 397 Hz,
heaviest with the smallest, triangular wings) and on the paper vehicle."""

import json
import math
from dataclasses import replace

import pandas as pd
import pytest

import flapcli
from flapcli import Result
from flapcli.report.columns import describe, json_keys

from ..acceptance.test_envelope import FLEET, box_vehicle
from ..conftest import CONFIGS

VEHICLES = ("lightest_largest_39Hz", "heaviest_smallest_397Hz")

#: Every result class of the public API (a new one must be added to RESULTS below).
RESULT_CLASSES = {getattr(flapcli, n) for n in flapcli.__all__ if n.endswith("Result") and n != "Result"} | {
    flapcli.StabilityDerivatives
}

#: the command and file whose JSON keys each result's to_dict uses, and the key prefix there
CLI_JSON = {
    "DerivativesResult": ("derivatives", "summary.json", ""),
    "StabilityDerivatives": ("derivatives", "summary.json", ""),
    "RankResult": ("rank", "summary.json", ""),
    "FlightResult": ("fly", "summary.json", ""),
    "SobolResult": ("sweep", "summary.json", "sensitivity."),
    "OptimizeResult": ("optimize", "summary.json", ""),
    "SweepResult": ("sweep", "summary.json", ""),
}


def _vehicle(name):
    return box_vehicle(name, *FLEET[name]) if name in FLEET else flapcli.paper_vehicle()


@pytest.fixture(scope="module", params=VEHICLES)
def results(request):
    """One computed result of each kind for a fleet vehicle (a short flight: 0.1 s)."""
    v = _vehicle(request.param)
    mission = replace(flapcli.load_mission(CONFIGS / "hover_short.yaml"), vehicle=v, duration=0.1)
    sweep = flapcli.load_sweep(CONFIGS / "sobol_wing.yaml")
    sweep = replace(sweep, base=v, samples=16, metrics=("power",), plots=None)  # six metrics: fast
    swept = flapcli.run_sweep(sweep)
    # the least hover power within 10 % of the vehicle's own hover frequency (min_power.yaml's
    # 110 Hz is out of reach of the 39 Hz corner)
    problem = flapcli.load_optimize(CONFIGS / "min_power.yaml")
    f0 = flapcli.hover_frequency(v) / (2 * math.pi)
    problem = replace(problem, base=v, constraints=(flapcli.Constraint("hover_frequency_hz", min=0.9 * f0),))
    return {
        "DerivativesResult": flapcli.control_derivatives(v),
        "StabilityDerivatives": flapcli.stability_derivatives(v),
        "RankResult": flapcli.rank_analysis(v),
        "FlightResult": flapcli.fly(mission),
        "SweepResult": swept,
        "SobolResult": flapcli.sobol_indices(list(sweep.paths), swept.table, sweep.samples, sweep.seed),
        "OptimizeResult": flapcli.optimize(problem),
    }


def test_every_result_class_is_walked(results):
    assert {type(r) for r in results.values()} >= RESULT_CLASSES
    for cls in RESULT_CLASSES:
        for method in ("to_dict", "to_pandas", "summary", "__repr__"):
            assert method in vars(cls), f"{cls.__name__}.{method}"  # its own, not object's


@pytest.mark.parametrize("kind", list(CLI_JSON))
def test_a_result_answers_the_protocol(results, kind):
    res = results[kind]
    assert isinstance(res, Result)
    d = res.to_dict()
    assert isinstance(d, dict) and d
    # plain JSON data: strict JSON (no NaN) that reads back to the same object
    assert json.loads(json.dumps(d, allow_nan=False)) == d
    df = res.to_pandas()
    assert isinstance(df, pd.DataFrame) and len(df) > 0
    text = res.summary()
    assert isinstance(text, str) and text.strip() and len(text) < 2000
    r = repr(res)
    assert r.startswith(type(res).__name__ + "(") and len(r) < 300, r
    assert "array" not in r and "\n" not in r


@pytest.mark.parametrize("kind", list(CLI_JSON))
def test_to_dict_keys_are_the_commands_json_keys(results, kind):
    """Every key of to_dict is a registered key of its command's JSON output (the column
    registry), under the name the command uses."""
    command, file, prefix = CLI_JSON[kind]
    unknown = [k for k in json_keys(results[kind].to_dict()) if describe(command, file, prefix + k) is None]
    assert not unknown


def test_derivatives_to_dict_is_what_the_command_prints(results):
    """derivatives --json is to_dict plus the command's extras, the same values under the same keys."""
    from flapcli.analysis import input_output_scales
    from flapcli.report.derivatives import derivatives_summary
    from flapcli.report.io import to_json

    res = results["DerivativesResult"]
    printed = json.loads(to_json(derivatives_summary(res, "paper", scales=input_output_scales(res.vehicle))))
    own = res.to_dict("paper")
    assert {k: printed[k] for k in own} == own
    assert printed["B_A1"] == own["B_A1_paper"] != own["B_A1_realizable"]


def test_flight_to_pandas_is_the_timeseries(results):
    from flapcli.sim import HISTORY_COLUMNS

    res = results["FlightResult"]
    df = res.to_pandas()
    assert list(df.columns[: len(HISTORY_COLUMNS)]) == list(HISTORY_COLUMNS)
    assert len(df) == len(res.t)
    d = res.to_dict()
    assert d["cycles"] == d["cycles_right_wing"] == res.n_cycles()
    assert d["final_position_m"] == pytest.approx(df[["X", "Y", "Z"]].iloc[-1].tolist(), rel=0, abs=0)


def test_optimize_summary_json_is_to_dict_full(results):
    """summary.json keeps the --json contract and adds the report's details."""
    res = results["OptimizeResult"]
    assert res.feasible, res.summary()
    full = res.to_dict(full=True)
    assert {k: full[k] for k in res.to_dict()} == res.to_dict()
    assert full["name"] == "min-power" and full["iterations"] == len(res.convergence)
    unknown = [k for k in json_keys(full) if describe("optimize", "summary.json", k) is None]
    assert not unknown


def test_plot_draws_the_figures_the_commands_write(results, tmp_path, monkeypatch):
    """Each helper returns the figures the command writes, under its file names, drawn by
    the same code (the PNGs are the same bytes), and writes nothing without a folder. (On one
    vehicle: drawing is the same code on any.)"""
    if results["DerivativesResult"].vehicle_name != VEHICLES[0]:
        pytest.skip("the figures are compared on one vehicle")
    from matplotlib.figure import Figure

    from flapcli import plot
    from flapcli.analysis import input_output_scales
    from flapcli.report.derivatives import write_derivatives
    from flapcli.report.figures import plt
    from flapcli.report.flight import draw_flight_figures, figure_data
    from flapcli.report.optimize import write_optimize_report
    from flapcli.report.rank import write_rank
    from flapcli.report.sensitivity import write_sensitivity_report
    from flapcli.report.sweep import save_sweep_figures, sweep_figure_plan

    d, f = results["DerivativesResult"], results["FlightResult"]
    cli = tmp_path / "cli"
    cli.mkdir()
    write_derivatives(cli, d, "realizable", scales=input_output_scales(d.vehicle))
    write_rank(cli, results["RankResult"])
    draw_flight_figures(cli, figure_data(f, f.mission))
    write_sensitivity_report(cli, results["SobolResult"])
    write_optimize_report(cli, results["OptimizeResult"])
    sw = results["SweepResult"]
    save_sweep_figures(cli, sweep_figure_plan(sw.table, sw.spec, sw.statistics))  # as the sweep job does
    helpers = {
        plot.derivatives: d,
        plot.rank: results["RankResult"],
        plot.flight: f,
        plot.sobol: results["SobolResult"],
        plot.sweep: sw,
        plot.optimize: results["OptimizeResult"],
    }
    monkeypatch.chdir(tmp_path)
    for helper in (plot.derivatives, plot.rank):
        figs = helper(helpers[helper])
        assert figs and all(isinstance(fig, Figure) for fig in figs.values()), helper.__name__
    plt.close("all")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cli"]  # nothing written
    drawn = {}
    for helper, res in helpers.items():
        out = tmp_path / helper.__name__
        figs = helper(res, folder=out)
        assert figs and all(isinstance(fig, Figure) for fig in figs.values()), helper.__name__
        drawn[helper.__name__] = sorted(figs)
        for name in figs:
            assert (out / f"{name}.png").read_bytes() == (cli / f"{name}.png").read_bytes(), name
        plt.close("all")
    assert drawn["flight"] == sorted(["trajectory", "position", "attitude", "controls", "wing_forces"])
    assert drawn["derivatives"] == ["B_A1"] and drawn["rank"] == ["singular_values"]
    assert drawn["sobol"] == ["sensitivity_bars", "sensitivity_total"]
    assert {"convergence", "landscape"} <= set(drawn["optimize"])
    # a sobol sweep: each metric against each parameter, and the indices' figures
    assert drawn["sweep"] == ["scatter", "sensitivity_bars", "sensitivity_total"]


def test_sweep_to_dict_is_what_the_sweep_summary_says(results):
    """The sweep's own numbers: designs by status, and each metric's extremes among the ok
    designs, found again here from the table."""
    res = results["SweepResult"]
    d, df = res.to_dict(), res.to_pandas()
    assert d["designs"] == len(df) == res.spec.samples * (len(res.spec.paths) + 2)
    assert sum(d["status_counts"].values()) == len(df)
    ok = df[df["status"] == "ok"]
    for row in d["best_worst"]:
        assert row["min"] == ok[row["metric"]].min() and row["max"] == ok[row["metric"]].max()
    assert {r["metric"] for r in d["best_worst"]} == set(res.metric_columns)
    assert res.sensitivity().to_dict() == results["SobolResult"].to_dict()
