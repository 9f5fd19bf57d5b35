"""The flight loop: wing oscillators, event-aligned RK4 on the 6-DOF, controller per cycle.

The simulator (:func:`simulate`), its result (:class:`FlightResult`) and the exporters
(:mod:`flapcli.report.flight`) are kept apart.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from .aero.kernels import constants_array
from .aero.quasi_steady import QuasiSteadyConstants
from .aero.truth import BladeElements
from .averaging import cycle_average_closed, hover_frequency
from .control.base import LEFT, RIGHT, Controller, CycleContext, WingCommand
from .dynamics import (
    MODEL_AVERAGED,
    MODEL_CODES,
    N_STATE,
    initial_state,
    quat_from_euler,
    quat_to_euler,
    quat_to_matrix,
    rk4_interval,
    wrench_at,
)
from .kinematics import StrokeCycle
from .vehicle import Vehicle

STATE_COLUMNS = ("X", "Y", "Z", "u", "v", "w", "q0", "q1", "q2", "q3", "p", "q", "r")


@dataclass(frozen=True)
class SimulationSettings:
    """Numerics and stop rules of a flight.

    Attributes
    ----------
    model : str
        ``truth`` | ``quasi_steady`` | ``averaged``.
    blade_elements : int
        Gauss points per wing, split over the planform's two straight pieces.
    steps_per_cycle : int
        RK4 steps per hover wingbeat; steps are aligned with every stroke event of both wings.
    max_tilt_deg : float
        A flight whose body x tilts further from vertical than this has diverged (deg).
    ground_altitude : float or None
        Inertial X (m) below which the flight stops on ground contact.
    max_speed : float
        Speed (m/s) beyond which the flight has diverged.
    record_every : int
        Keep every n-th RK4 step in the time history.
    """

    model: str = "truth"
    blade_elements: int = 12
    steps_per_cycle: int = 48
    max_tilt_deg: float = 90.0
    ground_altitude: float | None = None
    max_speed: float = 20.0
    record_every: int = 3


@dataclass(frozen=True)
class InitialConditions:
    """Initial state: inertial position (m), Z-Y-X Euler attitude (deg), inertial velocity
    (m/s), body rates (rad/s). ``on_orbit`` adds minus the cycle mean of the integrated
    periodic accelerations of the first wingbeat to velocity and rates (MODEL.md), so that a
    trimmed hover starts on its periodic orbit instead of drifting, and starts each wing at
    the bias offset of its first command (as if it had been flapping so before: otherwise the
    realizable timing makes the first cycle a bias change from zero, a one-wingbeat pitching
    kick of about two thirds of the trim bias's moment)."""

    position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    attitude_deg: tuple[float, float, float] = (0.0, 0.0, 0.0)
    velocity: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rates: tuple[float, float, float] = (0.0, 0.0, 0.0)
    on_orbit: bool = True


class WingOscillator:
    """One wing's forcing function across cycles (realizable bias timing)."""

    def __init__(self, side: int, on_orbit: bool = False):
        self.side = side
        self.on_orbit = on_orbit  # the first cycle starts at its own bias offset (no transient)
        self.eta_last = 0.0
        self.cycle: StrokeCycle | None = None
        self.command: WingCommand | None = None
        self.t_start = 0.0
        self.index = -1
        self.segment = 0
        self.bounds = np.array([0.0, math.inf])

    def start(self, t: float, cmd: WingCommand) -> None:
        offset = cmd.eta if (self.on_orbit and self.index < 0) else self.eta_last
        self.command = cmd
        self.t_start = t
        self.index += 1
        self.segment = 0
        if cmd.omega > 0:
            c = StrokeCycle(cmd.omega, cmd.delta, offset, cmd.eta - offset)
            self.cycle = c
            self.bounds = t + c.segment_bounds()
            self.eta_last = cmd.eta
            up = c.omega - c.delta
            dn = c.omega + c.sigma
            self._params = np.array(
                [
                    [1.0, up, 0.0, t, c.offset, -1.0],
                    [1.0, dn, c.xi, t, c.offset, 1.0],
                    [1.0 + c.dA, dn, c.xi, t, c.offset, 1.0],
                ]
            )
        else:  # wings stopped: hold position, no events
            self.cycle = None
            self.bounds = np.array([t, math.inf])
            self._params = np.array([[1.0, 0.0, 0.0, t, self.eta_last, -1.0]])

    @property
    def next_event(self) -> float:
        return float(self.bounds[self.segment + 1])

    def advance(self) -> bool:
        """Pass the next event; True when the cycle has ended."""
        self.segment += 1
        return self.cycle is None or self.segment >= 3

    def interval_params(self) -> np.ndarray:
        """[A, Omega, phase0, t_start, offset, stroke_sign] of the current segment."""
        return self._params[0 if self.cycle is None else self.segment]


@dataclass
class FlightResult:
    """Time histories and per-cycle records of one flight (SI; angles in rad).

    Attributes
    ----------
    t : ndarray (n,)
        Times (s) of the recorded states.
    states : ndarray (n, 13)
        States (see :class:`flapcli.dynamics.StateIndex`).
    wing_phi : ndarray (n, 2)
        Stroke angles (rad) of the right and left wings.
    wrench : ndarray (n, 6)
        Body-frame aerodynamic forces and moments (N, N m).
    cycles : list of dict
        One record per wing cycle: side, index, t_start, omega, delta, eta, offset, dA,
        mean state and wrench over the cycle, and what the controller reported.
    status : str
        ``ok``, ``diverged`` or ``interrupted``.
    """

    t: np.ndarray
    states: np.ndarray
    wing_phi: np.ndarray
    wrench: np.ndarray
    cycles: list
    status: str
    reason: str
    simulated_time: float
    wall_time: float
    settings: SimulationSettings
    extra: dict = field(default_factory=dict)

    @property
    def partial(self) -> bool:
        return self.status != "ok"

    @property
    def euler(self) -> np.ndarray:
        """Z-Y-X Euler angles (rad) [roll, pitch, yaw] of the recorded states."""
        return quat_to_euler(self.states[:, 6:10])

    @property
    def position(self) -> np.ndarray:
        return self.states[:, 0:3]

    def n_cycles(self, side: int = RIGHT) -> int:
        return sum(1 for c in self.cycles if c["side"] == side and c.get("complete", True))

    def velocity_inertial(self) -> np.ndarray:
        R = quat_to_matrix(self.states[:, 6:10])
        return np.einsum("nij,nj->ni", R, self.states[:, 3:6])

    def to_pandas(self):
        """Time history: time, X, Y, Z, inertial and body velocities, roll, pitch, yaw (deg),
        body rates, wing angles (deg), forces and moments."""
        import pandas as pd

        e = np.rad2deg(self.euler)
        vi = self.velocity_inertial()
        cols = {
            "time": self.t,
            "X": self.states[:, 0],
            "Y": self.states[:, 1],
            "Z": self.states[:, 2],
            "VX": vi[:, 0],
            "VY": vi[:, 1],
            "VZ": vi[:, 2],
            "u": self.states[:, 3],
            "v": self.states[:, 4],
            "w": self.states[:, 5],
            "roll_deg": e[:, 0],
            "pitch_deg": e[:, 1],
            "yaw_deg": e[:, 2],
            "p": self.states[:, 10],
            "q": self.states[:, 11],
            "r": self.states[:, 12],
            "phi_R_deg": np.rad2deg(self.wing_phi[:, 0]),
            "phi_L_deg": np.rad2deg(self.wing_phi[:, 1]),
            "Fx": self.wrench[:, 0],
            "Fy": self.wrench[:, 1],
            "Fz": self.wrench[:, 2],
            "Mx": self.wrench[:, 3],
            "My": self.wrench[:, 4],
            "Mz": self.wrench[:, 5],
        }
        for k, v in self.extra.get("timeseries", {}).items():
            cols[k] = v
        return pd.DataFrame(cols)

    def controls_to_pandas(self):
        """One row per wingbeat (pairs the i-th cycles of the two wings)."""
        import pandas as pd

        right = [c for c in self.cycles if c["side"] == RIGHT]
        left = {c["index"]: c for c in self.cycles if c["side"] == LEFT}
        rows = []
        for c in right:
            lc = left.get(c["index"])
            row = {
                "cycle": c["index"],
                "t_start": c["t_start"],
                "omega_R": c["omega"],
                "omega_L": lc["omega"] if lc else math.nan,
                "delta_R": c["delta"],
                "delta_L": lc["delta"] if lc else math.nan,
                "eta_R": math.degrees(c["eta"]),
                "eta_L": math.degrees(lc["eta"]) if lc else math.nan,
                "t_start_L": lc["t_start"] if lc else math.nan,
                "frequency_R_hz": c["omega"] / (2 * math.pi),
                "frequency_L_hz": lc["omega"] / (2 * math.pi) if lc else math.nan,
                "complete": bool(c.get("complete", False)),
            }
            for k, v in c.get("controller", {}).items():
                row[k] = v
            rows.append(row)
        return pd.DataFrame(rows)


@njit(cache=True)
def _wrench_series(ts, ys, params, param_index, model, r_nodes, weights, chords, const, fixed, out):
    w = np.empty(6)
    for i in range(ts.shape[0]):
        wings = params[param_index[i]]
        wrench_at(
            ts[i], ys[i], wings[:, :6], model, r_nodes, weights, chords, const, fixed[param_index[i]], w
        )
        out[i, :] = w


def _orbit_correction(vehicle, elements, const, cmds, y0, model) -> tuple[np.ndarray, ...]:
    """Offsets of the initial body velocity, rates, position and attitude (body frame) that
    make their means over the first right-wing cycle equal the requested initial values, with
    the body held at its initial state to integrate the periodic accelerations: minus the
    cycle mean of their single and double integrals (a body that starts at attitude 0 at the
    start of a cycle rocks about a mean attitude that is not 0)."""
    osc = [WingOscillator(RIGHT, True), WingOscillator(LEFT, True)]
    for o, c in zip(osc, cmds, strict=True):
        o.start(0.0, c)
    if osc[0].cycle is None or model == MODEL_AVERAGED:
        return np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3)
    T = osc[0].cycle.period
    x, wq = np.polynomial.legendre.leggauss(24)
    acc_int = np.zeros(3)
    ang_int = np.zeros(3)
    acc_int2 = np.zeros(3)
    ang_int2 = np.zeros(3)
    w = np.empty(6)
    yrest = y0.copy()
    yrest[3:6] = 0.0
    yrest[10:13] = 0.0
    R = quat_to_matrix(y0[6:10])
    g_body = R.T @ np.array([-vehicle.gravity, 0.0, 0.0])
    inertia = vehicle.inertia_diag
    fixed = np.zeros(6)
    # integrate over the union of both wings' segment bounds within [0, T]
    cuts = sorted({0.0, T, *[b for o in osc for b in o.bounds if 0 < b < T]})
    for a, b in zip(cuts[:-1], cuts[1:], strict=True):
        mid = 0.5 * (a + b)
        for o in osc:
            while o.cycle is not None and o.segment < 2 and o.next_event <= mid:
                o.advance()
        wings = np.stack([o.interval_params() for o in osc])
        for xi, wi in zip(x, wq, strict=True):
            tau = a + (b - a) * (xi + 1) / 2
            wrench_at(tau, yrest, wings, model, elements.r, elements.weight, elements.chord, const, fixed, w)
            acc = w[:3] / vehicle.mass + g_body
            alpha = w[3:] / inertia
            weight = (b - a) / 2 * wi * (T - tau) / T
            acc_int += weight * acc
            ang_int += weight * alpha
            acc_int2 += 0.5 * (T - tau) * weight * acc
            ang_int2 += 0.5 * (T - tau) * weight * alpha
    dv, dw = -acc_int, -ang_int
    return dv, dw, -0.5 * T * dv - acc_int2, -0.5 * T * dw - ang_int2


