"""Hover power: closed form, quadrature of the simplified model and the truth model agree;
scaling laws; mirror symmetry; the numba power kernel against a numpy reference."""

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import brentq

from flapcli import power
from flapcli.aero.kernels import constants_array, truth_wing_power_accumulate
from flapcli.aero.truth import BladeElements, truth_wing_wrench
from flapcli.averaging import OperatingPoint, hover_frequency
from flapcli.geometry import chord_at, planform
from flapcli.kinematics import StrokeCycle
from flapcli.vehicle import AIR_VISCOSITY

from ..conftest import make_vehicle

ROUTES = ("closed_form", "quadrature", "truth")


def test_table2_power_three_routes(paper):
    """Table 2: 4.8095 mW of profile power by all three routes, agreeing to 1e-6 (in fact to
    round-off)."""
    p = {r: power.wingbeat_power(paper, route=r) for r in ROUTES}
    assert p["closed_form"] == pytest.approx(4.8095e-3, rel=1e-4)
    assert power.profile_power(paper) == pytest.approx(p["closed_form"], rel=1e-14)
    for r in ("quadrature", "truth"):
        assert p[r] == pytest.approx(p["closed_form"], rel=1e-6)
        assert abs(p[r] / p["closed_form"] - 1) < 1e-12


def test_table2_induced_power(paper):
    """Table 2 (MODEL.md): T = m g = 0.8829 mN through A = Phi R^2 = 2 (15 mm)^2 = 4.5e-4 m^2:
    ideal 0.790 mW, with Ellington's k = 1.2 0.948 mW; the hover power is their sum with the
    4.8095 mW of profile power (the numbers quoted to their printed digits)."""
    assert paper.weight == pytest.approx(0.8829e-3, rel=1e-12)
    assert power.STROKE_ANGLE_RAD * paper.wing.length**2 == pytest.approx(4.5e-4, rel=1e-12)
    assert paper.aero.induced_power_factor == 1.2
    ideal = paper.replace(aero=replace(paper.aero, induced_power_factor=1.0))
    assert power.induced_power(ideal) == pytest.approx(0.790e-3, abs=0.0005e-3)
    assert power.induced_power(paper) == pytest.approx(0.9481e-3, abs=0.00005e-3)
    assert power.hover_power(paper) == pytest.approx(5.7576e-3, abs=0.00005e-3)
    assert power.hover_power(paper) == pytest.approx(
        power.profile_power(paper) + power.induced_power(paper), rel=1e-15
    )


@settings(max_examples=30, deadline=None, derandomize=True)
@given(
    mass=st.floats(10e-6, 2e-3),
    R=st.floats(5e-3, 60e-3),
    rho=st.floats(0.3, 1.5),
    g=st.floats(1.0, 25.0),
    k=st.floats(1.0, 2.0),
)
def test_induced_power_closed_form_against_the_momentum_balance(mass, R, rho, g, k):
    """Independent route: solve the actuator disk's momentum balance for the induced velocity
    with a root finder (thrust = mass flow rho A v times the far-wake speed 2 v), and take the
    ideal power as the wake's kinetic-energy flux (1/2) mdot (2 v)^2, not as T v. A root
    tolerance of 1e-15 relative leaves the powers equal to a few ulps (rel 1e-12 allowed)."""
    v = make_vehicle(4e-3, 0.2, R, 45, mass=mass).replace(air_density=rho, gravity=g)
    v = v.replace(aero=replace(v.aero, induced_power_factor=k))
    T, A = mass * g, 2.0 * R**2
    vi = brentq(lambda u: rho * A * u * (2.0 * u) - T, 0.0, 1e3, xtol=1e-300, rtol=1e-15)
    ideal = 0.5 * (rho * A * vi) * (2.0 * vi) ** 2
    assert power.induced_power(v) == pytest.approx(k * ideal, rel=1e-12)
    rep = power.hover_power_report(v)
    assert rep.induced_power_W == pytest.approx(k * ideal, rel=1e-12)
    assert rep.hover_power_W == pytest.approx(rep.profile_power_W + k * ideal, rel=1e-12)
    assert rep.power_loading_N_per_W == pytest.approx(T / rep.hover_power_W, rel=1e-12)


