"""Optimisation and sensitivity exporters: files that load back, exact columns, figures."""

import json
import math

import numpy as np
import pandas as pd
import pytest

from flapcli.config import load_vehicle
from flapcli.report.optimize import vehicle_yaml, write_optimize_report
from flapcli.report.sensitivity import write_sensitivity_report
from flapcli.study.optimize import Constraint, Objective, OptimizeProblem, Pareto, Variable, optimize
from flapcli.study.sensitivity import SOBOL_COLUMNS, sobol_analysis
from flapcli.study.specs import ParameterSpec
from flapcli.vehicle import Limits, Scaling

VARS = (Variable("wing.length", 10e-3, 20e-3), Variable("wing.chord", 3e-3, 6e-3))
MIN_POWER = OptimizeProblem(
    variables=VARS,
    objective=Objective("hover_power_W"),
    constraints=(Constraint("hover_frequency_hz", min=110.0),),
    name="min-power",
)


@pytest.fixture(scope="module")
def min_power_result():
    from flapcli.vehicle import paper_vehicle

    return optimize(MIN_POWER, paper_vehicle())


def _png(path):
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000


def test_optimum_yaml_history_summary_figures(tmp_path, min_power_result):
    r = min_power_result
    names = write_optimize_report(tmp_path, r)
    assert names == [
        "optimum.yaml",
        "history.csv",
        "convergence.csv",
        "summary.json",
        "convergence.png",
        "landscape.png",
    ]
    v = load_vehicle(tmp_path / "optimum.yaml")
    assert v.name == "min-power-optimum"
    assert v.wing.length == pytest.approx(r.x["wing.length"], rel=1e-11)
    assert v.wing.chord == pytest.approx(r.x["wing.chord"], rel=1e-11)
    from flapcli.averaging import hover_frequency

    assert hover_frequency(v) / (2 * math.pi) == pytest.approx(110.0, rel=1e-9)
    text = (tmp_path / "optimum.yaml").read_text()
    assert "length: 13.79" in text and " mm" in text and "alpha: 45 deg" in text
    h = pd.read_csv(tmp_path / "history.csv")
    assert len(h) == r.evaluations
    assert {"wing.length", "wing.chord", "hover_power_W", "hover_frequency_hz", "feasible"} <= set(h.columns)
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["status"] == "optimal"
    assert s["objective"]["metric"] == "hover_power_W"
    assert s["constraints"]["hover_frequency_hz"]["active"] is True
    assert s["active_bounds"] == {"wing.chord": "high"}
    assert s["evaluations"] == r.evaluations
    assert s["method"] == "slsqp"
    for name in ("convergence.png", "landscape.png"):
        _png(tmp_path / name)


def test_pareto_csv_and_figure(tmp_path, paper):
    p = OptimizeProblem(
        variables=VARS,
        constraints=(Constraint("hover_frequency_hz", min=110.0),),
        pareto=Pareto((Objective("hover_power_W"), Objective("hover_frequency_hz", "maximize")), points=4),
        name="power-vs-frequency",
    )
    r = optimize(p, paper, landscape_points=11)
    names = write_optimize_report(tmp_path, r)
    assert "pareto.csv" in names and "pareto.png" in names
    df = pd.read_csv(tmp_path / "pareto.csv")
    assert len(df) == 4
    assert {
        "point",
        "epsilon",
        "status",
        "hover_power_W",
        "hover_frequency_hz",
        "wing.length",
        "dominated",
    } <= set(df.columns)
    # along the front more frequency costs more power
    s = df.sort_values("hover_frequency_hz")
    assert np.all(np.diff(s["hover_power_W"]) > 0)
    _png(tmp_path / "pareto.png")
    assert json.loads((tmp_path / "summary.json").read_text())["pareto"][0]["point"] == 1


def test_infeasible_result_still_writes_a_loadable_design(tmp_path, paper):
    from dataclasses import replace

    p = replace(MIN_POWER, constraints=(Constraint("hover_frequency_hz", min=400.0),), name="too-fast")
    r = optimize(p, paper, landscape_points=11)
    assert r.status == "infeasible"
    write_optimize_report(tmp_path, r)
    text = (tmp_path / "optimum.yaml").read_text()
    assert "INFEASIBLE" in text and "least-violating" in text
    v = load_vehicle(tmp_path / "optimum.yaml")
    assert v.wing.length == pytest.approx(10e-3) and v.wing.chord == pytest.approx(3e-3)
    assert json.loads((tmp_path / "summary.json").read_text())["status"] == "infeasible"


def test_vehicle_yaml_round_trip_of_every_field(tmp_path, paper):
    v = paper.replace(
        name='odd "name"',
        mass=123.4e-6,
        inertia=(1.1e-9, 2.2e-9, 3.0e-9),
        wing_root=(1.5e-3, 4.5e-3, -0.25e-3),
        air_density=1.1,
        gravity=9.7,
        limits=Limits(
            delta_max_fraction=0.2,
            omega_min=500.0,
            omega_max=1000.0,
            omega_range_fraction=0.25,
            eta_max=0.2,
        ),
    )
    path = tmp_path / "v.yaml"
    path.write_text(vehicle_yaml(v, description="round trip"))
    back = load_vehicle(path)
    v = v.replace(description="round trip")
    for a, b in ((back, v), (back.wing, v.wing), (back.body, v.body), (back.limits, v.limits)):
        for k, x in vars(b).items():
            y = getattr(a, k)
            if isinstance(x, float):
                assert y == pytest.approx(x, rel=1e-11), k
            elif isinstance(x, tuple):
                np.testing.assert_allclose(y, x, rtol=1e-11)
            elif not hasattr(x, "__dataclass_fields__"):
                assert y == x, k
    # a field the file format may lack is never silently lost: a key, or a comment
    odd = v.replace(scaling=Scaling(force=1e-3), air_viscosity=2e-5)
    text = vehicle_yaml(odd)
    assert "scaling" in text and "air_viscosity" in text


def test_sensitivity_csv_and_figures(tmp_path, paper):
    from flapcli.study.optimize import SweepEvaluator

    params = [
        ParameterSpec("wing.length", low=12e-3, high=18e-3),
        ParameterSpec("wing.chord", low=3e-3, high=5e-3),
        ParameterSpec("mass", distribution="normal", mean=90e-6, std=5e-6),
    ]
    r = sobol_analysis(params, SweepEvaluator(paper), samples=128, seed=2)
    names = write_sensitivity_report(tmp_path, r)
    assert names == ["sensitivity.csv", "sensitivity_bars.png", "sensitivity_total.png"]
    df = pd.read_csv(tmp_path / "sensitivity.csv")
    assert tuple(df.columns) == SOBOL_COLUMNS
    assert len(df) == 3 * len(r.metrics)
    assert set(df["parameter"]) == {"wing.length", "wing.chord", "mass"}
    assert {"hover_power_W", "reynolds_number", "hover_frequency_hz", "rank_bias"} <= set(df["metric"])
    assert not df.drop(columns=["metric", "parameter"]).isna().any().any()
    for name in names[1:]:
        _png(tmp_path / name)
