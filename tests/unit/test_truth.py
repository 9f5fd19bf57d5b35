"""Truth model: at rest it equals the simplified model; the numba kernel equals the reference."""

import numpy as np
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from flapcli.aero.kernels import constants_array, truth_wing_accumulate
from flapcli.aero.quasi_steady import QuasiSteadyConstants, wing_wrench
from flapcli.aero.truth import BladeElements, truth_wing_wrench

from ..conftest import make_vehicle


@settings(max_examples=30, deadline=None)
@given(
    c=st.floats(2e-3, 6e-3),
    frac=st.floats(0.05, 0.8),
    R=st.floats(8e-3, 25e-3),
    a=st.floats(15, 75),
    phi=st.floats(-1.3, 1.3),
    rate=st.floats(50, 1500),
    side=st.sampled_from([1, -1]),
    s=st.sampled_from([1.0, -1.0]),
)
def test_truth_at_rest_equals_quasi_steady(c, frac, R, a, phi, rate, side, s):
    """Body at rest: Gauss points on each planform piece integrate the still-air load exactly
    (degree <= 4 in r), so 6 points per wing agree to round-off (1e-12)."""
    v = make_vehicle(c, frac, R, a)
    el = BladeElements.from_vehicle(v, 6)
    phidot = s * rate
    got = truth_wing_wrench(v, el, side, phi, phidot, s, np.zeros(3), np.zeros(3))
    ref = wing_wrench(QuasiSteadyConstants.from_vehicle(v), side, np.array(phi), np.array(phidot))
    np.testing.assert_allclose(got, ref, rtol=1e-11, atol=1e-12 * np.abs(ref).max())


def test_equal_strips_converge_slowly_gauss_is_exact(paper):
    """Issue 3's warning: the midpoint rule misses the kink at taper_start; Gauss does not."""
    k = QuasiSteadyConstants.from_vehicle(paper)
    ref = wing_wrench(k, 1, np.array(0.2), np.array(-700.0))[0]
    errs = {}
    for n in (10, 20, 40):
        r = (np.arange(n) + 0.5) * paper.wing.length / n
        from flapcli.geometry import chord_at

        el = BladeElements(r=r, weight=np.full(n, paper.wing.length / n), chord=chord_at(paper.wing, r))
        got = truth_wing_wrench(paper, el, 1, 0.2, -700.0, -1.0, np.zeros(3), np.zeros(3))[0]
        errs[n] = abs(got / ref - 1)
    assert errs[20] > 1e-3  # equal strips: worse than 0.1 % lift at 20 strips
    el = BladeElements.from_vehicle(paper, 6)
    got = truth_wing_wrench(paper, el, 1, 0.2, -700.0, -1.0, np.zeros(3), np.zeros(3))[0]
    assert abs(got / ref - 1) < 1e-13


def _wind_off_plate_axes(vehicle, el, side, phi, phidot, s, vb, wb, tol=1e-9):
    """True when every element's relative wind is at least ``tol`` (cosine) away from the
    plate's plane and from its normal."""
    from flapcli.geometry import spar_direction, stroke_tangent

    a = vehicle.wing.alpha
    e, t = spar_direction(phi, side), stroke_tangent(phi, side)
    x = np.array([1.0, 0.0, 0.0])
    chord = np.sin(a) * x + np.cos(a) * s * t
    normal = np.cos(a) * x - np.sin(a) * s * t
    p = vehicle.root(side) + el.r[:, None] * e - 0.5 * el.chord[:, None] * chord
    vel = el.r[:, None] * phidot * t + vb + np.cross(wb, p)
    vel -= (vel @ e)[:, None] * e
    speed = np.linalg.norm(vel, axis=1)
    w = vel[speed > 0] / speed[speed > 0, None]
    return bool(np.all(np.abs(w @ chord) > tol) and np.all(np.abs(w @ normal) > tol))


@settings(max_examples=40, deadline=None)
@given(
    vb=st.lists(st.floats(-2, 2), min_size=3, max_size=3),
    wb=st.lists(st.floats(-200, 200), min_size=3, max_size=3),
    phi=st.floats(-1.3, 1.3),
    phidot=st.floats(-1500, 1500),
    side=st.sampled_from([1, -1]),
    s=st.sampled_from([1.0, -1.0]),
)
def test_kernel_equals_numpy_reference(vb, wb, phi, phidot, side, s):
    """Equal to round-off, except on the measure-zero set where the lift direction is undefined
    (relative wind exactly in the plate's plane or along its normal: CL(0) and CL(90 deg) are
    not zero, so the lift flips there with the rounding of w.n or w.c); such draws are skipped."""
    from flapcli.vehicle import paper_vehicle

    paper = paper_vehicle()
    el = BladeElements.from_vehicle(paper, 12)
    assume(_wind_off_plate_axes(paper, el, side, phi, phidot, s, np.array(vb), np.array(wb)))
    ref = truth_wing_wrench(paper, el, side, phi, phidot, s, np.array(vb), np.array(wb))
    out = np.zeros(6)
    truth_wing_accumulate(
        side,
        phi,
        phidot,
        s,
        np.array(vb, float),
        np.array(wb, float),
        el.r,
        el.weight,
        el.chord,
        constants_array(paper),
        out,
    )
    np.testing.assert_allclose(out, ref, rtol=1e-10, atol=1e-12 * (np.abs(ref).max() + 1e-30))


def test_lift_quadrants_rule(paper):
    """Wind from below the plate pushes lift up; from above, down (Fig. 4 quadrants)."""
    el = BladeElements.from_vehicle(paper, 6)
    # no flapping, body moving: wind along -v. Moving up (+x) -> wind from above -> force down.
    up = truth_wing_wrench(paper, el, 1, 0.0, 0.0, 1.0, np.array([1.0, 0, 0]), np.zeros(3))
    down = truth_wing_wrench(paper, el, 1, 0.0, 0.0, 1.0, np.array([-1.0, 0, 0]), np.zeros(3))
    assert up[0] < 0 < down[0]
    # drag always opposes the motion
    for v in ([0, 0, 1.0], [0, 0, -1.0], [1.0, 0, 0]):
        f = truth_wing_wrench(paper, el, 1, 0.0, 0.0, 1.0, np.array(v), np.zeros(3))
        assert np.dot(f[:3], v) < 0
