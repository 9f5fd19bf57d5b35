"""Asymmetric vehicles (issue 19 item 2): a left wing of its own (wing_left, wing_root_left) and a
centre of mass off the box centre (cg), through the closed forms, the batch, the trim, the truth
model and the vehicle files."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from flapcli.aero.kernels import constants_array
from flapcli.aero.quasi_steady import QuasiSteadyConstants, hover_frequency
from flapcli.aero.truth import BladeElements
from flapcli.averaging import (
    OperatingPoint,
    control_derivatives,
    control_matrices_closed,
    control_matrices_numerical,
    total_average_closed,
)
from flapcli.control.wingbeat import hover_trim
from flapcli.kinematics import cycle_from_bias
from flapcli.schemes import HoverBatch
from flapcli.vehicle import Body, Vehicle, Wing, WingOverride, paper_vehicle

# a wing anywhere in the design box: chord, taper start / length, length, alpha (deg)
wings = st.tuples(st.floats(2e-3, 8e-3), st.floats(0.0, 0.8), st.floats(8e-3, 30e-3), st.floats(10.0, 80.0))
BODY = (14e-3, 8e-3, 3e-3)  # height, width, depth: the cg stays strictly inside


def _wing(g):
    return Wing(chord=g[0], taper_start=g[1] * g[2], length=g[2], alpha=float(np.deg2rad(g[3])))


def asym_vehicle(right, left, root_r, root_l, cg):
    wl = _wing(left)
    return Vehicle(
        name="asym",
        mass=90e-6,
        body=Body(*BODY),
        wing=_wing(right),
        wing_root=root_r,
        wing_left=WingOverride(chord=wl.chord, taper_start=wl.taper_start, length=wl.length, alpha=wl.alpha),
        wing_root_left=root_l,
        cg=cg,
    )


roots_r = st.tuples(st.floats(-3e-3, 3e-3), st.floats(1e-3, 6e-3), st.floats(-2e-3, 2e-3))
roots_l = st.tuples(st.floats(-3e-3, 3e-3), st.floats(-6e-3, -1e-3), st.floats(-2e-3, 2e-3))
cgs = st.tuples(st.floats(-6.9e-3, 6.9e-3), st.floats(-3.9e-3, 3.9e-3), st.floats(-1.4e-3, 1.4e-3))


@settings(max_examples=15, deadline=None)
@given(
    right=wings,
    left=wings,
    root_r=roots_r,
    root_l=roots_l,
    cg=cgs,
    frac=st.floats(-0.3, 0.3),
    eta=st.floats(-0.15, 0.15),
    dw=st.floats(-0.15, 0.15),
    timing=st.sampled_from(["paper", "realizable"]),
)
def test_closed_form_derivatives_equal_numerical_for_asymmetric_vehicles(
    right, left, root_r, root_l, cg, frac, eta, dw, timing
):
    """Closed form against five-point differences of the time quadrature, at hover and at a
    random operating point. Tolerance 1e-8 of each matrix row's largest entry (stricter than of
    the matrix's: a moment row is 1e-2 of a force row): the quadrature is exact to round-off,
    the differences' truncation (h^4, h = 2e-3) and round-off (eps / h) stay near 1e-10."""
    v = asym_vehicle(right, left, root_r, root_l, cg)
    assert not v.symmetric
    k = QuasiSteadyConstants.from_vehicle(v)
    w0 = hover_frequency(v, k)
    ops = [
        OperatingPoint.hover(w0),
        OperatingPoint(w0 * (1 + dw), w0 * (1 - dw), frac * w0, -frac * w0 / 2, eta, -eta / 2, eta / 3, 0.0),
    ]
    for op in ops:
        c1, c2 = control_matrices_closed(k, op, timing)
        n1, n2 = control_matrices_numerical(k, op, timing)
        for c, n in ((c1, n1), (c2, n2)):
            row = np.max(np.abs(c), axis=1, keepdims=True)
            assert np.all(np.abs(c - n) <= 1e-8 * row)


