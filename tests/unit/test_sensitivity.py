"""Sobol' indices: sample size, exact indices of test functions within their confidence
intervals, constant and undefined metrics, the tidy table."""

import math

import numpy as np
import pandas as pd
import pytest

from flapcli.study.sensitivity import (
    SOBOL_COLUMNS,
    sobol_analysis,
    sobol_designs,
    sobol_evaluations,
    sobol_indices,
    sobol_unit_samples,
)
from flapcli.study.specs import ParameterSpec

A, B = 7.0, 0.1
ISHIGAMI = [ParameterSpec(f"x{i}", low=-math.pi, high=math.pi) for i in (1, 2, 3)]


def ishigami_exact():
    """Exact first-order and total indices of the Ishigami function (a = 7, b = 0.1)."""
    V = A**2 / 8 + B * math.pi**4 / 5 + B**2 * math.pi**8 / 18 + 0.5
    V1 = 0.5 * (1 + B * math.pi**4 / 5) ** 2
    V2 = A**2 / 8
    V13 = B**2 * math.pi**8 * (1 / 18 - 1 / 50)
    return np.array([V1, V2, 0.0]) / V, np.array([V1 + V13, V2, V13]) / V


def ishigami(designs):
    out = []
    for d in designs:
        x1, x2, x3 = d["x1"], d["x2"], d["x3"]
        y = math.sin(x1) + A * math.sin(x2) ** 2 + B * x3**4 * math.sin(x1)
        out.append({"y": y, "rank": 6, "constant": 2.5, "label": "text"})
    return out


def test_exact_ishigami_values():
    s1, st = ishigami_exact()
    np.testing.assert_allclose(s1, [0.3139, 0.4424, 0.0], atol=1e-4)
    np.testing.assert_allclose(st, [0.5576, 0.4424, 0.2437], atol=1e-4)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_ishigami_indices_within_their_confidence_intervals(seed):
    r = sobol_analysis(ISHIGAMI, ishigami, samples=1024, seed=seed)
    s1, st = ishigami_exact()
    df = r.to_pandas()
    y = df[df["metric"] == "y"].set_index("parameter").loc[["x1", "x2", "x3"]]
    assert np.all(np.abs(y["S1"].to_numpy() - s1) <= y["S1_conf"].to_numpy())
    assert np.all(np.abs(y["ST"].to_numpy() - st) <= y["ST_conf"].to_numpy())
    # and the intervals are informative, not huge
    assert y["S1_conf"].max() < 0.1 and y["ST_conf"].max() < 0.15


def test_linear_model_with_normal_inputs():
    """y = 2 x1 + x2, x1 ~ N(0, 1), x2 ~ N(5, 3): S1 = ST = (4, 9) / 13."""
    params = [
        ParameterSpec("x1", distribution="normal", mean=0.0, std=1.0),
        ParameterSpec("x2", distribution="normal", mean=5.0, std=3.0),
    ]
    r = sobol_analysis(params, lambda ds: [{"y": 2 * d["x1"] + d["x2"]} for d in ds], samples=2048, seed=4)
    exact = np.array([4.0, 9.0]) / 13.0
    for j, p in enumerate(("x1", "x2")):
        row = r.index("y", p)
        assert abs(row["S1"] - exact[j]) <= row["S1_conf"]
        assert abs(row["ST"] - exact[j]) <= row["ST_conf"]
    x2 = np.array([d["x2"] for d in sobol_designs(params, 2048, 4)])
    assert x2.mean() == pytest.approx(5.0, abs=0.05) and x2.std() == pytest.approx(3.0, rel=0.03)


def test_cost_and_determinism():
    assert sobol_evaluations(1024, 3) == 1024 * 5
    u = sobol_unit_samples(3, 256, seed=5)
    assert u.shape == (sobol_evaluations(256, 3), 3)
    assert np.all((u > 0) & (u < 1))
    np.testing.assert_array_equal(u, sobol_unit_samples(3, 256, seed=5))
    assert not np.array_equal(u, sobol_unit_samples(3, 256, seed=6))
    d = sobol_designs(ISHIGAMI, 256, seed=5)
    assert len(d) == 256 * 5 and set(d[0]) == {"x1", "x2", "x3"}
    np.testing.assert_allclose([x["x1"] for x in d], -math.pi + 2 * math.pi * u[:, 0])


def test_constant_metrics_get_zero_indices_and_strings_are_not_metrics():
    r = sobol_analysis(ISHIGAMI, ishigami, samples=256, seed=1)
    df = r.to_pandas()
    assert tuple(df.columns) == SOBOL_COLUMNS
    assert set(df["metric"]) == {"y", "rank", "constant"}  # "label" is text
    assert len(df) == 3 * 3
    assert set(r.constant_metrics) == {"rank", "constant"}
    const = df[df["metric"].isin(["rank", "constant"])]
    assert (const[["S1", "S1_conf", "ST", "ST_conf"]] == 0).all().all()
    assert not df.isna().any().any()


def test_undefined_metric_is_nan_and_listed():
    n = sobol_evaluations(64, 2)
    y = np.linspace(0, 1, n)
    y[3] = np.nan
    res = pd.DataFrame(
        {
            "design_index": np.arange(n),
            "status": ["ok"] * n,
            "a": np.random.default_rng(0).random(n),
            "b": np.zeros(n),
            "m": y,
        }
    )
    r = sobol_indices(["a", "b"], res, samples=64)
    assert r.undefined_metrics == ("m",)
    assert r.metrics == ("m",)  # the parameters and bookkeeping columns are not metrics
    assert r.to_pandas()[["S1", "ST"]].isna().all().all()


def test_wrong_number_of_rows_is_an_error():
    with pytest.raises(ValueError, match="makes"):
        sobol_indices(["a", "b"], {"m": np.ones(10)}, samples=64)


def test_a_parameter_a_metric_ignores_has_total_index_zero(paper):
    from flapcli.study.optimize import SweepEvaluator

    params = [
        ParameterSpec("wing.length", low=12e-3, high=18e-3),
        ParameterSpec("wing.alpha", low=0.6, high=0.9),
        ParameterSpec("limits.eta_max", low=0.1, high=0.2),
    ]
    r = sobol_analysis(params, SweepEvaluator(paper), samples=128, seed=1)
    row = r.index("hover_power_W", "limits.eta_max")
    assert row["ST"] == 0.0 and row["ST_conf"] == 0.0
    assert abs(row["S1"]) <= row["S1_conf"] + 1e-12
    assert r.evaluations == 128 * 5
