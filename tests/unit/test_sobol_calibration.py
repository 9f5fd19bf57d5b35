"""Sobol' intervals that mean what they say (issue 21): over 20 seeds, the nominal 95 %
intervals (Student t over independent scrambled replicates) cover exact indices in 80-100 % of
the cases, and their half-width (over 1.96) is within 3 times the spread of the estimates
between seeds, on Ishigami's function and on the closed-form hover frequency, whose indices
come from dense tensor Gauss quadrature."""

import math

import numpy as np
import pytest

from flapcli.aero.coefficients import lift_coefficient
from flapcli.geometry import gauss_legendre, planform_moments
from flapcli.study.sensitivity import sobol_indices, sobol_replicates, sobol_unit_samples

SEEDS = range(1, 21)
SAMPLES = 1024  # 8 replicates of 128


def ishigami(u):
    x = -math.pi + 2 * math.pi * u
    return np.sin(x[..., 0]) + 7.0 * np.sin(x[..., 1]) ** 2 + 0.1 * x[..., 2] ** 4 * np.sin(x[..., 0])


def ishigami_exact():
    a, b = 7.0, 0.1
    V = a**2 / 8 + b * math.pi**4 / 5 + b**2 * math.pi**8 / 18 + 0.5
    V1 = 0.5 * (1 + b * math.pi**4 / 5) ** 2
    V2 = a**2 / 8
    V13 = b**2 * math.pi**8 * (1 / 18 - 1 / 50)
    return np.array([V1, V2, 0.0]) / V, np.array([V1 + V13, V2, V13]) / V


# hover frequency f0 = sqrt(m g / kL) / (2 pi), kL = rho C_L(alpha) IA / 2, uniform inputs:
# mass 70-110 mg, chord 3-5 mm, span 12-18 mm, hinge angle 35-55 deg (taper start 3 mm)
LO = np.array([70e-6, 3e-3, 12e-3, math.radians(35)])
HI = np.array([110e-6, 5e-3, 18e-3, math.radians(55)])


def hover_hz(u):
    x = LO + (HI - LO) * u
    m, c, R, a = (x[..., k] for k in range(4))
    kL = 0.5 * 1.225 * lift_coefficient(a) * planform_moments(c, 3e-3, R)["IA"]
    return np.sqrt(m * 9.81 / kL) / (2 * math.pi)


def quadrature_indices(f, d, n=24):
    """S1 and ST by tensor Gauss-Legendre quadrature on the unit cube: Var E[f | x_i] and
    E Var[f | x_-i] over Var f. The integrand is analytic, so 24 points per axis reach
    round-off (checked against 16 points in the test)."""
    x, w = gauss_legendre(n)
    x, w = (x + 1) / 2, w / 2
    grids = np.meshgrid(*([x] * d), indexing="ij")
    y = f(np.stack(grids, axis=-1))
    W = w
    for _ in range(d - 1):
        W = np.multiply.outer(W, w)

    def mean(a, axes):
        for ax in sorted(axes, reverse=True):
            a = np.tensordot(a, w, axes=([ax], [0]))
        return a

    mu = float(np.sum(W * y))
    var = float(np.sum(W * (y - mu) ** 2))
    s1, st = np.empty(d), np.empty(d)
    for i in range(d):
        others = [k for k in range(d) if k != i]
        cond = mean(y, others)  # E[f | x_i], on the x_i nodes
        s1[i] = float(np.sum(w * (cond - mu) ** 2)) / var
        # E[f | x_-i]: average over axis i only
        cm = np.tensordot(y, w, axes=([i], [0]))
        W_rest = W.sum(axis=i)
        st[i] = 1.0 - float(np.sum(W_rest * (cm - mu) ** 2)) / var
    return s1, st


def _study(f, d):
    est, conf = [], []
    for seed in SEEDS:
        u = sobol_unit_samples(d, SAMPLES, seed)
        r = sobol_indices([f"p{i}" for i in range(d)], {"y": f(u)}, SAMPLES, seed)
        rows = [r.index("y", f"p{i}") for i in range(d)]
        est.append([[row["S1"] for row in rows], [row["ST"] for row in rows]])
        conf.append([[row["S1_conf"] for row in rows], [row["ST_conf"] for row in rows]])
    return np.array(est), np.array(conf)  # (seed, S1/ST, parameter)


def _calibration(f, d, exact):
    est, conf = _study(f, d)
    truth = np.stack(exact)[None]
    coverage = np.mean(np.abs(est - truth) <= conf, axis=0)  # (S1/ST, parameter)
    spread = est.std(axis=0, ddof=1)
    ratio = (conf.mean(axis=0) / 1.96) / spread
    return coverage, ratio


def test_quadrature_indices_reproduce_ishigami_and_converge():
    s1, st = quadrature_indices(ishigami, 3, n=40)
    e1, et = ishigami_exact()
    np.testing.assert_allclose(s1, e1, atol=1e-10)
    np.testing.assert_allclose(st, et, atol=1e-10)
    a = quadrature_indices(hover_hz, 4, n=16)
    b = quadrature_indices(hover_hz, 4, n=24)
    np.testing.assert_allclose(a, b, atol=1e-12)


@pytest.mark.parametrize("case", ["ishigami", "hover_frequency"])
def test_sobol_intervals_are_calibrated_over_20_seeds(case):
    if case == "ishigami":
        f, d, exact = ishigami, 3, ishigami_exact()
    else:
        f, d = hover_hz, 4
        exact = quadrature_indices(hover_hz, 4)
    assert sobol_replicates(SAMPLES) == 8
    coverage, ratio = _calibration(f, d, exact)
    print(case, "coverage", coverage.round(2).tolist(), "width/spread", ratio.round(2).tolist())
    # every index: covered in 16-20 of 20 seeds (a calibrated 95 % interval fails this with
    # probability ~1.6 % per index), and no wider than 3 times the spread between seeds
    assert np.all(coverage >= 0.8)
    assert np.all(ratio <= 3.0)
    # nor far too narrow (a t interval over 8 replicates sits near 2.36 / 1.96 = 1.2)
    assert np.all(ratio >= 0.5)