@settings(max_examples=10, deadline=None)
@given(right=wings, left=wings, root_r=roots_r, root_l=roots_l, cg=cgs)
def test_batch_matrices_equal_the_per_vehicle_closed_form(right, left, root_r, root_l, cg):
    """The sweeps' vectorised hover matrices (HoverBatch) against the per-vehicle closed form:
    the same algebra, so round-off (1e-12 of each row's largest entry)."""
    vs = [asym_vehicle(right, left, root_r, root_l, cg), paper_vehicle()]
    batch = HoverBatch.from_vehicles(vs)
    for i, v in enumerate(vs):
        k = QuasiSteadyConstants.from_vehicle(v)
        w0 = hover_frequency(v, k)
        assert batch.omega0[i] == pytest.approx(w0, rel=1e-14)
        b1, b2 = control_matrices_closed(k, OperatingPoint.hover(w0), "realizable")
        for got, want in ((batch.B1[i], b1), (batch.B2[i], b2)):
            row = np.max(np.abs(want), axis=1, keepdims=True)
            assert np.all(np.abs(got - want) <= 1e-12 * row)


def mirror_spelled_out(v: Vehicle) -> Vehicle:
    """The same vehicle with the left wing written out: every key equal, the mirrored root, cg 0."""
    w = v.wing
    return v.replace(
        wing_left=WingOverride(chord=w.chord, taper_start=w.taper_start, length=w.length, alpha=w.alpha),
        wing_root_left=(v.wing_root[0], -v.wing_root[1], v.wing_root[2]),
        cg=(0.0, 0.0, 0.0),
    )


def test_left_wing_spelled_out_as_the_mirror_changes_nothing(paper):
    """Derivatives (both routes, both timings), hover frequency and trim equal the symmetric
    vehicle's exactly: the same numbers enter the same formulas."""
    m = mirror_spelled_out(paper)
    assert m.symmetric and m != paper
    a, b = control_derivatives(paper), control_derivatives(m)
    assert a.omega0 == b.omega0
    for t in ("paper", "realizable"):
        for meth in ("closed_form", "numerical"):
            np.testing.assert_array_equal(a.B_A1[t][meth], b.B_A1[t][meth])
            np.testing.assert_array_equal(a.B_A2[t][meth], b.B_A2[t][meth])
    np.testing.assert_array_equal(hover_trim(paper).u, hover_trim(m).u)
    np.testing.assert_array_equal(constants_array(m, -1), constants_array(paper, 1))


def test_cg_offset_moves_the_hover_moment_by_weight_times_lever(paper):
    """By hand: the wings' mean lift (the weight, along +x, at omega0) acts at roots that move by
    -cg from the CG, and their mean side and fore/aft forces vanish at hover, so the mean wrench
    changes by p x F: dMy = -cg.z m g, dMz = +cg.y m g, nothing else (cg.x meets no mean force)."""
    cg = (0.5e-3, 0.3e-3, -0.2e-3)
    v = paper.replace(cg=cg)
    W = paper.weight
    k0, k1 = QuasiSteadyConstants.from_vehicle(paper), QuasiSteadyConstants.from_vehicle(v)
    op = OperatingPoint.hover(hover_frequency(paper))
    g0, g1 = total_average_closed(k0, op), total_average_closed(k1, op)
    expected = np.array([0, 0, 0, 0, -cg[2] * W, cg[1] * W])
    np.testing.assert_allclose(g1 - g0, expected, rtol=1e-9, atol=1e-12 * W * 14e-3)
    # and the trim cancels it: each input holds the moments at zero
    h = hover_trim(v)
    u = h.u
    trimmed = OperatingPoint(h.omega0 + u[2], h.omega0 + u[3], u[0], u[1], u[4], u[5], u[4], u[5])
    res = total_average_closed(h.k, trimmed) - np.array([W, 0, 0, 0, 0, 0])
    assert np.all(np.abs(res[[0, 2]]) <= 1e-10 * W)
    assert np.all(np.abs(res[3:]) <= 1e-10 * W * 14e-3)


