"""The optimiser on problems with known answers (custom evaluators), its statuses and records."""

import json
import math

import numpy as np
import pytest

from flapcli.report.io import to_json
from flapcli.study.optimize import (
    ACTIVE_TOL,
    SMOOTH_METRICS,
    Constraint,
    Objective,
    OptimizeProblem,
    Pareto,
    SweepEvaluator,
    Variable,
    choose_method,
    optimize,
)

METHODS = ("slsqp", "differential_evolution")


class Counting:
    """A batch evaluator that counts the designs it is asked for."""

    def __init__(self, fn):
        self.fn = fn
        self.calls = 0
        self.designs = 0

    def __call__(self, designs):
        self.calls += 1
        self.designs += len(designs)
        return [self.fn(d) for d in designs]


def rosenbrock(d):
    x, y = d["x"], d["y"]
    return {"f": (1 - x) ** 2 + 100 * (y - x * x) ** 2, "g": x + y}


def corner(d):
    """Minimum of the distance to (2, 0.6) with a <= 1 (bound) and a + b <= 1.4: (1, 0.4),
    where the bound and the constraint are both active (multipliers 1.6 and 0.4)."""
    return {"f": (d["a"] - 2) ** 2 + (d["b"] - 0.6) ** 2, "s": d["a"] + d["b"]}


ROSEN = OptimizeProblem(variables=(Variable("x", -2, 2), Variable("y", -1, 3)), objective=Objective("f"))
CORNER = OptimizeProblem(
    variables=(Variable("a", 0.0, 1.0), Variable("b", -2.0, 3.0)),
    objective=Objective("f"),
    constraints=(Constraint("s", max=1.4),),
)


def _solve(problem, fn, **kw):
    return optimize(problem, evaluate=Counting(fn), smooth_metrics={"f", "g", "s"}, landscape_points=0, **kw)


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("seed", [0, 1, 2, 7])
def test_analytic_optimum_found_from_any_seed(method, seed):
    from dataclasses import replace

    r = _solve(replace(ROSEN, method=method, seed=seed), rosenbrock)
    assert r.status == "optimal"
    assert r.method == method
    assert abs(r.x["x"] - 1) < 1e-4 and abs(r.x["y"] - 1) < 1e-4
    assert r.objective_value < 1e-8
    assert r.active_bounds == {}


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("seed", [0, 1, 2, 7])
def test_optimum_on_a_constraint_and_a_bound_at_once(method, seed):
    from dataclasses import replace

    r = _solve(replace(CORNER, method=method, seed=seed), corner)
    assert r.status == "optimal"
    assert abs(r.x["a"] - 1.0) < 1e-4 and abs(r.x["b"] - 0.4) < 1e-4
    assert r.active_bounds == {"a": "high"}
    assert r.active_constraints == ("s",)
    d = r.to_dict()
    assert d["constraints"]["s"] == {
        "value": pytest.approx(1.4, abs=1e-8),
        "min": None,
        "max": 1.4,
        "active": True,
    }


def test_maximize_is_minimize_of_the_negative():
    p = OptimizeProblem(
        variables=(Variable("a", 0.0, 1.0), Variable("b", -2.0, 3.0)),
        objective=Objective("f", "maximize"),
        constraints=(Constraint("s", min=-1.0, max=1.4),),
    )
    r = _solve(p, lambda d: {"f": -corner(d)["f"], "s": corner(d)["s"]})
    assert r.status == "optimal"
    assert r.x["a"] == pytest.approx(1.0, abs=1e-6) and r.x["b"] == pytest.approx(0.4, abs=1e-6)
    assert r.to_dict()["constraints"]["s"]["min"] == -1.0


@pytest.mark.parametrize("method", METHODS)
def test_infeasible_problem_reports_the_least_violating_design(method):
    p = OptimizeProblem(
        variables=(Variable("a", 0.0, 1.0), Variable("b", 0.0, 1.0)),
        objective=Objective("f"),
        constraints=(Constraint("s", min=5.0),),
        method=method,
    )
    r = _solve(p, corner)
    assert r.status == "infeasible"
    assert not r.feasible
    assert r.x["a"] == pytest.approx(1.0, abs=1e-6) and r.x["b"] == pytest.approx(1.0, abs=1e-6)
    (c,) = r.constraints
    assert c.violation == pytest.approx((5.0 - 2.0) / 5.0, rel=1e-6)  # scaled by the bound
    assert not c.active
    assert r.to_dict()["status"] == "infeasible"


