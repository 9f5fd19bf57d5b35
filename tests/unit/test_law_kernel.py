"""The compiled per-wingbeat control law (flapcli.control.lawkernel) computes exactly what the
numpy form it replaced computes, bit for bit: the same BLAS products (numba's np.dot calls the
gemv numpy's @ calls; the Fortran-ordered stability rows as numpy's strided product sums them)
and the same IEEE operations in the same order, so a flight's time history does not move.

The reference is that numpy form, kept here (:class:`PlainWingbeat`: the controller with the
law as first written, its state in its own attributes). Compared on random cycle means, on
every computation of real flights (observer on and off, rate noise, no integral, scheduled
allocation, saturating wrenches), and closed loop on a kicked flight of a mismatched vehicle.
"""

import copy
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from flapcli.config import load_mission
from flapcli.control import design as lin
from flapcli.control.allocation import PRIMARY, Allocator
from flapcli.control.base import LEFT, RIGHT, CycleContext, WingCommand
from flapcli.control.refkernel import attitude_rates
from flapcli.control.sensors import SensedController, Sensors
from flapcli.control.wingbeat import (
    HEADING_INTEGRAL_LIMIT,
    INTEGRAL_LIMIT,
    OBSERVER_ROWS,
    PHASE_REF_LIMIT,
    DesignModel,
    WingbeatController,
)
from flapcli.dynamics import attitude_error, rotation
from flapcli.fly_mission import build_controller, fly
from flapcli.sim import FlightResult

ROOT = Path(__file__).resolve().parents[2]
_COMMAND_INDEX = np.array(lin.COMMAND_ROWS)


def _max_scale_plain(al: Allocator, base, du) -> float:
    s = 1.0
    upper, lower, b, d = al.upper.tolist(), al.lower.tolist(), base.tolist(), du.tolist()
    for j in range(6):
        if d[j] > 0:
            s = min(s, (upper[j] - b[j]) / d[j])
        elif d[j] < 0:
            s = min(s, (lower[j] - b[j]) / d[j])
    return max(0.0, s)


def allocate_plain(al: Allocator, wrench):
    """Allocator.allocate as first written (numpy products, Python floats for the scales)."""
    w = np.asarray(wrench, float)[list(al.commanded_axes)]
    prim = np.array([r in PRIMARY for r in al.commanded_axes])
    u1 = al._P @ np.where(prim, w, 0.0)
    s1 = _max_scale_plain(al, np.zeros(6), u1)
    u = s1 * u1
    u2 = al._P @ np.where(prim, 0.0, w)
    s2 = _max_scale_plain(al, u, u2)
    u = u + s2 * u2
    return np.minimum(np.maximum(u, al.lower), al.upper), s1, s2