class _Hold:
    """A controller that repeats each wing's first command (the trial wingbeat of an on-orbit
    start)."""

    def __init__(self, cmds):
        self.cmds = {RIGHT: cmds[0], LEFT: cmds[1]}

    def command(self, ctx: CycleContext) -> WingCommand:
        return self.cmds[ctx.side]


def _shift_state(y, dv, dw, dx, dth) -> None:
    """Add body-frame velocity, rate, position and small-rotation offsets to a state in place."""
    y[3:6] += dv
    y[10:13] += dw
    y[0:3] += quat_to_matrix(y[6:10]) @ dx
    q = _quat_times(y[6:10], np.r_[1.0, 0.5 * dth])
    y[6:10] = q / np.linalg.norm(q)


def _rotation_vector(q_ref, q) -> np.ndarray:
    """Small rotation vector (body axes of q_ref) taking q_ref to q."""
    e = _quat_times(np.r_[q_ref[0], -q_ref[1:4]], q)
    return 2.0 * (e[1:4] if e[0] >= 0 else -e[1:4])


def _quat_times(a, b):
    """Quaternion product a b (scalar first)."""
    a0, a1, a2, a3 = a
    b0, b1, b2, b3 = b
    return np.array(
        [
            a0 * b0 - a1 * b1 - a2 * b2 - a3 * b3,
            a0 * b1 + a1 * b0 + a2 * b3 - a3 * b2,
            a0 * b2 - a1 * b3 + a2 * b0 + a3 * b1,
            a0 * b3 + a1 * b2 - a2 * b1 + a3 * b0,
        ]
    )


