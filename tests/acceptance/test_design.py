"""Issue 15's acceptance criteria for the library: Table 2 hover power by three routes, the
design guide's example optimum against its analytic structure and a dense grid, optimum.yaml that
loads and flies."""

import math
from dataclasses import replace

import numpy as np
import pytest
from scipy.optimize import brentq

from flapcli import power
from flapcli.averaging import hover_frequency
from flapcli.study.optimize import Constraint, Objective, OptimizeProblem, SweepEvaluator, Variable, optimize

from ..conftest import CONFIGS

README_PROBLEM = OptimizeProblem(
    variables=(Variable("wing.length", 10e-3, 20e-3), Variable("wing.chord", 3e-3, 6e-3)),
    objective=Objective("hover_power_W"),
    constraints=(Constraint("hover_frequency_hz", min=110.0),),
    name="min-power",
)


def test_table2_hover_power_agrees_between_three_routes_to_1e6(paper):
    closed = power.profile_power(paper)
    quad = power.wingbeat_power(paper, route="quadrature")
    truth = power.wingbeat_power(paper, route="truth")
    assert closed == pytest.approx(4.8095e-3, rel=1e-4)
    assert abs(quad / closed - 1) < 1e-6
    assert abs(truth / closed - 1) < 1e-6
    # hover power: profile plus 0.9481 mW induced (k = 1.2); power loading and specific power
    total = power.hover_power(paper)
    assert total == pytest.approx(5.7576e-3, abs=0.00005e-3)
    assert paper.weight / total == pytest.approx(0.1533, abs=0.0001)
    assert total / paper.mass == pytest.approx(64.0, abs=0.05)


def _wing(paper, R, c):
    return paper.replace(wing=replace(paper.wing, length=R, chord=c))


def _span_on_constraint(paper, c):
    """The span at which the chord c hovers at exactly 110 Hz (root finder)."""

    def f_hz(R):
        return hover_frequency(_wing(paper, R, c)) / (2 * math.pi) - 110.0

    return brentq(f_hz, 10e-3, 20e-3, xtol=1e-15, rtol=1e-15)


def _analytic_optimum(paper):
    """An independent route to the README optimum. The frequency ~ 1 / sqrt(IA), so on the
    110 Hz constraint IA is fixed: there the profile power ~ I3 falls as the span shrinks
    (and the chord grows), while the induced power ~ 1 / R rises. Walk the constraint: for
    each chord the span from a root finder, then minimise the hover power over the chord
    (bounded scalar search, xatol 1e-12 m). Returns (R, c, P)."""
    from scipy.optimize import minimize_scalar

    def p_of_c(c):
        return power.hover_power(_wing(paper, _span_on_constraint(paper, c), c))

    cs = np.linspace(3e-3, 6e-3, 61)
    best = float(cs[np.argmin([p_of_c(c) for c in cs])])
    if best >= 6e-3:  # the power still falls at the chord's bound: the bound is active
        c = 6e-3
    else:
        lo, hi = max(3e-3, best - 5e-5), min(6e-3, best + 5e-5)
        c = float(minimize_scalar(p_of_c, bounds=(lo, hi), method="bounded", options={"xatol": 1e-12}).x)
    R = _span_on_constraint(paper, c)
    return R, c, p_of_c(c)


@pytest.fixture(scope="module")
def analytic_optimum():
    """:func:`_analytic_optimum` of Table 2, computed once for the four solvers compared to it."""
    from flapcli.vehicle import paper_vehicle

    return _analytic_optimum(paper_vehicle())


@pytest.mark.parametrize(
    "method, seed", [("auto", 1), ("slsqp", 0), ("slsqp", 5), ("differential_evolution", 3)]
)
def test_readme_example_optimum(paper, analytic_optimum, method, seed):
    r = optimize(replace(README_PROBLEM, method=method, seed=seed), paper, landscape_points=0)
    R, c, P = analytic_optimum
    assert r.status == "optimal"
    assert r.x["wing.length"] == pytest.approx(R, rel=1e-6)
    assert r.x["wing.chord"] == pytest.approx(c, rel=1e-9)
    # scaled by the variables' ranges, far inside 1e-4
    assert abs(r.x["wing.length"] - R) / 10e-3 < 1e-4
    assert r.active_bounds == {"wing.chord": "high"}
    assert r.active_constraints == ("hover_frequency_hz",)
    assert r.objective_value == pytest.approx(P, rel=1e-9)
    # profile 4.054 mW + induced 1.031 mW at R = 13.79 mm, c = 6 mm (as the route above gives)
    assert r.objective_value == pytest.approx(5.0848e-3, rel=1e-4)