class PlainWingbeat(WingbeatController):
    """The wingbeat controller with its law in numpy, as it was before it was compiled."""

    def __post_init__(self):
        super().__post_init__()
        self.p_force = np.zeros(3)
        self.p_moment = np.zeros(3)
        self.p_theta = 0.0
        self.p_pred = None
        self.p_n = 0
        self.p_integral = np.zeros(3)
        self.p_heading = 0.0
        self.p_t_last = 0.0
        self.p_phase_last = 0.0
        self.p_v_prev = np.zeros(lin.N_V)
        self.p_du_prev = np.zeros(6)
        self.p_last = {}

    def _reference_now(self, ts):
        return self._references(np.array(ts, dtype=float), np.repeat(self.p_force[None, :], len(ts), axis=0))

    def _allocate_plain(self, wrench):
        if self.allocation != "scheduled" or not self.p_last:
            du, s1, s2 = allocate_plain(self.allocator_hover, wrench)
            return self.u_trim + du, s1, s2
        return self._allocate(wrench)  # the scheduled step in Python (its Allocator: tested below)

    def _observe_plain(self, t, ybar, R):
        if self.p_pred is not None:
            r = ybar - self.p_pred
            self.p_n += 1
            g = self._obs_gain
            gain = np.where(g > 0, np.maximum(g, 1.0 / self.p_n), 0.0)
            gain[5] = self._obs_first_z if self.p_n == 1 else g[5]
            dd = gain * (self._obs_inv @ r[list(OBSERVER_ROWS)])
            lim = self._obs_limit
            self.p_force = np.clip(self.p_force + R @ dd[0:3], -lim[0:3], lim[0:3])
            self.p_moment = np.clip(self.p_moment + dd[3:6], -lim[3:6], lim[3:6])
            if self.lin.with_phase:
                th = -self.p_moment[2] / self.phase_yaw
                self.p_theta = min(max(th, -PHASE_REF_LIMIT), PHASE_REF_LIMIT)
        self.force_log.append((t, self.p_force.copy()))
        self._force_t.append(t)

    def command(self, ctx):
        t = ctx.t
        i = 0 if ctx.side == RIGHT else 1
        last = self.p_last
        if last and t - last["t"] < 0.5 * self.T and ctx.side != last["side"]:
            return self._hold(ctx, i)
        prev_clock = self.wing_clock.get(ctx.side)
        if prev_clock is not None:
            self.wing_clock[ctx.side] = (t, ctx.cycle_index, prev_clock[2])
        if ctx.mean_state is None:
            self.p_last = {"t": t, "wrench": np.zeros(6), "s1": 1.0, "s2": 1.0, "phase": 0.0}
            self.p_last.update({"Mz_total": 0.0, "side": ctx.side, "saturated": 0.0})
            self.u = self.u_trim.copy()
            self.p_t_last = self._last_t = t
            return self._hold(ctx, i)
        x_meas = ctx.mean_state
        t_meas = 0.5 * (self.p_t_last + t)
        q4 = x_meas[6:10]
        q = q4 / math.sqrt(q4.dot(q4))
        h_m, t_n = t - t_meas, t + 0.5 * self.T
        ref = self._reference_now((t_meas - h_m, t_meas, t, t_n, t_n + 0.5 * self.T))
        p_c, v_c, q_c, th_c = ref[1, 0:3], ref[1, 3:6], ref[1, 9:13], ref[1, 15]
        q_now, th_now = ref[2, 9:13], ref[2, 15]
        v_n, q_n, thrust, th_n = ref[3, 3:6], ref[3, 9:13], ref[3, 14], ref[3, 15]
        psi = ref[2, 13]
        Rc = rotation((math.cos(0.5 * psi), math.sin(0.5 * psi), 0.0, 0.0))
        w_c, w_n, wdot_n, scratch = np.empty(3), np.empty(3), np.empty(3), np.empty(3)
        attitude_rates(ref[0, 9:13], q_c, q_now, h_m, h_m, w_c, scratch)
        attitude_rates(q_now, q_n, ref[4, 9:13], 0.5 * self.T, 0.5 * self.T, w_n, wdot_n)
        R = rotation(q)
        ybar = np.zeros(len(lin.MEAN_STATES))
        ybar[0:3] = Rc.T @ (x_meas[0:3] - p_c)
        ybar[3:6] = x_meas[3:6] - R.T @ v_c
        ybar[6:9] = attitude_error(q, q_c)
        ybar[9:12] = x_meas[10:13] - w_c
        phase = self._phase_difference(t)
        ybar[12] = 0.5 * (phase + self.p_phase_last) - th_c - self.theta_trim - self.p_theta
        if self.observer:
            self._observe_plain(t, ybar, R)
        if self.rate_noise > 0 and self.p_pred is not None:
            k = self._rate_filter_gain()
            ybar[9:12] = self.p_pred[9:12] + k * (ybar[9:12] - self.p_pred[9:12])
        if self.integral and t > self.p_t_last:
            self.p_integral = np.clip(
                self.p_integral + (x_meas[0:3] - p_c) * (t - self.p_t_last), -INTEGRAL_LIMIT, INTEGRAL_LIMIT
            )
        self.p_t_last = t
        self.p_phase_last = phase
        y = self.lin.Rm @ ybar + self.lin.Rv @ self.p_v_prev
        z = np.zeros(lin.N_Z + 2)
        z[: lin.N_PHYS] = y[: lin.N_PHYS]
        z[lin.I_INT] = Rc.T @ self.p_integral
        z[lin.I_PHASE] = phase - th_now - self.theta_trim - self.p_theta
        z[lin.N_Z :] = self.p_du_prev[4:6]
        w5 = -self.K @ z
        if math.isfinite(self.heading_integral_time):
            e = ybar[6]
            e = math.copysign(max(abs(e) - self.heading_deadband, 0.0), e)
            self.p_heading += e * 2.0 * (t - t_meas)
            lim = HEADING_INTEGRAL_LIMIT * self.heading_integral_time
            self.p_heading = min(max(self.p_heading, -lim), lim)
            w5[2] -= self.K[2, 6] * self.p_heading / self.heading_integral_time
        x_n = np.concatenate((rotation(q_n).T @ (v_n - self._wind), w_n))
        ff = np.zeros(6)
        ff[0] = thrust
        ff[3:5] = (self.inertia * wdot_n - self.S[3:6] @ x_n - self.design_model.phase_wrench[3:6] * th_n)[:2]
        if self.observer:
            ff[3:5] -= self.p_moment[:2]
        wrench = ff.copy()
        wrench[_COMMAND_INDEX] += w5
        u, s1, s2 = self._allocate_plain(wrench)
        du = u - (self.u_trim + self.allocator_hover._P @ ff[_COMMAND_INDEX])
        self.p_v_prev = self.U @ du + self.W @ self.p_du_prev[4:6]
        self.p_du_prev = du
        if self.observer or self.rate_noise > 0:
            self.p_pred = self._obs_M0 @ z[lin.MEAN_STATES] + self._obs_M1 @ self.p_v_prev
        if self.record is not None:
            self.record.append((t, du))
        self.u = u
        near_upper, near_lower = (
            self.upper - 1e-9 * np.abs(self.upper),
            self.lower + 1e-9 * np.abs(self.lower),
        )
        at_limit = bool((u >= near_upper).any() or (u <= near_lower).any())
        self.p_last = {
            "t": t,
            "wrench": wrench,
            "s1": s1,
            "s2": s2,
            "phase": phase,
            "side": ctx.side,
            "Mz_total": self.b_yaw * w5[4] + self.phase_yaw * phase,
            "saturated": float(s1 < 1.0 or s2 < 1.0 or at_limit),
        }
        self._last_t = t
        return self._hold(ctx, i)

    def info(self, side):
        if not self.p_last:
            return {}
        w = np.asarray(self.p_last["wrench"], dtype=float).tolist()
        last = self.p_last
        return {
            "Fx_des": w[0],
            "Fy_des": w[1],
            "Fz_des": w[2],
            "Mx_des": w[3],
            "My_des": w[4],
            "Mz_des": last["Mz_total"],
            "Mz_frequency": self.b_yaw * w[5],
            "nu_des": w[5],
            "saturation_primary": last["s1"],
            "saturation_secondary": last["s2"],
            "saturated": last["saturated"],
            "phase_difference_rad": last["phase"],
        }