def _truth_average_at_rest(v: Vehicle, op: OperatingPoint, n_elements=6, nodes=40) -> np.ndarray:
    """Both wings' truth-model wrench averaged over each wing's cycle, body at rest (an
    independent route: blade elements of each wing's own planform, the numba kernel)."""
    from flapcli.aero.kernels import truth_wing_accumulate, wing_kinematics
    from flapcli.geometry import gauss_legendre
    from flapcli.power import segment_parameters

    x, wq = gauss_legendre(nodes)
    total = np.zeros(6)
    for side in (1, -1):
        omega, delta, eta, prev = op.wing(side)
        cyc = cycle_from_bias(omega, delta, eta, prev, "realizable")
        el = BladeElements.from_vehicle(v, n_elements, side)
        const = constants_array(v, side)
        b = cyc.segment_bounds()
        params = segment_parameters(cyc)
        acc = np.zeros(6)
        for s in range(3):
            for xi, wi in zip(x, wq, strict=True):
                t = b[s] + (b[s + 1] - b[s]) * (xi + 1) / 2
                phi, phidot = wing_kinematics(params[s], t)
                out = np.zeros(6)
                truth_wing_accumulate(
                    side,
                    phi,
                    phidot,
                    params[s, 5],
                    np.zeros(3),
                    np.zeros(3),
                    el.r,
                    el.weight,
                    el.chord,
                    const,
                    out,
                )
                acc += (b[s + 1] - b[s]) / 2 * wi * out
        total += acc / cyc.period
    return total


@pytest.mark.parametrize(
    "changes",
    [
        {"wing_left": WingOverride(chord=3.88e-3)},
        {"wing_left": WingOverride(chord=3.88e-3), "cg": (0.0, 0.0, 0.2e-3)},
        {
            "wing_left": WingOverride(length=14e-3, alpha=float(np.deg2rad(50))),
            "cg": (0.3e-3, 0.2e-3, -0.1e-3),
        },
        {"wing_root_left": (1.5e-3, -4.5e-3, 0.3e-3)},
    ],
)
def test_truth_model_at_rest_holds_the_closed_form_trim(paper, changes):
    """The simplified model's trim of an asymmetric vehicle, flown by the blade-element model
    with the body at rest, leaves no load but the weight: at rest the two models agree (Gauss
    points integrate the still-air load exactly), so the residual is round-off of the quadrature
    (1e-9 of the weight, of weight x body height for the moments)."""
    v = paper.replace(**changes)
    h = hover_trim(v)
    u = h.u
    assert np.any(np.abs(u) > 1e-6)  # the asymmetry needs differential inputs
    op = OperatingPoint(h.omega0 + u[2], h.omega0 + u[3], u[0], u[1], u[4], u[5], u[4], u[5])
    W = v.weight
    res = _truth_average_at_rest(v, op) - np.array([W, 0, 0, 0, 0, 0])
    assert np.all(np.abs(res[[0, 2]]) <= 1e-9 * W)
    assert np.all(np.abs(res[3:]) <= 1e-9 * W * v.body.height)


def test_shorter_left_chord_trims_with_a_faster_left_wing(paper):
    """Direction by hand: a left chord 3 % short lifts 3 % less at one frequency (kL scales with
    the chord), so the trim flaps the left wing faster and the right one slower, to first order
    by omega0 * 0.03 / 4 each way (lift ~ omega^2 kL, the two increments share the difference)."""
    v = paper.replace(wing_left=WingOverride(chord=0.97 * paper.wing.chord))
    h = hover_trim(v)
    dR, dL = h.u[2], h.u[3]
    assert dL > 0 > dR
    assert dL - dR == pytest.approx(h.omega0 * 0.03 / 2, rel=0.05)
    # the mean of the two wings' lift constants sets omega0 (one frequency, mean lift = weight)
    kR = QuasiSteadyConstants.of_wing(v, 1).kL
    kL = QuasiSteadyConstants.of_wing(v, -1).kL
    assert kL == pytest.approx(0.97 * kR, rel=1e-12)
    assert h.omega0 == pytest.approx(math.sqrt(2 * v.weight / (kR + kL)), rel=1e-14)


def test_vehicle_checks_name_the_field():
    from flapcli.vehicle import vehicle_problems

    v = paper_vehicle().replace(
        wing_root_left=(2e-3, 4e-3, 0.0),  # the mirror form: ambiguous, refused
        wing_left=WingOverride(length=2e-3),  # below the right wing's taper start
        cg=(0.0, 4.5e-3, 0.0),  # outside the 8 mm wide box
    )
    keys = {k for k, _ in vehicle_problems(v)}
    assert {"wing_root_left.y", "wing_left.taper_start", "cg.y"} <= keys
    msg = dict(vehicle_problems(v))["wing_root_left.y"]
    assert "negative" in msg and "-4 mm" in msg


