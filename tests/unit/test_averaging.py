"""Closed-form cycle averages and derivatives against Gauss quadrature of the vector model."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from flapcli.aero.quasi_steady import QuasiSteadyConstants
from flapcli.averaging import (
    OperatingPoint,
    control_derivatives,
    control_matrices_closed,
    control_matrices_numerical,
    cycle_average_closed,
    cycle_average_numerical,
    hover_frequency,
    total_average_closed,
)
from flapcli.kinematics import StrokeCycle

from ..conftest import make_vehicle

geometries = st.tuples(
    st.floats(2e-3, 8e-3),  # chord
    st.floats(0.0, 0.8),  # taper_start / length
    st.floats(8e-3, 30e-3),  # length
    st.floats(10.0, 80.0),  # alpha, deg
    st.floats(-3e-3, 3e-3),  # dx
    st.floats(1e-3, 6e-3),  # w/2
    st.floats(-2e-3, 2e-3),  # dz
)


@settings(max_examples=40, deadline=None)
@given(
    g=geometries,
    frac=st.floats(-0.4, 0.4),
    off=st.floats(-0.5, 0.5),
    dA=st.floats(-0.5, 0.5),
    side=st.sampled_from([1, -1]),
)
def test_closed_form_average_equals_quadrature(g, frac, off, dA, side):
    v = make_vehicle(*g[:4], dx=g[4], hw=g[5], dz=g[6])
    k = QuasiSteadyConstants.from_vehicle(v)
    w = hover_frequency(v, k)
    cyc = StrokeCycle(w, frac * w, off, dA)
    cf = cycle_average_closed(k, side, cyc)
    nu = cycle_average_numerical(k, side, cyc)
    scale = np.array([1, 1, 1, 1e-2, 1e-2, 1e-2]) * np.max(np.abs(cf[:3]))
    # quadrature converges to round-off: agreement to 1e-11 of the force scale
    np.testing.assert_allclose(cf, nu, rtol=1e-9, atol=1e-11 * scale.max())


@settings(max_examples=12, deadline=None)
@given(
    g=geometries,
    frac=st.floats(-0.3, 0.3),
    eta=st.floats(-0.2, 0.2),
    prev=st.floats(-0.2, 0.2),
    dw=st.floats(-0.2, 0.2),
    timing=st.sampled_from(["paper", "realizable"]),
)
def test_closed_form_derivatives_equal_numerical_anywhere(g, frac, eta, prev, dw, timing):
    """Issue 2: closed form and numerical agree to 1e-6 on any valid geometry and point."""
    v = make_vehicle(*g[:4], dx=g[4], hw=g[5], dz=g[6])
    k = QuasiSteadyConstants.from_vehicle(v)
    w0 = hover_frequency(v, k)
    op = OperatingPoint(
        w0 * (1 + dw), w0 * (1 - dw / 2), frac * w0, -frac * w0 / 2, eta, -eta, prev, 0.5 * prev
    )
    c1, c2 = control_matrices_closed(k, op, timing)
    n1, n2 = control_matrices_numerical(k, op, timing)
    for c, n in ((c1, n1), (c2, n2)):
        row = np.max(np.abs(c), axis=1, keepdims=True)
        assert np.all(np.abs(c - n) <= 1e-6 * row)


# docs/theory/model.md, "Reference matrix for the Table 2 vehicle" (numerical averaging, paper timing)
B_A1_REF = np.array(
    [
        [0, 0, 1.170518e-06, 1.170518e-06, 2.207250e-04, 2.207250e-04],
        [0, 0, 0, 0, 1.185045e-04, -1.185045e-04],
        [-4.863108e-07, -4.863108e-07, 0, 0, -1.594624e-04, -1.594624e-04],
        [-6.924681e-09, 6.924681e-09, 0, 0, -2.515798e-06, 2.515798e-06],
        [2.681576e-10, 2.681576e-10, 0, 0, 4.720197e-06, 4.720197e-06],
        [0, 0, -1.396553e-08, 1.396553e-08, -2.339588e-06, 2.339588e-06],
    ]
)
B_A2_REF = np.array(
    [
        [-2.207250e-04, -2.207250e-04],
        [-1.185045e-04, 1.185045e-04],
        [1.594624e-04, 1.594624e-04],
        [2.515798e-06, -2.515798e-06],
        [-1.219028e-06, -1.219028e-06],
        [2.339588e-06, -2.339588e-06],
    ]
)


def _row_rel(a, b):
    return np.max(np.abs(a - b) / np.max(np.abs(b), axis=1, keepdims=True))


def test_reference_matrices_table2(paper):
    """Acceptance: docs/theory/model.md reference B_A1/B_A2 (7 printed digits -> 5e-7 of the entry)."""
    res = control_derivatives(paper)
    assert res.omega0 == pytest.approx(754.28, abs=0.005)
    assert res.hover_frequency_hz == pytest.approx(120.05, abs=0.005)
    for method in ("closed_form", "numerical"):
        assert _row_rel(res.B_A1["paper"][method], B_A1_REF) < 1e-6
        assert _row_rel(res.B_A2["paper"][method], B_A2_REF) < 1e-6
    assert res.max_rel_diff("paper") < 1e-6
    assert res.max_rel_diff("realizable") < 1e-6
    assert res.rank("paper")[0] == 6
    assert res.rank("realizable")[0] == 6
    # the SCCPFM inputs alone (first four columns) have rank 4
    assert np.linalg.matrix_rank(res.B_A1["paper"]["closed_form"][:, :4]) == 4


def test_realizable_timing_moves_persistent_pitch_to_eta_prev(paper):
    """docs/theory/model.md: realizable dMy/deta = 1.21903e-6, dMy/deta_prev = +2.28214e-6 per wing;
    their sum, the persistent part omega0^2 ycp kL J1(1) = 3.50117e-6, is timing-invariant;
    condition numbers 3.9e4 (paper) and 9.1e4 (realizable)."""
    res = control_derivatives(paper, numerical=False)
    b1 = res.B_A1["realizable"]["closed_form"]
    b2 = res.B_A2["realizable"]["closed_form"]
    assert b1[4, 4] == pytest.approx(1.21903e-6, rel=1e-5)
    assert b2[4, 0] == pytest.approx(2.28214e-6, rel=1e-5)
    assert b1[4, 4] + b2[4, 0] == pytest.approx(3.50117e-6, rel=1e-5)
    p1 = res.B_A1["paper"]["closed_form"]
    mask = np.ones_like(p1, dtype=bool)
    mask[4, 4:] = False
    np.testing.assert_array_equal(b1[mask], p1[mask])
    sv_p, sv_r = res.rank("paper")[1], res.rank("realizable")[1]
    assert sv_p[0] / sv_p[-1] == pytest.approx(3.9e4, rel=0.02)
    assert sv_r[0] / sv_r[-1] == pytest.approx(9.1e4, rel=0.02)


def test_hover_lift_equals_weight(paper):
    k = QuasiSteadyConstants.from_vehicle(paper)
    w0 = hover_frequency(paper, k)
    total = sum(cycle_average_numerical(k, s, StrokeCycle(w0)) for s in (1, -1))
    assert total[0] == pytest.approx(paper.weight, rel=1e-12)
    np.testing.assert_allclose(total[1:], 0.0, atol=1e-12 * paper.weight)


def test_constant_bias_gives_persistent_pitch_only(paper):
    """docs/theory/model.md: a constant 3 deg bias on both wings -> My = 3.66e-7 N m and nothing else."""
    k = QuasiSteadyConstants.from_vehicle(paper)
    w0 = hover_frequency(paper, k)
    eta = np.deg2rad(3.0)
    biased = sum(cycle_average_numerical(k, s, StrokeCycle(w0, 0, eta, 0)) for s in (1, -1))
    level = sum(cycle_average_numerical(k, s, StrokeCycle(w0)) for s in (1, -1))
    d = biased - level
    assert d[4] == pytest.approx(3.66e-7, rel=2e-3)
    assert np.all(np.abs(np.delete(d, 4)) < 1e-9 * abs(d[4]) + 1e-18)


MIRROR = np.array([1, -1, 1, -1, 1, -1])  # y -> -y flips Fy, Mx, Mz


@settings(max_examples=25, deadline=None)
@given(
    dw=st.floats(-0.2, 0.2),
    dR=st.floats(-0.3, 0.3),
    dL=st.floats(-0.3, 0.3),
    eR=st.floats(-0.2, 0.2),
    eL=st.floats(-0.2, 0.2),
    pR=st.floats(-0.2, 0.2),
    pL=st.floats(-0.2, 0.2),
)
def test_mirror_symmetry(dw, dR, dL, eR, eL, pR, pL):
    """Swapping left and right inputs mirrors the wrench in y."""
    from flapcli.vehicle import paper_vehicle

    v = paper_vehicle()
    k = QuasiSteadyConstants.from_vehicle(v)
    w0 = hover_frequency(v, k)
    a = OperatingPoint(w0 * (1 + dw), w0, dR * w0, dL * w0, eR, eL, pR, pL)
    b = OperatingPoint(w0, w0 * (1 + dw), dL * w0, dR * w0, eL, eR, pL, pR)
    ga = total_average_closed(k, a)
    gb = total_average_closed(k, b)
    np.testing.assert_allclose(gb, MIRROR * ga, rtol=1e-10, atol=1e-12 * abs(ga[0]))