def two_sided(d):
    """p = a >= 1 and q = 2a <= -1 cannot both hold. The scaled violations (both bounds have
    magnitude 1) are 1 - a and 2a + 1 on a in [-0.5, 1): their plain sum 2 + a is least at
    a = -0.5 (a kink, where the second stops being violated), their sum of squares
    (1 - a)^2 + (2a + 1)^2 at a = -0.2 (zero derivative: 10a + 2 = 0)."""
    return {"f": d["a"] ** 2, "p": d["a"], "q": 2 * d["a"]}


@pytest.mark.parametrize("method", METHODS)
def test_infeasible_reports_the_least_sum_of_squared_violations(method):
    p = OptimizeProblem(
        variables=(Variable("a", -1.0, 1.0),),
        objective=Objective("f"),
        constraints=(Constraint("p", min=1.0), Constraint("q", max=-1.0)),
        method=method,
    )
    r = optimize(p, evaluate=Counting(two_sided), smooth_metrics={"f", "p", "q"}, landscape_points=0)
    assert r.status == "infeasible"
    # L-BFGS-B on a quadratic: far inside 1e-6; the plain-sum answer -0.5 is 0.3 away
    assert r.x["a"] == pytest.approx(-0.2, abs=1e-6)
    d = r.to_dict()
    assert d["minimised"] == "sum of squared scaled violations"
    assert "sum of squared scaled violations" in r.message
    assert "minimised" not in _solve(CORNER, corner).to_dict()  # feasible: nothing to say


def test_a_variable_that_does_not_enter_is_marked_no_effect():
    """b enters neither the objective nor the (active) constraint; a and c do."""

    def fn(d):
        return {"f": (d["a"] - 0.3) ** 2 + d["c"] ** 2, "s": d["a"] + d["c"]}

    p = OptimizeProblem(
        variables=(Variable("a", 0.0, 1.0), Variable("b", -2.0, 3.0), Variable("c", -1.0, 1.0)),
        objective=Objective("f"),
        constraints=(Constraint("s", min=0.5),),
    )
    r = _solve(p, fn)
    assert r.status == "optimal" and r.active_constraints == ("s",)
    assert r.no_effect == ("b",)
    assert r.to_dict()["no_effect"] == ["b"]


def test_a_variable_that_only_moves_an_active_constraint_has_an_effect():
    """c leaves the objective alone but moves the active constraint s = a + c >= 0.5: not
    arbitrary. b moves only an inactive constraint t <= 10: arbitrary."""

    def fn(d):
        return {"f": (d["a"] - 0.3) ** 2, "s": d["a"] + d["c"], "t": d["b"]}

    p = OptimizeProblem(
        variables=(Variable("a", 0.0, 1.0), Variable("b", -2.0, 3.0), Variable("c", -1.0, 0.1)),
        objective=Objective("f"),
        constraints=(Constraint("s", min=0.5), Constraint("t", max=10.0)),
    )
    r = optimize(p, evaluate=Counting(fn), smooth_metrics={"f", "s", "t"}, landscape_points=0)
    assert r.feasible and "s" in r.active_constraints
    assert r.no_effect == ("b",)


def test_contract_of_to_dict_and_json():
    r = _solve(CORNER, corner)
    d = r.to_dict()
    assert list(d) == [
        "status",
        "objective",
        "variables",
        "constraints",
        "active_bounds",
        "evaluations",
        "no_effect",
    ]
    assert d["no_effect"] == []  # both variables move the objective
    assert d["objective"] == {"metric": "f", "value": pytest.approx(1.04, rel=1e-9)}
    assert set(d["variables"]) == {"a", "b"}
    assert set(d["constraints"]["s"]) == {"value", "min", "max", "active"}
    assert isinstance(d["evaluations"], int) and d["evaluations"] == len(r.history)
    json.loads(to_json(d))
    s = r.to_dict(full=True)
    assert set(d) <= set(s)
    json.loads(to_json(s))
    df = r.to_pandas()
    assert list(df["kind"]) == ["objective", "variable", "variable", "constraint"]
    assert list(df.columns) == ["kind", "name", "value", "min", "max", "active"]