def test_readme_example_against_a_dense_grid_and_along_the_constraint(paper):
    r = optimize(README_PROBLEM, paper, landscape_points=0)
    L, C = np.meshgrid(np.linspace(10e-3, 20e-3, 201), np.linspace(3e-3, 6e-3, 121))
    designs = [{"wing.length": a, "wing.chord": b} for a, b in zip(L.ravel(), C.ravel(), strict=True)]
    rows = SweepEvaluator(paper)(designs)
    P = np.array([row["hover_power_W"] for row in rows])
    f = np.array([row["hover_frequency_hz"] for row in rows])
    feasible = f >= 110.0
    assert feasible.any() and (~feasible).any()
    assert P[feasible].min() >= r.objective_value * (1 - 1e-12)  # nothing on the grid beats it
    # the unconstrained minimum is elsewhere (the largest wing), so the constraint binds
    assert P.min() < r.objective_value * 0.9
    # along the constraint the power rises with the span: walk it at several chords
    prev = None
    for c in (6e-3, 5e-3, 4e-3, 3e-3):

        def f_hz(R, c=c):
            v = paper.replace(wing=replace(paper.wing, length=R, chord=c))
            return hover_frequency(v) / (2 * math.pi) - 110.0

        R = brentq(f_hz, 10e-3, 20e-3)
        p = power.hover_power(paper.replace(wing=replace(paper.wing, length=R, chord=c)))
        if prev is not None:  # the profile power's rise outweighs the induced power's fall
            assert R > prev[0] and p > prev[1]
        prev = (R, p)


@pytest.mark.slow
def test_optimum_yaml_validates_and_hovers(tmp_path, paper):
    from flapcli.config import load_mission, load_vehicle, validate_file
    from flapcli.fly_mission import build_controller
    from flapcli.report.optimize import write_optimize_report
    from flapcli.sim import simulate

    r = optimize(README_PROBLEM, load_vehicle(CONFIGS / "paper_vehicle.yaml"), landscape_points=0)
    write_optimize_report(tmp_path, r, figures=False)
    kind, problems = validate_file(tmp_path / "optimum.yaml")
    assert kind == "vehicle" and problems == []
    (tmp_path / "hover.yaml").write_text(
        "name: hover-optimum\nvehicle: optimum.yaml\nduration: 0.5 s\n"
        "waypoints:\n  - {time: 0 s, position: [0 mm, 0 mm, 0 mm]}\n"
        "controller: {type: wingbeat, allocation: hover}\n"
        "simulation: {model: truth, blade_elements: 12, steps_per_cycle: 48}\n"
    )
    m = load_mission(tmp_path / "hover.yaml")
    ctl = build_controller(m)
    res = simulate(m.vehicle, ctl, m.duration, m.initial, m.settings)
    assert res.status == "ok"
    s = ctl.summary(res)
    assert s["trim_frequency_hz"] == pytest.approx(110.0, rel=1e-3)
    assert s["max_position_error_m"] < 1e-3
    fp = power.flight_power(m.vehicle, res)
    # the flight's mean aerodynamic power is the profile power within a fraction of a percent
    # (the blade-element model has no wake: no induced power)
    assert fp.mean_power_W == pytest.approx(r.metrics["profile_power_W"], rel=5e-3)
    assert fp.energy_J == pytest.approx(fp.mean_power_W * 0.5, rel=1e-12)


@pytest.mark.slow
def test_readme_sequence_the_optimum_flies_the_paper_mission(tmp_path):
    """The design-studies guide: flapcli optimize writes optimum.yaml; a copy of the paper
    mission with `vehicle: optimum.yaml` (the guide's sed) validates and flies (here its
    first leg, 3 s) at the optimum's 110 Hz, costing its hover power."""
    import json
    import re

    import yaml
    from typer.testing import CliRunner

    from flapcli.cli import app

    runner = CliRunner()
    folder = tmp_path / "reports" / "min-power"
    res = runner.invoke(app, ["optimize", str(CONFIGS / "min_power.yaml"), "--out", str(folder), "--json"])
    assert res.exit_code == 0, res.output
    opt = json.loads(res.stdout)
    text = (CONFIGS / "paper_mission.yaml").read_text()
    assert len(re.findall(r"^vehicle: ", text, flags=re.M)) == 1  # the one line the sed rewrites
    (folder / "paper_mission.yaml").write_text(
        re.sub(r"^vehicle: .*$", "vehicle: optimum.yaml", text, flags=re.M)
    )
    v = runner.invoke(app, ["validate", str(folder / "paper_mission.yaml")])
    assert v.exit_code == 0 and "(mission)" in v.stdout
    leg = yaml.safe_load((folder / "paper_mission.yaml").read_text())
    leg.update(name="first-leg", duration="3 s", waypoints=leg["waypoints"][:2])
    (folder / "leg.yaml").write_text(yaml.safe_dump(leg, sort_keys=False))
    leg_args = ["fly", str(folder / "leg.yaml"), "--out", str(folder / "fly"), "--json", "--format", "none"]
    fly = runner.invoke(app, leg_args)  # no figures: the claims are the flight's
    assert fly.exit_code == 0, fly.output
    s = json.loads(fly.stdout)
    assert s["status"] == "ok" and s["simulated_time_s"] == 3.0
    assert s["trim_frequency_hz"] == pytest.approx(110.0, rel=1e-3)
    assert s["rms_position_error_m"] < 2e-3 and s["final_position_error_m"] < 3e-3
    optimum = json.loads((folder / "summary.json").read_text())["metrics"]
    assert opt["objective"]["value"] == pytest.approx(optimum["hover_power_W"], rel=1e-12)
    assert s["mean_aero_power_W"] == pytest.approx(optimum["profile_power_W"], rel=1e-2)
    assert s["aero_energy_J"] == pytest.approx(s["mean_aero_power_W"] * 3.0, rel=1e-12)
