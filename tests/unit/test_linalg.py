"""flapcli.linalg against scipy: the matrix exponential, the discrete Riccati solution and the
Bessel/Struve values the flight path uses without importing scipy."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import linalg as sla
from scipy import special

from flapcli import linalg


@settings(max_examples=60, deadline=None, derandomize=True)
@given(
    n=st.integers(1, 12), scale=st.sampled_from([1e-4, 1e-2, 0.3, 1.0, 3.0, 30.0]), seed=st.integers(0, 10**6)
)
def test_expm_equals_scipy(n, scale, seed):
    """Every Pade degree (the 1-norm picks 3, 5, 7, 9 or 13 with squaring): within 1e-12 of
    the norm of the result (both are backward stable to ~ u * ||A|| * cond)."""
    a = np.random.default_rng(seed).normal(size=(n, n)) * scale / max(n, 1) ** 0.5
    ref = sla.expm(a)
    got = linalg.expm(a)
    assert np.linalg.norm(got - ref) <= 1e-12 * max(1.0, np.linalg.norm(ref)) * max(1.0, np.linalg.norm(a, 1))


def test_expm_identities():
    a = np.array([[0.0, 1.0], [-1.0, 0.0]])
    np.testing.assert_allclose(linalg.expm(np.pi * a), -np.eye(2), atol=1e-14)  # a rotation by pi
    np.testing.assert_array_equal(linalg.expm(np.zeros((3, 3))), np.eye(3))


@settings(max_examples=40, deadline=None, derandomize=True)
@given(n=st.integers(1, 10), m=st.integers(1, 4), seed=st.integers(0, 10**6), radius=st.floats(0.5, 1.3))
def test_discrete_riccati_equals_scipy(n, m, seed, radius):
    """Random systems with open-loop spectral radius up to 1.3 (unstable) and 1.0 exactly
    (integrators, as the wingbeat design has): the stabilising solution of scipy within
    1e-9 relative, and it satisfies the equation."""
    rng = np.random.default_rng(seed)
    a = rng.normal(size=(n, n))
    a *= radius / max(abs(np.linalg.eigvals(a)))
    b = rng.normal(size=(n, m))
    cq = rng.normal(size=(n, n))
    q = cq @ cq.T + 1e-3 * np.eye(n)
    r = np.diag(rng.uniform(0.1, 10, m))
    ref = sla.solve_discrete_are(a, b, q, r)
    x = linalg.solve_discrete_are(a, b, q, r)
    assert np.linalg.norm(x - ref) <= 1e-9 * np.linalg.norm(ref)
    k = np.linalg.solve(r + b.T @ x @ b, b.T @ x @ a)
    resid = a.T @ x @ a - a.T @ x @ b @ k + q - x
    assert np.linalg.norm(resid) <= 1e-9 * np.linalg.norm(x)
    assert max(abs(np.linalg.eigvals(a - b @ k))) < 1.0  # stabilising


def test_discrete_riccati_without_a_stabilising_solution_raises():
    a = np.diag([2.0, 0.5])
    b = np.array([[0.0], [1.0]])  # the unstable mode is not reachable
    with pytest.raises(np.linalg.LinAlgError):
        linalg.solve_discrete_are(a, b, np.eye(2), np.eye(1))


@pytest.mark.parametrize("n", [0, 1])
def test_bessel_and_struve_equal_scipy(n):
    """Series on |x| <= 4 (the flight path uses x near 1: stroke amplitudes 1 + dA) and
    scipy beyond: 1e-14 relative plus 4e-15 absolute, the rounding of a series whose terms
    sum in magnitude to at most I_0(4) = 11.3 (measured: 9e-16 on a grid of 4001 points)."""
    for x in np.r_[np.linspace(-4, 4, 161), 1.0, 1e-9, 0.0, 4.5, 9.0, -7.0]:
        pairs = ((linalg.bessel_j(n, x), special.jv(n, x)), (linalg.struve_h(n, x), special.struve(n, x)))
        for ours, ref in pairs:
            assert abs(ours - ref) <= 1e-14 * abs(ref) + 4e-15, (n, x, ours, ref)
    assert linalg.bessel_j(n, 1e-9) == pytest.approx(special.jv(n, 1e-9), rel=1e-14)  # near 0: relative