def test_history_records_every_evaluation_once():
    ev = Counting(corner)
    r = optimize(CORNER, evaluate=ev, smooth_metrics={"f", "s"}, landscape_points=0)
    h = r.history_to_pandas()
    # cached: nothing evaluated twice; besides the optimisation's, only the no-effect check of
    # the result (not part of the record)
    assert len(h) == r.evaluations == ev.designs - r.check_evaluations
    assert 0 < r.check_evaluations <= 4 * len(CORNER.variables)
    assert len(h.drop_duplicates(subset=["a", "b"])) == len(h)
    assert set(h["purpose"]) <= {"start", "point", "gradient"}
    assert {"evaluation", "phase", "a", "b", "status", "f", "s", "max_violation", "feasible"} <= set(
        h.columns
    )
    # batched: far fewer calls than designs (one batch per gradient)
    assert ev.calls < ev.designs / 2
    c = r.convergence_to_pandas()
    assert {"phase", "start", "iteration", "objective", "max_violation", "a", "b"} <= set(c.columns)
    assert c["start"].nunique() == CORNER.n_starts


def test_rejected_designs_are_recorded_and_avoided():
    def fn(d):
        if d["a"] < 0.2 and d["b"] > 2.0:
            return {"status": "invalid", "reason": "no such wing"}
        return corner(d)

    r = _solve(CORNER, fn)
    assert r.status == "optimal"
    assert r.x["a"] == pytest.approx(1.0, abs=1e-6)
    h = r.history_to_pandas()
    bad = h[(h["a"] < 0.2) & (h["b"] > 2.0)]
    assert (bad["status"] == "invalid").all() and (~bad["feasible"]).all()


def test_evaluator_that_always_fails_gives_status_failed():
    def boom(designs):
        raise RuntimeError("broken")

    r = optimize(CORNER, evaluate=boom, smooth_metrics={"f", "s"})
    assert r.status == "failed"
    assert r.x == {}
    assert r.to_dict()["objective"]["value"] is None  # JSON has no NaN (as --json prints it)
    assert (r.history_to_pandas()["status"] == "failed").all()


def test_non_finite_metric_counts_as_rejected():
    r = _solve(CORNER, lambda d: {**corner(d), "f": math.nan} if d["b"] > 2.5 else corner(d))
    assert r.status == "optimal"
    h = r.history_to_pandas()
    assert (h.loc[h["b"] > 2.5, "reason"] == "non-finite metric").all()


def test_pareto_front_by_epsilon_constraint():
    """f1 = |p|^2, f2 = |p - (1, 0)|^2: the front is the segment y = 0, x in [0, 1], where
    sqrt(f1) + sqrt(f2) = 1."""

    def fn(d):
        x, y = d["x"], d["y"]
        return {"f1": x * x + y * y, "f2": (x - 1) ** 2 + y * y}

    p = OptimizeProblem(
        variables=(Variable("x", -1, 2), Variable("y", -1, 1)),
        pareto=Pareto((Objective("f1"), Objective("f2")), points=6),
    )
    r = optimize(p, evaluate=Counting(fn), smooth_metrics={"f1", "f2"}, landscape_points=0)
    assert r.problem.objective.metric == "f1"
    df = r.pareto.to_pandas()
    assert len(df) == 6
    assert (df["status"] == "optimal").all()
    np.testing.assert_allclose(df["y"], 0, atol=1e-5)
    np.testing.assert_allclose(np.sqrt(df["f1"]) + np.sqrt(df["f2"]), 1, atol=1e-5)
    np.testing.assert_allclose(df["f2"], np.linspace(0, 1, 6), atol=1e-6)  # the epsilon levels
    assert not df["dominated"].any()
    assert r.x["x"] == pytest.approx(0, abs=1e-6)  # the main design: objective 1 alone


def test_pareto_points_carry_every_constraint_and_whether_it_binds():
    """The front above with x >= 0.4: points x = 1 - sqrt(f2) for f2 levels in [0, 0.36]; the
    constraint binds only at objective 1's anchor (x = 0.4), the last point."""

    def fn(d):
        x, y = d["x"], d["y"]
        return {"f1": x * x + y * y, "f2": (x - 1) ** 2 + y * y, "cx": x}

    p = OptimizeProblem(
        variables=(Variable("x", -1, 2), Variable("y", -1, 1)),
        constraints=(Constraint("cx", min=0.4),),
        pareto=Pareto((Objective("f1"), Objective("f2")), points=4),
    )
    r = optimize(p, evaluate=Counting(fn), smooth_metrics={"f1", "f2", "cx"}, landscape_points=0)
    df = r.pareto.to_pandas()
    assert df["status"].isin(["optimal", "not_converged"]).all()  # feasible at every level
    np.testing.assert_allclose(df["cx"], df["x"], atol=0)  # the constraint's own value
    np.testing.assert_allclose(df["cx"], 1 - np.sqrt(np.linspace(0, 0.36, 4)), atol=1e-5)
    assert list(df["cx_active"]) == [False, False, False, True]


