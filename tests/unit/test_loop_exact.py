"""The flight loop's per-wingbeat shortcuts compute exactly what the plain forms they replace
compute (bit for bit: a flight's time history must not move when the loop gets faster). The
compiled control law and allocation: tests/unit/test_law_kernel.py."""

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from flapcli.config import load_mission
from flapcli.control.wingbeat import WingbeatController
from flapcli.dynamics import attitude_error, quat_multiply

ROOT = Path(__file__).resolve().parents[2]
unit = st.floats(-1.0, 1.0, allow_nan=False)
quaternion = st.tuples(unit, unit, unit, unit).filter(lambda q: sum(x * x for x in q) > 1e-6)


def _attitude_error_plain(q, q_cmd):
    """The definition: twice the vector part of conj(q_cmd) q, the short way round."""
    e = quat_multiply(np.r_[q_cmd[0], -np.asarray(q_cmd[1:4])], q)
    return 2.0 * (e[1:4] if e[0] >= 0 else -e[1:4])


@settings(max_examples=100, deadline=None)
@given(quaternion, quaternion)
def test_attitude_error_is_the_quaternion_product_bit_for_bit(a, b):
    q = np.array(a) / np.linalg.norm(a)
    qc = np.array(b) / np.linalg.norm(b)
    got, want = attitude_error(q, qc), _attitude_error_plain(q, qc)
    assert got.tobytes() == want.tobytes()  # the same IEEE operations in the same order


def test_controller_shortcuts_match_their_plain_forms():
    """The reference at five times (one call, its force rows reused) and the at-a-limit
    thresholds: exactly :meth:`_reference_at` and the formula, also after the limits change."""
    m = load_mission(ROOT / "configs" / "paper_mission.yaml")
    c = WingbeatController.from_spec(m.controller, m)  # the simplified design: no flights
    c.force_estimate = np.array([1e-5, -2e-5, 3e-6])
    ts = (0.1, 0.3, 1.7, 2.9, 6.05)
    for _ in range(2):  # the second call reuses the force rows
        assert c._reference_now(ts).tobytes() == c._reference_at(*ts).tobytes()
    for _ in range(2):
        hi, lo = c._near_limits()
        assert hi.tobytes() == (c.upper - 1e-9 * np.abs(c.upper)).tobytes()
        assert lo.tobytes() == (c.lower + 1e-9 * np.abs(c.lower)).tobytes()
        c.upper, c.lower = c.upper * 0.5, c.lower * 0.5  # new limits: thresholds follow


def _orbit_correction_plain(vehicle, kargs, cmds, y0):
    """flapcli.sim._orbit_correction with its integrals on numpy 3-vectors (as first written)."""
    from flapcli.control.base import LEFT, RIGHT
    from flapcli.dynamics import quat_to_matrix, wrench_at
    from flapcli.geometry import gauss_legendre
    from flapcli.sim import WingOscillator

    osc = [WingOscillator(RIGHT, True), WingOscillator(LEFT, True)]
    for o, c in zip(osc, cmds, strict=True):
        o.start(0.0, c)
    T = osc[0].cycle.period
    x, wq = gauss_legendre(24)
    acc_int, ang_int, acc_int2, ang_int2 = np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3)
    w = np.empty(6)
    yrest = y0.copy()
    yrest[3:6] = 0.0
    yrest[10:13] = 0.0
    g_body = quat_to_matrix(y0[6:10]).T @ np.array([-vehicle.gravity, 0.0, 0.0])
    cuts = sorted({0.0, T, *[b for o in osc for b in o.bounds if 0 < b < T]})
    for a, b in zip(cuts[:-1], cuts[1:], strict=True):
        mid = 0.5 * (a + b)
        for o in osc:
            while o.cycle is not None and o.segment < 2 and o.next_event <= mid:
                o.advance()
        wings = np.stack([o.interval_params() for o in osc])
        for xi, wi in zip(x, wq, strict=True):
            tau = a + (b - a) * (xi + 1) / 2
            wrench_at(tau, yrest, wings, kargs, np.zeros(6), w)
            weight = (b - a) / 2 * wi * (T - tau) / T
            acc, alpha = w[:3] / vehicle.mass + g_body, w[3:] / vehicle.inertia_diag
            acc_int += weight * acc
            ang_int += weight * alpha
            acc_int2 += 0.5 * (T - tau) * weight * acc
            ang_int2 += 0.5 * (T - tau) * weight * alpha
    dv, dw = -acc_int, -ang_int
    return dv, dw, -0.5 * T * dv - acc_int2, -0.5 * T * dw - ang_int2