_COMPILE_TIME: list[float] = []


def warm_up() -> float:
    """Compile (or load from cache) the numba kernels once; returns the seconds it took."""
    if _COMPILE_TIME:
        return 0.0
    t0 = time.perf_counter()
    from .vehicle import paper_vehicle

    v = paper_vehicle()
    el = BladeElements.from_vehicle(v, 4)
    const = constants_array(v)
    y = initial_state((0, 0, 0), (0, 0, 0), (1, 0, 0, 0), (0, 0, 0))
    wings = np.array([[1.0, 700.0, 0.0, 0.0, 0.0, -1.0]] * 2)
    for model in (0, 1, 2):
        rk4_interval(
            0.0,
            y.copy(),
            1e-5,
            1,
            wings,
            model,
            el.r,
            el.weight,
            el.chord,
            const,
            np.zeros(6),
            v.mass,
            v.gravity,
            v.inertia_diag,
            np.empty((1, 13)),
            np.zeros(19),
        )
    _wrench_series(
        np.zeros(1),
        y[None, :],
        wings[None],
        np.zeros(1, dtype=np.int64),
        0,
        el.r,
        el.weight,
        el.chord,
        const,
        np.zeros((1, 6)),
        np.zeros((1, 6)),
    )
    dt = time.perf_counter() - t0
    _COMPILE_TIME.append(dt)
    return dt