def test_induced_power_scaling_laws(paper):
    """P_ind ~ T^(3/2) / (R sqrt(rho)), linear in k: the laws of the actuator disk."""
    p1 = power.induced_power(paper)
    assert power.induced_power(paper.replace(mass=4 * paper.mass)) == pytest.approx(8 * p1, rel=1e-13)
    longer = paper.replace(wing=replace(paper.wing, length=2 * paper.wing.length))
    assert power.induced_power(longer) == pytest.approx(p1 / 2, rel=1e-13)
    dense = paper.replace(air_density=4 * paper.air_density)
    assert power.induced_power(dense) == pytest.approx(p1 / 2, rel=1e-13)
    k2 = paper.replace(aero=replace(paper.aero, induced_power_factor=2.4))
    assert power.induced_power(k2) == pytest.approx(2 * p1, rel=1e-13)
    # the chord and the hinge angle do not enter (they set the profile power only)
    other = paper.replace(wing=replace(paper.wing, chord=6e-3, alpha=0.6))
    assert power.induced_power(other) == pytest.approx(p1, rel=1e-15)


def test_table2_derived_metrics(paper):
    rep = power.hover_power_report(paper, check=True)
    total = 4.8095e-3 + 0.9481e-3  # profile + induced, as printed
    assert rep.power_loading_N_per_W == pytest.approx(0.8829e-3 / total, rel=2e-5)
    assert rep.specific_power_W_per_kg == pytest.approx(total / 90e-6, rel=2e-5)
    # the numerical routes are of the profile power (the models have no wake)
    assert rep.hover_power_quadrature_W == pytest.approx(rep.profile_power_W, rel=1e-12)
    assert rep.hover_power_truth_W == pytest.approx(rep.profile_power_W, rel=1e-12)
    # Reynolds number from its definition, with the planform integrals of flapcli.geometry
    pf = planform(paper.wing)
    w0 = hover_frequency(paper)
    U = pf.ycp * 2 * w0 / math.pi
    c_mean = pf.area / paper.wing.length
    assert c_mean == pytest.approx(2.4e-3)
    re = U * c_mean * paper.air_density / AIR_VISCOSITY
    assert rep.reynolds_number == pytest.approx(re, rel=1e-12)
    assert rep.reynolds_number == pytest.approx(702.87, rel=1e-4)
    assert rep.reference_speed_m_s == pytest.approx(4.3273, rel=1e-4)


def test_third_moment_is_ycp_times_IA(paper):
    pf = planform(paper.wing)
    assert power.third_moment(paper) == pytest.approx(pf.ycp * pf.IA, rel=1e-14)
    # and by brute-force quadrature of c(r) r^3
    r = np.linspace(0, paper.wing.length, 200001)
    y = chord_at(paper.wing, r) * r**3
    i3 = float(np.sum((y[1:] + y[:-1]) / 2 * np.diff(r)))
    assert power.third_moment(paper) == pytest.approx(i3, rel=1e-8)


@settings(max_examples=25, deadline=None, derandomize=True)
@given(
    c=st.floats(2e-3, 6e-3),
    frac=st.floats(0.0, 0.8),
    R=st.floats(8e-3, 25e-3),
    a=st.floats(15, 75),
    dz=st.floats(-1e-3, 1e-3),
    mass=st.floats(40e-6, 200e-6),
    d_frac=st.floats(-0.3, 0.3),
    eta=st.floats(-0.2, 0.2),
    eta_prev=st.floats(-0.2, 0.2),
    w_frac=st.floats(0.7, 1.3),
)
def test_routes_agree_on_random_geometries_and_operating_points(
    c, frac, R, a, dz, mass, d_frac, eta, eta_prev, w_frac
):
    """Split cycle and bias on both wings (different on each): all routes to 1e-9."""
    v = make_vehicle(c, frac, R, a, dz=dz, mass=mass)
    w0 = hover_frequency(v) * w_frac
    op = OperatingPoint(
        omega_R=w0,
        omega_L=0.9 * w0,
        delta_R=d_frac * w0,
        delta_L=-0.5 * d_frac * w0,
        eta_R=eta,
        eta_L=-eta_prev,
        eta_prev_R=eta_prev,
        eta_prev_L=0.5 * eta,
    )
    p = {r: power.wingbeat_power(v, op, route=r) for r in ROUTES}
    for r in ("quadrature", "truth"):
        assert p[r] == pytest.approx(p["closed_form"], rel=1e-9)
    # the operating point only matters through delta and the amplitude term: at hover it is
    # the symmetric closed form
    assert power.wingbeat_power(v) == pytest.approx(power.profile_power(v), rel=1e-13)


