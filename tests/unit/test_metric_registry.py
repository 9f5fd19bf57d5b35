"""A sweep metric is one entry in one file: a metric registered in flapcli.study.metrics alone
(monkeypatched in) reaches the sweep's rows, the optimiser's names and its smoothness choice, the
column registry (columns.json, the output reference) and the figures' axis names."""

import pytest

from flapcli.report.columns import describe, entries, metric_unit, page
from flapcli.report.optimize import metric_display
from flapcli.study import metrics
from flapcli.study.metrics import Column, Metric
from flapcli.study.optimize import (
    SMOOTH_METRICS,
    Objective,
    OptimizeProblem,
    SweepEvaluator,
    Variable,
    choose_method,
    metric_names,
)
from flapcli.study.sweep import evaluate_batch
from flapcli.vehicle import paper_vehicle


def _toy(smooth: bool) -> Metric:
    def evaluate(ctx, spec):
        return {"toy_span_m": 2.0 * ctx.value("wing.length")}  # both wings tip to tip, no body

    return Metric(
        "toy",
        "the wings' span without the body",
        evaluate,
        columns=(
            Column("toy_span_m", "m", "tip-to-tip span", smooth=smooth, label="toy span", shown=("mm", 1e3)),
        ),
    )


@pytest.fixture(params=[True, False], ids=["smooth", "not-smooth"])
def toy(request, monkeypatch):
    monkeypatch.setitem(metrics.METRICS, "toy", _toy(request.param))
    return request.param


def test_a_registered_metric_reaches_every_reader(toy):
    base = paper_vehicle()
    # the sweep's rows: the metric's own evaluation, at a swept wing length
    row = evaluate_batch(base, [(0, {"wing.length": 0.012})], ("toy",))[0]
    assert row["toy_span_m"] == pytest.approx(0.024, rel=1e-15)  # 2 x 12 mm, one multiplication
    # what an objective or a constraint may name (every closed-form metric is evaluated)
    assert "toy_span_m" in metric_names(("toy",))
    assert "toy_span_m" in metric_names(tuple(metrics.METRICS))
    # the column registry: results.csv's entries, columns.json's lookup, the output reference
    assert ("toy_span_m", "m", "tip-to-tip span") in entries("sweep", "results.csv")
    assert describe("sweep", "results.csv", "toy_span_m") == {"unit": "m", "meaning": "tip-to-tip span"}
    assert describe("optimize", "history.csv", "toy_span_m")["unit"] == "m"  # a {metric} column
    assert metric_unit("toy_span_m") == ("m", "tip-to-tip span")
    assert "| `toy_span_m` | m | tip-to-tip span |" in page()
    # the figures' axis name and unit
    assert metric_display("toy_span_m") == ("toy span", "mm", 1e3)
    # the optimiser's method choice reads the metric's declared smoothness
    problem = OptimizeProblem(
        variables=(Variable("wing.length", 0.010, 0.016),), objective=Objective("toy_span_m")
    )
    assert choose_method(problem) == ("slsqp" if toy else "differential_evolution")
    assert ("toy_span_m" in SweepEvaluator(base).smooth_metrics) is toy


def test_without_the_entry_no_reader_knows_it():
    assert "toy" not in metrics.METRICS
    assert metric_unit("toy_span_m") is None
    assert describe("sweep", "results.csv", "toy_span_m") is None
    assert metric_display("toy_span_m") == ("toy_span_m", "", 1.0)
    problem = OptimizeProblem(
        variables=(Variable("wing.length", 0.010, 0.016),), objective=Objective("toy_span_m")
    )
    assert choose_method(problem) == "differential_evolution"  # an unknown metric is not smooth


def test_smoothness_is_declared_per_column_in_the_registry():
    # the gradient method's metrics are exactly the closed forms declared smooth; the condition
    # number (kinks where singular values cross) and every flight column are not
    assert SMOOTH_METRICS == metrics.smooth_columns()
    assert "condition_number" not in SMOOTH_METRICS and "hover_power_W" in SMOOTH_METRICS
    assert not any(c.smooth for c in metrics.METRICS["fly"].columns)
    assert not metrics.METRICS["rank"].smooth and metrics.METRICS["power"].smooth