def simulate(
    vehicle: Vehicle,
    controller: Controller,
    duration: float,
    initial: InitialConditions = InitialConditions(),
    settings: SimulationSettings = SimulationSettings(),
    progress: Callable[[float], None] | None = None,
    observer: Callable[[CycleContext, WingCommand], dict | None] | None = None,
    _state0: np.ndarray | None = None,
) -> FlightResult:
    """Fly ``vehicle`` for ``duration`` (s) under ``controller``.

    Every stroke event of both wings (upstroke end, mid-downstroke, cycle end) is a step
    boundary; between events ``ceil(dt / h)`` equal RK4 steps, h = (2 pi / omega0) /
    steps_per_cycle. Each wing asks the controller for its command at the start of each of
    its cycles and holds it for the cycle.
    """
    compile_time = warm_up()
    model = MODEL_CODES[settings.model]
    k = QuasiSteadyConstants.from_vehicle(vehicle)
    omega0 = hover_frequency(vehicle, k)
    h_nom = 2 * math.pi / omega0 / settings.steps_per_cycle
    elements = BladeElements.from_vehicle(vehicle, settings.blade_elements)
    const = constants_array(vehicle)
    inertia = vehicle.inertia_diag.astype(np.float64)
    mass, gravity = float(vehicle.mass), float(vehicle.gravity)
    max_tilt = math.radians(settings.max_tilt_deg)

    q0 = quat_from_euler(*np.deg2rad(initial.attitude_deg))
    R0 = quat_to_matrix(q0)
    y = initial_state(initial.position, R0.T @ np.asarray(initial.velocity, float), q0, initial.rates)
    osc = [WingOscillator(RIGHT, initial.on_orbit), WingOscillator(LEFT, initial.on_orbit)]
    cum = np.zeros(19)  # running integral of state (13) and wrench (6)
    t = 0.0
    cycles: list[dict] = []
    open_cycle: dict[int, dict] = {}
    cum_at_start: dict[int, tuple[float, np.ndarray]] = {}

    def start_cycle(o: WingOscillator, t_now: float) -> None:
        prev = open_cycle.get(o.side)
        mean_state = mean_wrench = None
        if prev is not None:
            t_s, c_s = cum_at_start[o.side]
            span = t_now - t_s
            if span > 0:
                m = (cum - c_s) / span
                mean_state, mean_wrench = m[:13].copy(), m[13:].copy()
                prev["mean_state"] = mean_state
                prev["mean_wrench"] = mean_wrench
            prev["complete"] = True
        ctx = CycleContext(
            t=t_now,
            side=o.side,
            cycle_index=o.index + 1,
            state=y.copy(),
            mean_state=mean_state,
            mean_wrench=mean_wrench,
        )
        cmd = controller.command(ctx)
        if not (math.isfinite(cmd.omega) and math.isfinite(cmd.delta) and math.isfinite(cmd.eta)):
            raise FloatingPointError(f"controller returned a non-finite command {cmd}")
        if cmd.omega > 0 and not abs(cmd.delta) < 0.5 * cmd.omega:
            raise FloatingPointError(f"|delta| = {abs(cmd.delta):.4g} rad/s reaches omega/2")
        o.start(t_now, cmd)
        rec = {
            "side": o.side,
            "index": o.index,
            "t_start": t_now,
            "omega": cmd.omega,
            "delta": cmd.delta,
            "eta": cmd.eta,
            "offset": o.cycle.offset if o.cycle else 0.0,
            "dA": o.cycle.dA if o.cycle else 0.0,
            "complete": False,
        }
        info = getattr(controller, "last_info", None)
        if callable(info):
            rec["controller"] = info(o.side) or {}
        if observer is not None:
            extra = observer(ctx, cmd)
            if extra:
                rec.setdefault("controller", {}).update(extra)
        cycles.append(rec)
        open_cycle[o.side] = rec
        cum_at_start[o.side] = (t_now, cum.copy())

    t_chunks, y_chunks, pidx_chunks = [np.array([0.0])], [y[None, :].copy()], [np.array([0])]
    params_list: list[np.ndarray] = []
    fixed_list: list[np.ndarray] = []
    status, reason = "ok", ""
    wall0 = time.perf_counter()
    fixed = np.zeros(6)
    try:
        cmds0 = []
        for o in osc:
            start_cycle(o, 0.0)
            cmds0.append(o.command)
        if _state0 is not None:
            y[:] = _state0
            y_chunks[0] = y[None, :].copy()
        elif initial.on_orbit:
            y_req = y.copy()
            dv, dw, dx, dth = _orbit_correction(vehicle, elements, const, cmds0, y, model)
            _shift_state(y, dv, dw, dx, dth)
            if model != MODEL_AVERAGED and cmds0[0].omega > 0:
                # the correction holds the body fixed; a body that rocks strongly (+-8 deg in
                # pitch at 41 Hz) and feels its own motion (truth model) is off by a few percent
                # of that: one trial wingbeat measures the first-cycle means, and they are taken out
                trial = simulate(
                    vehicle, _Hold(cmds0), 1.05 * 2 * math.pi / cmds0[0].omega, settings=settings, _state0=y
                )
                if trial.status == "interrupted":
                    raise KeyboardInterrupt
                first = next((c for c in trial.cycles if c["side"] == RIGHT and "mean_state" in c), None)
                if first is not None and trial.status == "ok":
                    ms = first["mean_state"]
                    qm = ms[6:10] / np.linalg.norm(ms[6:10])
                    R = quat_to_matrix(y[6:10])
                    _shift_state(
                        y,
                        y_req[3:6] - ms[3:6],
                        y_req[10:13] - ms[10:13],
                        R.T @ (y_req[0:3] - ms[0:3]),
                        -_rotation_vector(y_req[6:10], qm),
                    )
            y_chunks[0] = y[None, :].copy()
        n_intervals = 0
        while t < duration - 1e-12:
            t_next = min(min(o.next_event for o in osc), duration)
            n = max(1, math.ceil((t_next - t) / h_nom - 1e-9))
            h = (t_next - t) / n
            wings = np.empty((2, 6))
            wings[0] = osc[0].interval_params()
            wings[1] = osc[1].interval_params()
            if model == MODEL_AVERAGED:
                fixed = np.zeros(6)
                for o in osc:
                    if o.cycle is not None:
                        fixed += cycle_average_closed(k, o.side, o.cycle)
            params_list.append(wings)
            fixed_list.append(fixed.copy())
            states = np.empty((n, N_STATE))
            means = np.zeros(19)
            rk4_interval(
                t,
                y,
                h,
                n,
                wings,
                model,
                elements.r,
                elements.weight,
                elements.chord,
                const,
                fixed,
                mass,
                gravity,
                inertia,
                states,
                means,
            )
            cum += means
            ts = t + h * np.arange(1, n + 1)
            ts[-1] = t_next
            t = t_next
            keep = slice(settings.record_every - 1, None, settings.record_every)
            sel_t, sel_y = ts[keep], states[keep]
            if sel_t.size == 0 or sel_t[-1] != t:
                sel_t = np.append(sel_t, t)
                sel_y = np.vstack([sel_y, states[-1:]])
            t_chunks.append(sel_t)
            y_chunks.append(sel_y)
            pidx_chunks.append(np.full(sel_t.size, len(params_list) - 1))
            # stop rules
            if not math.isfinite(y.sum()):
                status, reason = "diverged", f"non-finite state at t = {t:.4f} s"
                break
            # body x vs inertial X: R00 = 1 - 2 (q2^2 + q3^2)
            tilt = math.acos(max(-1.0, min(1.0, 1.0 - 2.0 * (y[8] * y[8] + y[9] * y[9]))))
            if tilt > max_tilt:
                status, reason = (
                    "diverged",
                    (f"body tilted {math.degrees(tilt):.1f} deg from vertical at t = {t:.4f} s"),
                )
                break
            if settings.ground_altitude is not None and y[0] < settings.ground_altitude:
                status, reason = "diverged", f"ground contact at t = {t:.4f} s (X = {y[0]:.4f} m)"
                break
            speed = math.sqrt(y[3] * y[3] + y[4] * y[4] + y[5] * y[5])
            if speed > settings.max_speed:
                status, reason = (
                    "diverged",
                    (f"speed {speed:.2f} m/s beyond {settings.max_speed} m/s at t = {t:.4f} s"),
                )
                break
            if t >= duration - 1e-12:
                break
            for o in osc:
                if o.next_event <= t and o.advance():
                    start_cycle(o, t)
            n_intervals += 1
            if progress is not None and n_intervals % 64 == 0:
                progress(t)
    except KeyboardInterrupt:
        status, reason = "interrupted", f"interrupted at t = {t:.4f} s"
    except FloatingPointError as exc:
        status, reason = "diverged", f"{exc} at t = {t:.4f} s"
    wall = time.perf_counter() - wall0
    if status == "ok":
        for rec in open_cycle.values():
            if rec["t_start"] + 2 * math.pi / max(rec["omega"], 1e-300) <= t + 1e-9:
                rec["complete"] = True
    ts = np.concatenate(t_chunks)
    ys = np.vstack(y_chunks)
    pidx = np.concatenate(pidx_chunks).astype(np.int64)
    if params_list:
        params = np.stack(params_list)
        fixed_arr = np.stack(fixed_list)
    else:
        params = np.stack([np.stack([o.interval_params() for o in osc])])
        fixed_arr = np.zeros((1, 6))
    wrench = np.zeros((ts.size, 6))
    _wrench_series(
        ts, ys, params, pidx, model, elements.r, elements.weight, elements.chord, const, fixed_arr, wrench
    )
    arg = params[pidx, :, 1] * (ts[:, None] - params[pidx, :, 3]) + params[pidx, :, 2]
    wing_phi = params[pidx, :, 0] * np.cos(arg) + params[pidx, :, 4]
    if progress is not None:
        progress(t)
    return FlightResult(
        t=ts,
        states=ys,
        wing_phi=wing_phi,
        wrench=wrench,
        cycles=cycles,
        status=status,
        reason=reason,
        simulated_time=t,
        wall_time=wall,
        settings=settings,
        extra={"compile_time_s": compile_time},
    )