def test_power_scales_with_cube_of_frequency_and_with_density(paper):
    w0 = hover_frequency(paper)
    p1 = power.profile_power(paper, w0)
    assert power.profile_power(paper, 2 * w0) == pytest.approx(8 * p1, rel=1e-13)
    # the quadrature route, independently
    q1 = power.cycle_power_quadrature(paper, 1, StrokeCycle(w0))
    q2 = power.cycle_power_quadrature(paper, 1, StrokeCycle(1.7 * w0))
    assert q2 / q1 == pytest.approx(1.7**3, rel=1e-12)
    dense = paper.replace(air_density=2 * paper.air_density)
    # at a fixed frequency the power is linear in the density ...
    assert power.profile_power(dense, w0) == pytest.approx(2 * p1, rel=1e-13)
    # ... and at hover omega0 ~ rho^-1/2, so P ~ rho^-1/2
    assert power.profile_power(dense) == pytest.approx(p1 / math.sqrt(2), rel=1e-13)
    heavy = paper.replace(mass=4 * paper.mass)
    assert power.profile_power(heavy) == pytest.approx(8 * p1, rel=1e-13)


@pytest.mark.parametrize("route", ["quadrature", "truth"])
def test_left_and_right_wings_cost_the_same(paper, route):
    cyc = StrokeCycle(800.0, 60.0, 0.1, -0.05)
    if route == "quadrature":
        r, l = (power.cycle_power_quadrature(paper, s, cyc) for s in (1, -1))
    else:
        r, l = (power.cycle_power_truth(paper, s, cyc)[0] for s in (1, -1))
    assert r == pytest.approx(l, rel=1e-13)
    assert r == pytest.approx(power.cycle_power_closed(paper, cyc), rel=1e-10)


def test_split_cycle_costs_more_and_bias_offset_costs_nothing(paper):
    w0 = hover_frequency(paper)
    sym = power.cycle_power_closed(paper, StrokeCycle(w0))
    assert power.cycle_power_closed(paper, StrokeCycle(w0, 0.1 * w0)) > sym
    assert power.cycle_power_closed(paper, StrokeCycle(w0, 0.0, 0.2, 0.0)) == pytest.approx(sym, rel=1e-14)


def _numpy_power(v, el, side, phi, phidot, s, vb, wb):
    """Reference: each element's force from the numpy truth model, its mid-chord velocity."""
    a = v.wing.alpha
    e = np.array([0.0, side * np.cos(phi), np.sin(phi)])
    t = np.array([0.0, -side * np.sin(phi), np.cos(phi)])
    chord_dir = np.sin(a) * np.array([1.0, 0, 0]) + np.cos(a) * s * t
    flap = air = 0.0
    for j in range(el.r.size):
        one = BladeElements(r=el.r[j : j + 1], weight=el.weight[j : j + 1], chord=el.chord[j : j + 1])
        F = truth_wing_wrench(v, one, side, phi, phidot, s, vb, wb)[:3]
        p = v.root(side) + el.r[j] * e - 0.5 * el.chord[j] * chord_dir
        v_flap = el.r[j] * phidot * t
        flap -= F @ v_flap
        air -= F @ (v_flap + vb + np.cross(wb, p))
    return flap, air