def _swept_value(path: str, base: Vehicle) -> float:
    from flapcli.schemes import vehicle_value

    b = vehicle_value(base, path)
    if path.startswith("limits.omega_m"):
        return 700.0 if path.endswith("min") else 800.0
    if math.isnan(b):  # an unset scale
        return 1e-3
    return 1.01 * b if b != 0 else 1e-4


def _sweepable():
    from flapcli.study.parameters import PARAMETER_KINDS

    return sorted(PARAMETER_KINDS)


@pytest.mark.parametrize("path", _sweepable())
def test_every_sweepable_path_evaluates_as_the_vehicle_it_makes(path):
    """Each sweepable path (wing_left.*, wing_root_left.*, cg.* and body.height among them; the
    last raised AttributeError, issue 22) evaluates in a sweep, and the vectorised columns equal
    the closed forms of the vehicle the sweep builds (an independent route: whole-vehicle
    derivatives and power). Round-off: 1e-12 relative."""
    from flapcli.power import hover_power
    from flapcli.study.parameters import apply_parameters
    from flapcli.study.sweep import evaluate_columns

    base = paper_vehicle().replace(wing_left=WingOverride(length=14.5e-3))  # an asymmetric base too
    for b in (paper_vehicle(), base):
        val = _swept_value(path, b)
        cols = evaluate_columns(b, [(0, {path: val})], ("derivatives", "power"))
        assert cols["status"] == ["ok"], cols["reason"]
        v = apply_parameters(b, {path: val})
        res = control_derivatives(v, numerical=False)
        B1 = res.B_A1["realizable"]["closed_form"]
        assert cols["omega0_rad_s"][0] == pytest.approx(res.omega0, rel=1e-12)
        assert cols["dMz_domega"][0] == pytest.approx(B1[5, 2], rel=1e-12)
        assert cols["dFx_domega"][0] == pytest.approx(B1[0, 2], rel=1e-12)
        assert cols["hover_power_W"][0] == pytest.approx(hover_power(v), rel=1e-12)


def test_a_left_wing_without_its_own_key_follows_the_swept_right_wing():
    """Sweeping wing.chord on a base whose left wing overrides only its length: the left chord is
    the swept right one (the left wing mirrors every key it does not set)."""
    from flapcli.study.parameters import apply_parameters

    base = paper_vehicle().replace(wing_left=WingOverride(length=14.5e-3))
    v = apply_parameters(base, {"wing.chord": 5e-3, "wing_left.alpha": 0.7})
    assert v.wing_of(-1) == Wing(chord=5e-3, taper_start=3e-3, length=14.5e-3, alpha=0.7)
    v = apply_parameters(paper_vehicle(), {"wing_root.y": 5e-3, "wing_root_left.x": 1e-3, "cg.z": 1e-4})
    np.testing.assert_allclose(v.root(-1), [1e-3, -5e-3, -1e-4], rtol=1e-15)


def test_vehicle_file_round_trip_writes_the_new_keys_only_when_present(tmp_path):
    """The writer of optimize's optimum.yaml (spec_to_yaml) writes wing_left (only the keys
    given), wing_root_left and cg when the vehicle has them, and reads back equal."""
    from flapcli.config import load_vehicle
    from flapcli.config.reader import spec_to_yaml

    text = spec_to_yaml(paper_vehicle())
    assert "wing_left" not in text and "cg" not in text and "wing_root_left" not in text
    v = paper_vehicle().replace(
        wing_left=WingOverride(chord=3.88e-3), wing_root_left=(2e-3, -4.1e-3, 0.1e-3), cg=(0, 0, 2e-4)
    )
    f = tmp_path / "v.yaml"
    f.write_text(spec_to_yaml(v))
    back = load_vehicle(f)
    assert back.wing_left is not None and math.isnan(back.wing_left.length)
    for k in ("chord", "taper_start", "length", "alpha"):  # 12 significant digits in the file
        assert getattr(back.wing_of(-1), k) == pytest.approx(getattr(v.wing_of(-1), k), rel=1e-11)
    np.testing.assert_allclose(back.root(-1), v.root(-1), rtol=1e-11)
    np.testing.assert_allclose(back.cg, v.cg, rtol=1e-11)