def _state(c) -> list:
    """The running state after a computation, as bytes (the compiled controller's or the plain's)."""
    if isinstance(c, PlainWingbeat):
        pred = c.p_pred
        parts = [c.u, c.p_du_prev, c.p_v_prev, c.p_force, c.p_moment, c.p_integral]
        scalars = [c.p_theta, c.p_heading, c.p_t_last, c.p_phase_last]
    else:
        pred = c._obs_pred
        parts = [c.u, c.du_prev, c.v_prev, c.force_estimate, c.moment_estimate, c.integral_state]
        scalars = [c.theta_dist, c.heading_state, c.t_last, c.phase_last]
    out = [np.asarray(p, float).tobytes() for p in parts] + [float(s) for s in scalars]
    return out + [None if pred is None else np.asarray(pred).tobytes()]


def _same(a: WingbeatController, b: PlainWingbeat, ca, cb) -> None:
    assert ca == cb  # the WingCommand: frequency, split cycle, bias, as the same floats
    assert _state(a) == _state(b)
    assert a.info(RIGHT) == b.info(RIGHT)  # every reported number, bit for bit (float ==)
    assert [f.tobytes() for _, f in a.force_log] == [f.tobytes() for _, f in b.force_log]


class Lockstep:
    """A controller that asks the compiled controller and the plain one the same thing every
    cycle, checks they agree bit for bit, and flies the compiled one's command."""

    def __init__(self, a, b):
        self.a, self.b = a, b
        self.computed = self.saturated = 0

    def command(self, ctx):
        ca, cb = self.a.command(ctx), self.b.command(ctx)
        _same(self.a, self.b, ca, cb)
        if ctx.mean_state is not None:
            self.computed += 1
            self.saturated += self.a.info(RIGHT).get("saturated", 0.0) > 0
        return ca

    def info(self, side):
        return self.a.info(side)

    def history_observer(self):
        return self.a.history_observer()

    def summary(self, res):
        return self.a.summary(res)

    def __getattr__(self, name):  # what else the flight asks of its controller
        return getattr(self.a, name)