def test_pareto_active_flag_is_the_constraints_own_bound_not_the_epsilon_level():
    """A constraint on the second objective itself: f2 <= 0.2 binds only where f2 reaches 0.2
    (objective 1's anchor), not at the epsilon levels below it that hold f2 tighter."""

    def fn(d):
        x, y = d["x"], d["y"]
        return {"f1": x * x + y * y, "f2": (x - 1) ** 2 + y * y}

    p = OptimizeProblem(
        variables=(Variable("x", -1, 2), Variable("y", -1, 1)),
        constraints=(Constraint("f2", max=0.2),),
        pareto=Pareto((Objective("f1"), Objective("f2")), points=3),
    )
    r = optimize(p, evaluate=Counting(fn), smooth_metrics={"f1", "f2"}, landscape_points=0)
    df = r.pareto.to_pandas()
    np.testing.assert_allclose(df["f2"], [0.0, 0.1, 0.2], atol=1e-6)  # levels from 0 to the bound
    assert list(df["f2_active"]) == [False, False, True]


def test_choose_method():
    smooth = OptimizeProblem(
        variables=(Variable("wing.length", 0.01, 0.02),),
        objective=Objective("hover_power_W"),
        constraints=(Constraint("hover_frequency_hz", min=110),),
    )
    assert choose_method(smooth) == "slsqp"
    from dataclasses import replace

    for m in ("rank_bias", "saturates_My", "attainable_My_Nm", "fly_max_position_error_m", "sv_bias_6"):
        assert m not in SMOOTH_METRICS
        p = replace(smooth, constraints=(Constraint(m, min=0.0),))
        assert choose_method(p) == "differential_evolution"
    assert choose_method(replace(smooth, method="differential_evolution")) == "differential_evolution"


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"variables": ()}, "at least one variable"),
        ({"variables": (Variable("x", 0, 1), Variable("x", 0, 2))}, "once"),
        ({"objective": None}, "objective"),
        ({"method": "newton"}, "method"),
        ({"constraints": (Constraint("f", min=1), Constraint("f", max=2))}, "one per metric"),
    ],
)
def test_problem_validation(kwargs, match):
    base = {"variables": (Variable("x", 0, 1),), "objective": Objective("f")}
    with pytest.raises(ValueError, match=match):
        OptimizeProblem(**{**base, **kwargs})


def test_bad_pieces():
    with pytest.raises(ValueError):
        Variable("x", 1.0, 1.0)
    with pytest.raises(ValueError):
        Variable("x", 0.0, math.inf)
    with pytest.raises(ValueError):
        Objective("f", "largest")
    with pytest.raises(ValueError):
        Constraint("f")
    with pytest.raises(ValueError):
        Constraint("f", min=2, max=1)
    with pytest.raises(ValueError):
        Pareto((Objective("f"), Objective("f")))


def test_default_evaluator_rejects_unknown_paths(paper):
    with pytest.raises(ValueError, match="not a vehicle parameter"):
        SweepEvaluator(paper)([{"wing.span": 0.01}])


def test_default_evaluator_rows_have_power_metrics(paper):
    rows = SweepEvaluator(paper)([{"wing.length": 15e-3}, {"wing.length": 15e-3, "wing.taper_start": 16e-3}])
    assert rows[0]["status"] == "ok"
    assert rows[0]["hover_power_W"] == pytest.approx(5.7576e-3, rel=1e-4)  # profile + induced
    assert rows[0]["profile_power_W"] == pytest.approx(4.8095e-3, rel=1e-4)
    assert rows[0]["hover_frequency_hz"] == pytest.approx(120.05, rel=1e-4)
    assert rows[1]["status"] == "invalid" and "hover_power_W" not in rows[1]


def test_workers_give_the_same_result(paper):
    p = OptimizeProblem(
        variables=(Variable("wing.length", 10e-3, 20e-3), Variable("wing.chord", 3e-3, 6e-3)),
        objective=Objective("hover_power_W"),
        constraints=(Constraint("hover_frequency_hz", min=110.0),),
    )
    a = optimize(p, paper, landscape_points=0)
    b = optimize(p, paper, workers=2, landscape_points=0)
    assert a.to_dict() == b.to_dict()