def test_orbit_correction_per_component_is_the_vector_form_bit_for_bit():
    """The on-orbit start's integrals, per component in Python floats, on an asymmetric
    vehicle with unequal wing commands and a tilted start."""
    from flapcli.control.base import WingCommand
    from flapcli.dynamics import initial_state, kernel_args, quat_from_euler
    from flapcli.sim import _orbit_correction
    from flapcli.vehicle import paper_vehicle

    v = paper_vehicle()
    k = kernel_args(v, "truth", 6)
    cmds = [WingCommand(760.0, 3.0, 0.02), WingCommand(745.0, -2.0, -0.01)]
    y0 = initial_state((0, 0, 0), (0.01, -0.02, 0.005), quat_from_euler(0.1, -0.2, 0.3), (0.3, 0.1, -0.2))
    got, want = _orbit_correction(v, k, cmds, y0), _orbit_correction_plain(v, k, cmds, y0)
    for g, w in zip(got, want, strict=True):
        assert np.asarray(g).tobytes() == np.asarray(w).tobytes()


def test_commands_at_many_times_are_those_at_each_time_bit_for_bit():
    """The summary takes the commanded attitude at every cycle's middle from one compiled call:
    the same numbers as asking at each time, force estimates in effect included."""
    m = load_mission(ROOT / "configs" / "paper_mission.yaml")
    c = WingbeatController.from_spec(m.controller, m)
    c.force_log = [(0.5, np.array([1e-5, 0.0, -2e-5])), (4.0, np.array([0.0, 3e-5, 1e-5]))]
    c._force_t = [t for t, _ in c.force_log]
    ts = np.array([0.01, 0.5, 0.77, 2.9, 4.0, 6.3, 9.99, 13.5])
    many = c._references(ts)[:, 9:13]
    for t, q in zip(ts, many, strict=True):
        assert q.tobytes() == c.reference(float(t))[3].tobytes()


def _start_plain(t, cmd, offset):
    """WingOscillator.start's cycle as first written: StrokeCycle's properties on the command."""
    from flapcli.kinematics import StrokeCycle

    c = StrokeCycle(cmd.omega, cmd.delta, offset, cmd.eta - offset)
    up, dn = c.omega - c.delta, c.omega + c.sigma
    params = np.array(
        [
            [1.0, up, 0.0, t, c.offset, -1.0],
            [1.0, dn, c.xi, t, c.offset, 1.0],
            [1.0 + c.dA, dn, c.xi, t, c.offset, 1.0],
        ]
    )
    return t + c.segment_bounds(), params


@settings(max_examples=100, deadline=None)
@given(
    st.floats(0.0, 20.0),
    st.floats(50.0, 3000.0),
    st.floats(-0.45, 0.45),
    st.lists(st.floats(-0.3, 0.3), min_size=3, max_size=3),
)
def test_an_oscillator_cycle_in_python_floats_is_strokecycles_bit_for_bit(t, omega, split, etas):
    """The wing cycle's segments and event times from Python floats are those of StrokeCycle's
    properties on the command's numpy scalars, over three cycles (the bias carried over)."""
    from flapcli.control.base import RIGHT, WingCommand
    from flapcli.sim import WingOscillator

    o = WingOscillator(RIGHT, on_orbit=True)
    offset = None
    for k, eta in enumerate(etas):
        cmd = WingCommand(np.float64(omega), np.float64(split * omega), np.float64(eta))
        offset = cmd.eta if offset is None else offset
        tk = t + k * 2 * np.pi / omega
        o.start(tk, cmd)
        bounds, params = _start_plain(tk, cmd, offset)
        assert o.bounds.tobytes() == bounds.tobytes() and o._params.tobytes() == params.tobytes()
        assert (o.cycle.offset, o.cycle.dA) == (float(offset), float(cmd.eta - offset))
        offset = cmd.eta