@pytest.fixture(scope="module")
def paper_mission():
    return load_mission(ROOT / "configs" / "paper_mission.yaml")


@pytest.fixture(scope="module")
def flown_design(paper_mission):
    """The flown design model of the paper mission (identified: Fortran-ordered stability)."""
    c = build_controller(paper_mission)
    assert c.S.flags.f_contiguous and not c.S.flags.c_contiguous  # the strided-product path
    return c.design_model, c.plant


@pytest.fixture(scope="module")
def simplified_design(paper_mission):
    """The simplified design model of the paper vehicle (its free-body rocking derivatives cost
    0.1-0.2 s), made once for the module; each use takes its own copy."""
    return DesignModel.simplified("quasi_steady", paper_mission.vehicle)


def _pair(mission, design=None, plant=None, **overrides):
    spec = mission.controller
    a = WingbeatController.from_spec(spec, mission, design_model=design, plant=plant)
    b = PlainWingbeat.from_spec(spec, mission, design_model=design, plant=plant)
    for k, v in overrides.items():
        setattr(a, k, v)
        setattr(b, k, v)
    return a, b


def _short(mission, duration=1.5):
    """The paper mission's first three waypoints flown within ``duration`` (s) (a climb and a
    turning leg: commanded velocities and rates, so that the feedforward's stability loads are
    not zero), kicked off its orbit."""
    wp = mission.waypoints[:3]
    wp = [
        replace(w, time=w.time * duration / wp[-1].time, position=tuple(0.25 * x for x in w.position))
        for w in wp
    ]
    return replace(
        mission,
        duration=duration,
        waypoints=wp,
        initial=replace(mission.initial, attitude_deg=(0.0, 0.6, -0.4), rates=(0.3, -0.2, 0.25)),
    )