@settings(max_examples=30, deadline=None, derandomize=True)
@given(
    vb=st.lists(st.floats(-2, 2), min_size=3, max_size=3),
    wb=st.lists(st.floats(-200, 200), min_size=3, max_size=3),
    phi=st.floats(-1.3, 1.3),
    phidot=st.floats(-1500, 1500),
    side=st.sampled_from([1, -1]),
    s=st.sampled_from([1.0, -1.0]),
)
def test_power_kernel_equals_numpy_reference(vb, wb, phi, phidot, side, s):
    from flapcli.vehicle import paper_vehicle

    v = paper_vehicle()
    el = BladeElements.from_vehicle(v, 8)
    vb, wb = np.array(vb, float), np.array(wb, float)
    out = np.zeros(2)
    truth_wing_power_accumulate(
        side, phi, phidot, s, vb, wb, el.r, el.weight, el.chord, constants_array(v), out
    )
    ref = _numpy_power(v, el, side, phi, phidot, s, vb, wb)
    scale = max(abs(ref[0]), abs(ref[1]), 1e-12)
    np.testing.assert_allclose(out, ref, rtol=1e-10, atol=1e-12 * scale)
    assert out[1] >= -1e-15 * scale  # drag times speed: the air never gives power back
    # the difference is the power the air delivers to the body: with no rotation, F . v_body
    if not np.any(wb):
        F = truth_wing_wrench(v, el, side, phi, phidot, s, vb, wb)[:3]
        assert out[0] - out[1] == pytest.approx(F @ vb, rel=1e-9, abs=1e-15)


@settings(max_examples=30, deadline=None, derandomize=True)
@given(
    vb=st.lists(st.floats(-2, 2), min_size=3, max_size=3),
    wb=st.lists(st.floats(-200, 200), min_size=3, max_size=3),
    phi=st.floats(-1.3, 1.3),
    phidot=st.floats(-1500, 1500),
    side=st.sampled_from([1, -1]),
    s=st.sampled_from([1.0, -1.0]),
)
def test_wrench_kernel_power_equals_element_by_element_reference(vb, wb, phi, phidot, side, s):
    """The flight loop's power (the wrench kernel with 8 outputs: the power from the sums it
    already forms) against the element-by-element numpy reference; its wrench unchanged."""
    from flapcli.aero.kernels import truth_wing_accumulate
    from flapcli.vehicle import paper_vehicle

    v = paper_vehicle()
    el = BladeElements.from_vehicle(v, 8)
    vb, wb = np.array(vb, float), np.array(wb, float)
    args = (side, phi, phidot, s, vb, wb, el.r, el.weight, el.chord, constants_array(v))
    out8, out6 = np.zeros(8), np.zeros(6)
    truth_wing_accumulate(*args, out8)
    truth_wing_accumulate(*args, out6)
    np.testing.assert_array_equal(out8[:6], out6)
    ref = _numpy_power(v, el, side, phi, phidot, s, vb, wb)
    scale = max(abs(ref[0]), abs(ref[1]), 1e-12)
    np.testing.assert_allclose(out8[6:], ref, rtol=1e-9, atol=1e-12 * scale)


def test_body_at_rest_flapping_and_air_power_equal(paper):
    f, a = power.cycle_power_truth(paper, 1, StrokeCycle(hover_frequency(paper)))
    assert f == pytest.approx(a, rel=1e-14)
    # climbing, the wings' lift does work on the body: flapping spends more than the air takes
    f2, a2 = power.cycle_power_truth(paper, 1, StrokeCycle(hover_frequency(paper)), v_body=(0.3, 0, 0))
    assert f2 > a2 > 0


@settings(max_examples=20, deadline=None, derandomize=True)
@given(
    c=st.floats(2e-3, 6e-3),
    frac=st.floats(0.0, 0.9),
    R=st.floats(8e-3, 25e-3),
    a=st.floats(15, 75),
    mass=st.floats(40e-6, 200e-6),
)
def test_batch_equals_scalar(c, frac, R, a, mass):
    v = make_vehicle(c, frac, R, a, mass=mass)
    pf = planform(v.wing)
    m = power.planform_moments(v.wing.chord, v.wing.taper_start, v.wing.length)
    assert float(m["IA"]) == pytest.approx(pf.IA, rel=1e-12)
    assert float(m["area"]) == pytest.approx(pf.area, rel=1e-12)
    rep = power.hover_power_report(v)
    batch = power.power_metrics([v, make_vehicle(3e-3, 0.2, 12e-3, 40)])
    for k in power.POWER_METRICS:
        assert batch[k].shape == (2,)
        assert batch[k][0] == pytest.approx(getattr(rep, k), rel=1e-12)