def test_a_record_keeps_a_controllers_plain_info_and_makes_numpy_scalars_plain():
    from flapcli.control.base import PlainInfo
    from flapcli.sim import _plain_dict

    plain = PlainInfo(a=1.0, b=-0.0)
    assert _plain_dict(plain) is plain
    mixed = _plain_dict({"a": np.float64(0.1), "b": np.int64(3), "c": "x"})
    assert mixed == {"a": 0.1, "b": 3, "c": "x"}
    assert [type(v) for v in mixed.values()] == [float, int, str]
    assert _plain_dict(None) == {} and _plain_dict({}) == {}


def test_the_fast_constructors_make_the_dataclasses_own_objects():
    """WingCommand.of and CycleContext.of build what the frozen dataclasses' constructors build:
    equal, the same repr and hash, frozen, each context with an info dict of its own, and
    dataclasses.replace works on them."""
    import dataclasses

    from flapcli.control.base import CycleContext, WingCommand

    fast, plain = WingCommand.of(760.0, -3.5, 0.02), WingCommand(760.0, -3.5, 0.02)
    assert fast == plain and repr(fast) == repr(plain) and hash(fast) == hash(plain)
    assert fast != WingCommand(760.0, -3.5, 0.0)
    assert dataclasses.replace(fast, eta=0.0) == WingCommand(760.0, -3.5, 0.0)
    y, ms = np.arange(13.0), np.ones(13)
    a, b = CycleContext.of(0.5, -1, 7, y, ms, None), CycleContext(0.5, -1, 7, y, ms, None)
    assert repr(a) == repr(b) and vars(a) == {**vars(b), "state": y, "mean_state": ms}
    assert all(getattr(a, f.name) is getattr(b, f.name) for f in dataclasses.fields(b) if f.name != "info")
    assert dataclasses.replace(a, mean_state=None).mean_state is None
    assert a.info == {} and a.info is not CycleContext.of(0.5, -1, 7, y).info
    for obj in (fast, a):
        with pytest.raises(dataclasses.FrozenInstanceError):
            obj.side = 0


def test_the_tracking_observer_measures_what_numpy_measures_bit_for_bit():
    """Its compiled distances (refkernel.position_errors) are numpy's norms of the rows' position
    minus the commanded one, bit for bit, on rows before, along and after the paper mission."""
    from flapcli.control.reference import TrackingObserver, Trajectory
    from flapcli.control.refkernel import position_errors

    m = load_mission(ROOT / "configs" / "paper_mission.yaml")
    tr = Trajectory.from_waypoints(m.waypoints)
    rng = np.random.default_rng(2)
    rows = np.zeros((5000, 22))
    rows[:, 0] = np.sort(rng.uniform(-1.0, m.duration + 1.0, len(rows)))
    rows[:, 1:4] = tr.positions(rows[:, 0]) + 10.0 ** rng.uniform(-9, -2, (len(rows), 3)) * rng.normal(
        size=(len(rows), 3)
    )
    err = np.empty(len(rows))
    position_errors(rows, tr.times, tr.points, err)
    want = np.linalg.norm(rows[:, 1:4] - tr.positions(rows[:, 0]), axis=1)
    assert err.tobytes() == want.tobytes()
    obs = TrackingObserver(tr)
    obs(rows[:3000])
    obs(rows[3000:])
    assert obs.result() == {
        "rows": 5000,
        "sum_sq": float(want[:3000] @ want[:3000]) + float(want[3000:] @ want[3000:]),
        "max": float(want.max()),
    }