unit = st.floats(-1.0, 1.0, allow_nan=False)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    st.lists(
        st.tuples(st.lists(unit, min_size=13, max_size=13), unit, st.booleans()), min_size=2, max_size=8
    ),
    st.sampled_from(["flown", "simplified", "simplified_fortran"]),
    st.booleans(),
    st.booleans(),
    st.booleans(),
    st.floats(0.0, 2.0),
    st.floats(0.0, 13.0),
)
def test_random_cycle_means_give_the_same_law_bit_for_bit(
    paper_mission, flown_design, simplified_design, steps, design, observer, noisy, integral, size, t0
):
    """Random cycle means (position errors up to ``size`` x 10 mm, speeds 0.3 m/s, any
    attitude, rates 3 rad/s: saturating wrenches among them) anywhere along the paper mission
    (from ``t0``, s), random phase differences, the wing that asks alternating; observer, rate
    blend and integrals on and off."""
    dm, plant = flown_design
    if design != "flown":
        dm, plant = copy.deepcopy(simplified_design), None  # of the paper vehicle
        if design == "simplified_fortran":  # the same numbers held in Fortran order
            dm = replace(dm, stability=np.asfortranarray(dm.stability))
    a, b = _pair(paper_mission, dm, plant, observer=observer, integral=integral)
    if noisy:
        a.rate_noise = b.rate_noise = math.radians(5.0)
    t = t0
    side = RIGHT
    for c in (a, b):
        c.command(CycleContext(t, side, 0, np.zeros(13)))  # the first wingbeat holds trim
    scale = np.array([0.01 * size] * 3 + [0.3] * 3 + [0.5] * 4 + [3.0] * 3)
    for k, (x, dphase, flip) in enumerate(steps, start=1):
        t += a.T * (1.0 + 0.01 * dphase)  # a wingbeat, give or take
        side = -side if flip else side
        ms = np.array(x) * scale
        ms[6] += 1.5  # the quaternion: any attitude within 60 deg or so of level
        for c in (a, b):
            c.wing_clock[LEFT] = (t - 1e-4 * dphase, k, c.omega0)  # a phase difference
            c.wing_clock[RIGHT] = (t, k, c.omega0)
        ctx = CycleContext(t, side, k, np.zeros(13), ms, np.zeros(6))
        _same(a, b, a.command(ctx), b.command(ctx))


@pytest.mark.parametrize(
    "case",
    ["default", "observer_off", "rate_noise", "no_integral", "scheduled", "simplified", "saturating"],
)
def test_every_computation_of_a_flight_is_the_plain_law_bit_for_bit(
    paper_mission, flown_design, simplified_design, case
):
    """A kicked 1.5 s of the paper mission, each computation checked as it flies."""
    m = _short(paper_mission)
    dm, plant = flown_design
    over = {}
    if case == "observer_off":
        over["observer"] = False
    elif case == "no_integral":
        over["integral"] = False
    elif case == "scheduled":
        m = replace(m, controller=replace(m.controller, allocation="scheduled"))
    elif case == "simplified":
        assert m.vehicle == paper_mission.vehicle
        dm, plant = copy.deepcopy(simplified_design), None  # of m.vehicle, the paper vehicle
    elif case == "saturating":  # 40 mm off and spinning: the allocation scales the commands down
        m = replace(m, initial=replace(m.initial, position=(0.02, -0.03, 0.04), rates=(2.0, -1.5, 2.5)))
    a, b = _pair(m, dm, plant, **over)
    ls = Lockstep(a, b)
    ctl = ls
    if case == "rate_noise":
        sensors = Sensors(rate_noise=math.radians(5.0), attitude_noise=0.002, seed=7)
        m = replace(m, sensors=sensors)
        ctl = SensedController(ls, sensors)
        a.rate_noise = b.rate_noise = sensors.rate_noise
    res = fly(m, controller=ctl)
    assert ls.computed >= 10
    if case == "saturating":
        assert ls.saturated >= 3
    else:
        assert res.status in ("ok", "degraded")


def _flown(res: FlightResult) -> dict:
    out = res.to_dict()
    for k in ("wall_time_s", "real_time_factor"):
        out.pop(k)
    return out


def test_a_kicked_mismatched_flight_closed_loop_is_the_plain_laws(paper_mission, flown_design):
    """Designed for the paper vehicle, flown on one 6 % heavier with its centre of mass moved,
    kicked: the compiled law's flight and the plain law's are the same flight (status, every
    recorded state, every wingbeat's record, the summary)."""
    m = _short(paper_mission, 2.0)
    v = m.vehicle
    flown = replace(m, vehicle=replace(v, mass=v.mass * 1.06, cg=(0.0, 0.0, 0.1e-3)))
    dm, plant = flown_design
    a, b = _pair(m, dm, plant)
    ra, rb = fly(flown, controller=a), fly(flown, controller=b)
    assert ra.status == rb.status
    assert ra.states.tobytes() == rb.states.tobytes()
    assert ra.wrench.tobytes() == rb.wrench.tobytes()
    assert [c.controller for c in ra.cycles] == [c.controller for c in rb.cycles]
    assert [(c.omega, c.delta, c.eta) for c in ra.cycles] == [(c.omega, c.delta, c.eta) for c in rb.cycles]
    assert _flown(ra) == _flown(rb)
    assert np.linalg.norm(a.moment_estimate) > 0  # the observer did read the mismatch