def test_active_tolerance_is_stated():
    assert 0 < ACTIVE_TOL <= 1e-5


def test_progress_counts_every_design_evaluated():
    counted, seen = Counting(corner), []
    r = optimize(
        CORNER, evaluate=counted, smooth_metrics={"f", "s"}, landscape_points=5, progress=seen.append
    )
    assert seen == sorted(seen) and len(set(seen)) == len(seen)  # after every new batch, growing
    assert seen[-1] == counted.designs  # every design the evaluator was asked for, landscape included
    assert r.evaluations == counted.designs - r.landscape.evaluations - r.check_evaluations


def test_optimize_takes_an_optimisation_file_spec():
    """An OptimizeSpec brings its vehicle and evaluator: the same result as the problem with both."""
    from flapcli.config import load_optimize

    from ..conftest import CONFIGS

    spec = load_optimize(CONFIGS / "min_power.yaml")
    a = optimize(spec, landscape_points=0)
    b = optimize(spec.problem, spec.base, landscape_points=0)
    assert a.to_dict() == b.to_dict() and a.status == "optimal"
    assert a.vehicle.wing.chord == pytest.approx(6e-3)


class _Scaled:
    """An engine stub whose scaled objective at a design is read from the outcome."""

    def state(self, u):
        return {"f": float(u[0])}


@pytest.mark.parametrize(
    "fs, first",
    [
        ([1.0 + 3e-12, 1.0, 1.0 + 2e-12, 1.5], 0),  # last-bit differences: the lowest start
        ([1.2, 1.0 + 1e-12, 1.0], 1),
        ([1.0 + 1e-6, 1.0], 1),  # a real difference (1e-6 of the scale) is not a tie
        ([2.0], 0),
    ],
)
def test_ties_between_starts_go_to_the_lowest_start(fs, first):
    from flapcli.study.optimize import OBJECTIVE_TIE_TOL
    from flapcli.study.optimize.solvers import _first_best

    assert 1e-12 < OBJECTIVE_TIE_TOL < 1e-6
    outcomes = [{"u": np.array([f]), "k": k} for k, f in enumerate(fs)]
    assert _first_best(_Scaled(), outcomes)["k"] == first


@pytest.mark.parametrize("seed", [0, 1, 2, 7])
def test_reported_start_is_the_first_that_reached_the_optimum(seed):
    """Every start of the convex corner problem converges to (1, 0.4); the result names the
    first converged start, whichever the last bits of the sums make lowest."""
    from dataclasses import replace

    r = _solve(replace(CORNER, seed=seed), corner)
    conv = [o for o in r.starts if o.get("phase") == "start" and o["success"] and o["feasible"]]
    best = min(o["objective"] for o in conv)
    # scaled objective tie tolerance 1e-9; the objective here is O(1), so 1e-9 absolute is it
    first = next(o for o in conv if o["objective"] <= best + 1e-9)
    assert r.message.startswith(f"{first['start']}:"), (r.message, [o["start"] for o in conv])


class BatchSensitive:
    """A flying evaluator (``fly`` in its metrics) whose last bits depend on the batch it is
    called with, as a batch's vectorised closed forms may: the optimiser must call it with
    one flown design at a time, so the result cannot depend on the workers or a cluster."""

    metrics = ("fly",)

    def __call__(self, designs):
        last_bits = 1e-13 * len(designs)
        return [dict(corner(d), f=corner(d)["f"] + last_bits) for d in designs]


def _flown(**kw):
    return optimize(
        CORNER,
        evaluate=BatchSensitive(),
        smooth_metrics={"f", "s"},
        landscape_points=0,
        **kw,
    )


def test_flown_designs_give_the_same_result_on_one_and_two_workers():
    a, b = _flown(), _flown(workers=2)
    assert a.to_dict() == b.to_dict()
    assert a.history == b.history


def test_flown_designs_give_the_same_result_on_dask():
    distributed = pytest.importorskip("dask.distributed")
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=2, processes=False, dashboard_address=":0"
    ) as cluster:
        b = _flown(dask_address=cluster.scheduler_address)
    a = _flown()
    assert a.to_dict() == b.to_dict()
    assert a.history == b.history