def test_the_controller_state_attributes_are_views_of_what_the_law_updates(paper_mission):
    """Setting the estimates, the phase offset and the integrals from outside (as tests and a
    user may) is what the next computation starts from."""
    c = WingbeatController.from_spec(paper_mission.controller, paper_mission)
    c.force_estimate = np.array([1e-5, -2e-5, 3e-6])
    c.moment_estimate = [1e-9, 2e-9, 3e-9]
    c.theta_dist = 0.01
    assert c._est.tolist() == [1e-5, -2e-5, 3e-6, 1e-9, 2e-9, 3e-9]
    c.integral_state, c.u = [1e-4, 0.0, -2e-4], c.u_trim + 1e-3  # written into the law's state
    for part in (c.u, c.integral_state, c.v_prev, c.du_prev, c.force_estimate):
        assert np.shares_memory(part, c._state)
    assert c.integral_state.tolist() == [1e-4, 0.0, -2e-4] and c.u.tobytes() == (c.u_trim + 1e-3).tobytes()
    assert c.theta_dist == 0.01 and c.last == {} and c.info(RIGHT) == {}
    ref = c._reference_now((0.1, 0.2))
    assert ref.tobytes() == c._reference_at(0.1, 0.2).tobytes()


@pytest.mark.parametrize("how", ["deepcopy", "pickle"])
def test_a_copied_controller_flies_as_the_original(paper_mission, how):
    """A copy (deepcopy, or pickled as a sweep ships its design to the workers) keeps its state's
    parts as views of the array the compiled law updates: it flies the original's flight bit
    for bit (kicked, so that the law moves every part), and the original is not moved by it."""
    import copy
    import pickle

    from flapcli.sim import simulate

    c = WingbeatController.from_spec(paper_mission.controller, paper_mission)
    twin = copy.deepcopy(c) if how == "deepcopy" else pickle.loads(pickle.dumps(c))
    initial = replace(paper_mission.initial, rates=(0.5, -0.4, 0.3))
    runs = [simulate(paper_mission.vehicle, x, 0.3, initial, paper_mission.settings) for x in (twin, c)]
    assert runs[0].states.tobytes() == runs[1].states.tobytes()
    assert [r.controller for r in runs[0].cycles] == [r.controller for r in runs[1].cycles]
    assert twin.u.tobytes() == c.u.tobytes() and twin.v_prev.tobytes() == c.v_prev.tobytes()
    assert twin.integral_state.tobytes() == c.integral_state.tobytes() and np.any(c.v_prev != 0)
    assert not np.shares_memory(twin._state, c._state)


def test_allocation_is_the_plain_allocation_bit_for_bit():
    """Allocator.allocate (compiled) on random wrenches, saturating ones included."""
    rng = np.random.default_rng(5)
    for _ in range(200):
        al = Allocator(rng.normal(size=(6, 6)), -rng.uniform(0.1, 1, 6), rng.uniform(0.1, 1, 6))
        w = rng.normal(size=6) * 10.0 ** rng.uniform(-3, 1)
        got, want = al.allocate(w), allocate_plain(al, w)
        assert got[0].tobytes() == want[0].tobytes() and got[1:] == want[1:]


def test_the_first_wingbeat_holds_trim_and_reports_it(paper_mission):
    a, b = _pair(paper_mission)
    ctx = CycleContext(0.0, RIGHT, 0, np.zeros(13))
    ca, cb = a.command(ctx), b.command(ctx)
    assert ca == cb == WingCommand(a.omega0 + a.u_trim[2], a.u_trim[0], a.u_trim[4])
    assert a.info(RIGHT) == b.info(RIGHT)
    signs = [math.copysign(1.0, c.info(RIGHT)["Mz_frequency"]) for c in (a, b)]
    assert signs[0] == signs[1]  # a zero of the same sign
