"""What the flight figures show, computed from a :class:`~flapcli.sim.FlightResult` (and its
mission): the analysis layer between the simulator and the figures, which plot these numbers
and compute nothing.

Everything here is SI except where a name says otherwise (``_deg``, ``_hz``). The attitude is
drawn as the heading and the two tilts of :func:`flapcli.dynamics.heading_tilt` (``attitude_deg``:
the heading psi about the vertical inertial X; the tilts about body y, fore/aft, and about body
z, sideways, whatever the heading). The inertial Z-Y-X Euler angles [roll, pitch, yaw] stay
beside them (``euler_deg``): their pitch and yaw are tilts about inertial axes, the body's only
at zero heading. Headings and Euler angles are unwrapped (a heading that turns through 180 deg
goes on to 270 deg instead of jumping to -90 deg) and put on the commanded angles' branch.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from .aero.models import AERO_MODELS
from .control.base import LEFT, RIGHT, WingCommand

#: The attitude panels (``attitude_deg``, :func:`flapcli.dynamics.heading_tilt`), mathtext.
ANGLE_NAMES = (
    r"heading $\psi$ (about inertial X)",
    r"fore/aft tilt $\theta_y$ (about body y)",
    r"sideways tilt $\theta_z$ (about body z)",
)
#: The inertial Z-Y-X Euler angles (``euler_deg``).
EULER_NAMES = ("roll (inertial Z-Y-X)", "pitch (inertial Z-Y-X)", "yaw (inertial Z-Y-X)")


def heading_tilt_deg(q: np.ndarray) -> np.ndarray:
    """:func:`flapcli.dynamics.heading_tilt` of quaternions (n, 4) in degrees, the heading
    unwrapped."""
    from .dynamics import heading_tilt  # (numba: not where figures are drawn)

    a = np.rad2deg(heading_tilt(q)).reshape(-1, 3)
    a[:, 0] = unwrap_deg(a[:, 0])
    return a


def _euler_deg_to_heading_tilt_deg(e_deg: np.ndarray) -> np.ndarray:
    from .dynamics import quat_from_euler

    e = np.deg2rad(np.asarray(e_deg, float))
    return heading_tilt_deg(quat_from_euler(e[:, 0], e[:, 1], e[:, 2]))


def unwrap_deg(a: np.ndarray) -> np.ndarray:
    """Angles (deg, along axis 0) without 360 deg jumps between samples."""
    a = np.asarray(a, float)
    if a.shape[0] == 0:
        return a.copy()
    return np.rad2deg(np.unwrap(np.deg2rad(a), axis=0))


def _same_branch(a: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """``a`` (unwrapped, deg) shifted by whole turns so that its first sample lies within
    180 deg of ``ref``'s first."""
    if a.shape[0] == 0 or ref.shape[0] == 0:
        return a
    k = np.round((ref[0] - a[0]) / 360.0)
    return a + 360.0 * k


@dataclass(frozen=True)
class ControlLimits:
    """The actuator limits a controller keeps to (the vehicle's ``limits``), in display units:
    frequency (Hz), |split cycle| (rad/s, ``delta_max_fraction`` x omega0), |bias| (deg)."""

    frequency_hz: tuple[float, float]
    delta_rad_s: float
    eta_deg: float

    @classmethod
    def of_vehicle(cls, vehicle) -> ControlLimits:
        from .aero.quasi_steady import hover_frequency

        w0 = hover_frequency(vehicle)
        lo, hi = vehicle.limits.omega_bounds(w0)
        return cls(
            (lo / (2 * math.pi), hi / (2 * math.pi)),
            vehicle.limits.delta_max_fraction * w0,
            math.degrees(vehicle.limits.eta_max),
        )


@dataclass
class WingSteps:
    """One wing's held commands: cycle ``i`` holds ``value[i]`` from ``edges[i]`` to
    ``edges[i + 1]`` (s)."""

    edges: np.ndarray
    frequency_hz: np.ndarray
    delta_rad_s: np.ndarray
    eta_deg: np.ndarray


@dataclass
class ControlSteps:
    """Held per-cycle commands of both wings, and on the right wing's cycles: the
    differential frequency ``f_R - f_L`` (Hz), the wing phase difference (rad of wingbeat phase,
    right minus left, from the wing clocks at the start of each right-wing cycle: what the
    wingbeat controller reads) and whether the wingbeat's inputs were at a limit."""

    right: WingSteps
    left: WingSteps
    differential_hz: np.ndarray
    phase_difference_rad: np.ndarray
    saturated: np.ndarray
    saturation_source: str


@dataclass
class CycleMeans:
    """Means over each complete right-wing cycle, at the middle of the cycle ``t_mid`` (s):
    position (m) and the commanded one there, inertial Z-Y-X Euler angles (deg, unwrapped),
    the commanded ones there (the commanded values are None in open loop), the attitude error
    (deg, the rotation vector from the commanded to the mean attitude, about body x, y, z),
    and the mean attitude's heading and tilts (deg, :func:`heading_tilt_deg`) with the
    commanded ones."""

    t_mid: np.ndarray
    position: np.ndarray
    position_cmd: np.ndarray | None
    euler_deg: np.ndarray
    euler_cmd_deg: np.ndarray | None
    attitude_error_deg: np.ndarray | None
    attitude_deg: np.ndarray | None = None
    attitude_cmd_deg: np.ndarray | None = None

    @property
    def position_error(self) -> np.ndarray | None:
        """Cycle-mean position minus the commanded position at the cycle's middle (m)."""
        return None if self.position_cmd is None else self.position - self.position_cmd


@dataclass
class Loads:
    """Aerodynamic loads in the body frame (x up, y toward the right wing, z fore/aft) over
    the first wingbeats: ``t`` (s), stroke angles ``phi`` (rad, right and left), ``wrench``
    (N, N m). ``dense``: evaluated at ``samples_per_cycle`` points per wingbeat along the
    recorded flight (the model flown, the body state interpolated between recorded samples);
    otherwise the recorded samples themselves (``recorded_per_cycle`` per wingbeat)."""

    t: np.ndarray
    phi: np.ndarray
    wrench: np.ndarray
    dense: bool
    samples_per_cycle: int
    recorded_per_cycle: float
    cycles: int


@dataclass
class FlightData:
    """Everything the flight figures draw (see the module docstring for units)."""

    name: str
    status: str
    reason: str
    warnings: list
    model: str
    closed_loop: bool
    t: np.ndarray
    position: np.ndarray
    position_cmd: np.ndarray | None
    euler_deg: np.ndarray
    euler_cmd_deg: np.ndarray | None
    waypoint_times: np.ndarray | None
    waypoints: np.ndarray | None
    cycle_means: CycleMeans
    controls: ControlSteps
    limits: ControlLimits | None
    loads: Loads
    mean_wrench_t: np.ndarray
    mean_wrench: np.ndarray
    weight_N: float | None
    #: flown minus commanded position (m), (n, 3), and its norm (m), (n,); None in open loop
    position_error: np.ndarray | None = None
    position_error_norm: np.ndarray | None = None
    #: samples of the flight behind ``t`` (``len(t)`` unless :meth:`decimated`)
    samples: int = 0
    #: heading about inertial X, tilt about body y (fore/aft) and about body z (sideways), deg,
    #: (n, 3) (:func:`heading_tilt_deg`), and the commanded ones (None in open loop)
    attitude_deg: np.ndarray | None = None
    attitude_cmd_deg: np.ndarray | None = None

    def decimated(self, buckets: int = 1500) -> FlightData:
        """The same data with the time histories reduced to their envelope over ``buckets``
        equal spans of samples (:func:`envelope`): at most ``2 buckets + 2`` points each, every
        extreme kept (the largest tracking error among them), the first and last sample exact.
        Per-wingbeat data (cycle means, commands, loads) are kept whole. What figures draw:
        a line of 30,000 points on 1,000 pixels is the same picture, drawn 10x slower."""
        if len(self.t) <= 2 * buckets + 2:
            return self
        idx = bucket_edges(len(self.t), buckets)

        def env(a):
            return None if a is None else envelope(a, idx)

        t = envelope_times(self.t, idx)
        return replace(
            self,
            t=t,
            position=env(self.position),
            position_cmd=env(self.position_cmd),
            euler_deg=env(self.euler_deg),
            euler_cmd_deg=env(self.euler_cmd_deg),
            attitude_deg=env(self.attitude_deg),
            attitude_cmd_deg=env(self.attitude_cmd_deg),
            position_error=env(self.position_error),
            position_error_norm=env(self.position_error_norm),
        )

    @property
    def title(self) -> str:
        """``name (status)``, with the reason of a flight that stopped early."""
        s = f"{self.name} ({self.status}"
        if self.reason:
            s += f": {self.reason}"
        return s + ")"


# --------------------------------------------------------------------------- decimation
def bucket_edges(n: int, buckets: int) -> np.ndarray:
    """Sample indices splitting ``n`` samples into ``buckets`` spans of (nearly) equal count:
    ``buckets + 1`` increasing edges from 0 to ``n``."""
    return np.unique(np.linspace(0, n, buckets + 1).astype(int))


def envelope_times(t: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """The times of :func:`envelope`'s points: the first sample, each span's first and last
    sample time, the last sample."""
    first, last = edges[:-1], edges[1:] - 1
    return np.concatenate([t[:1], np.stack([t[first], t[last]], 1).ravel(), t[-1:]])


def envelope(y: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """Min/max decimation of ``y`` (n,) or (n, k) along axis 0: per span between ``edges``, the
    span's two extremes in the order they occur (per column), framed by the exact first and
    last samples. Drawn against :func:`envelope_times`, a signal that oscillates many times per
    span keeps its band, its peaks and its end points."""
    y = np.asarray(y, float)
    flat = y.ndim == 1
    y2 = y[:, None] if flat else y
    width = int(np.max(np.diff(edges)))
    # the spans as rows of one width, padded with the span's own first sample (argmin and
    # argmax return the first occurrence, so a pad never displaces a real extreme)
    rows = edges[:-1, None] + np.arange(width)[None, :]
    rows = np.where(rows < edges[1:, None], rows, edges[:-1, None])
    block = y2[rows]  # (spans, width, k)
    i_lo = np.argmin(block, axis=1)[:, None, :]
    i_hi = np.argmax(block, axis=1)[:, None, :]
    first = np.take_along_axis(block, np.minimum(i_lo, i_hi), axis=1)[:, 0, :]
    second = np.take_along_axis(block, np.maximum(i_lo, i_hi), axis=1)[:, 0, :]
    pairs = np.stack([first, second], 1).reshape(-1, y2.shape[1])
    out = np.concatenate([y2[:1], pairs, y2[-1:]])
    return out[:, 0] if flat else out


# --------------------------------------------------------------------------- pieces
def _euler_histories(res) -> tuple[np.ndarray, np.ndarray | None]:
    e = unwrap_deg(np.rad2deg(res.euler))
    keys = ("roll_cmd_deg", "pitch_cmd_deg", "yaw_cmd_deg")
    if not all(k in res.commanded for k in keys):
        return e, None
    ec = unwrap_deg(np.stack([np.asarray(res.commanded[k], float) for k in keys], axis=1))
    return _same_branch(e, ec), ec


def _attitude_histories(res, euler_cmd: np.ndarray | None) -> tuple[np.ndarray, np.ndarray | None]:
    """Heading and tilts (deg) flown and commanded, the heading on the command's branch."""
    a = heading_tilt_deg(res.quaternion)
    if euler_cmd is None or not len(euler_cmd):
        return a, None
    ac = _euler_deg_to_heading_tilt_deg(euler_cmd)
    a[:, :1] = _same_branch(a[:, :1], ac[:, :1])
    return a, ac


def _cycle_means(
    res,
    euler_deg: np.ndarray,
    euler_cmd: np.ndarray | None,
    pos_cmd: np.ndarray | None,
    attitude_deg: np.ndarray,
    attitude_cmd: np.ndarray | None,
) -> CycleMeans:
    cyc = [c for c in res.wing_cycles(RIGHT) if c.mean_state is not None]
    t_mid = np.array([c.t_start + 0.5 * c.period for c in cyc])
    if not cyc:
        z = np.zeros((0, 3))
        zc = None if euler_cmd is None else z
        return CycleMeans(t_mid, z, None if pos_cmd is None else z, z, zc, zc, z, zc)
    ms = np.array([c.mean_state for c in cyc])
    q = ms[:, 6:10] / np.linalg.norm(ms[:, 6:10], axis=1)[:, None]
    from .dynamics import (  # (numba: not where figures are drawn)
        attitude_error,
        quat_from_euler,
        quat_to_euler,
    )

    e = unwrap_deg(np.rad2deg(quat_to_euler(q)))
    ref_inst = np.stack([np.interp(t_mid[:1], res.t, euler_deg[:, j]) for j in range(3)], axis=1)
    e = _same_branch(e, ref_inst)
    ec = err = None
    if euler_cmd is not None:
        ec = np.stack([np.interp(t_mid, res.t, euler_cmd[:, j]) for j in range(3)], axis=1)
        e = _same_branch(e, ec)
        err = np.array(
            [
                np.rad2deg(attitude_error(qi, quat_from_euler(*np.deg2rad(ci))))
                for qi, ci in zip(q, ec, strict=True)
            ]
        )
    pc = None
    if pos_cmd is not None:
        pc = np.stack([np.interp(t_mid, res.t, pos_cmd[:, j]) for j in range(3)], axis=1)
    a = heading_tilt_deg(q)
    a[:, :1] = _same_branch(a[:, :1], np.interp(t_mid[:1], res.t, attitude_deg[:, 0])[:, None])
    ac = None
    if attitude_cmd is not None:
        ac = np.stack([np.interp(t_mid, res.t, attitude_cmd[:, j]) for j in range(3)], axis=1)
        a[:, :1] = _same_branch(a[:, :1], ac[:, :1])
    return CycleMeans(t_mid, ms[:, 0:3], pc, e, ec, err, a, ac)


def _wing_steps(cycles: list, t_end: float) -> WingSteps:
    starts = np.array([c.t_start for c in cycles])
    ends = np.r_[starts[1:], min(cycles[-1].t_start + cycles[-1].period, t_end)] if cycles else starts
    edges = np.r_[starts, ends[-1:]] if cycles else np.zeros(1)
    return WingSteps(
        edges,
        np.array([c.omega / (2 * math.pi) for c in cycles]),
        np.array([c.delta for c in cycles]),
        np.array([math.degrees(c.eta) for c in cycles]),
    )


def _held(steps: WingSteps, values: np.ndarray, t: np.ndarray) -> np.ndarray:
    """The value held at times ``t`` (the cycle started at or before t)."""
    i = np.clip(np.searchsorted(steps.edges[:-1], t, side="right") - 1, 0, max(len(values) - 1, 0))
    return values[i]


def _phase(cycles: list, t: np.ndarray) -> np.ndarray:
    """Wing phase (rad) at times t from its clock: 2 pi (cycle index) + omega (t - t_start)."""
    starts = np.array([c.t_start for c in cycles])
    i = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(cycles) - 1)
    idx = np.array([cycles[k].index for k in i])
    om = np.array([cycles[k].omega for k in i])
    return 2 * math.pi * idx + om * (t - starts[i])


def _at_limit(steps: WingSteps, lim: ControlLimits, i: np.ndarray) -> np.ndarray:
    tol = 1e-9
    f, d, e = steps.frequency_hz[i], steps.delta_rad_s[i], steps.eta_deg[i]
    lo, hi = lim.frequency_hz
    return (
        (f <= lo * (1 + tol))
        | (f >= hi * (1 - tol))
        | (np.abs(d) >= lim.delta_rad_s * (1 - tol))
        | (np.abs(e) >= lim.eta_deg * (1 - tol))
    )


def _controls(res, limits: ControlLimits | None) -> ControlSteps:
    t_end = float(res.simulated_time)
    right = [c for c in res.cycles if c.side == RIGHT]
    left = [c for c in res.cycles if c.side == LEFT]
    R, L = _wing_steps(right, t_end), _wing_steps(left, t_end)
    if not right or not left:
        z = np.zeros(len(right))
        return ControlSteps(R, L, z, z, z.astype(bool), "none")
    ts = R.edges[:-1]
    diff = R.frequency_hz - _held(L, L.frequency_hz, ts)
    phase = _phase(right, ts) - _phase(left, ts)
    flags = [c.controller.get("saturated") for c in right]
    if all(f is not None for f in flags):
        sat, source = np.array([bool(f) for f in flags]), "controller"
    elif limits is not None:
        il = np.clip(np.searchsorted(L.edges[:-1], ts, side="right") - 1, 0, len(left) - 1)
        sat = _at_limit(R, limits, np.arange(len(right))) | _at_limit(L, limits, il)
        source = "limits"
    else:
        sat, source = np.zeros(len(right), bool), "none"
    return ControlSteps(R, L, diff, phase, sat, source)


def _interp_state(res, tau: float) -> np.ndarray:
    t, ys = res.t, res.states
    j = min(max(int(t.searchsorted(tau, side="right")) - 1, 0), len(t) - 2)  # clip, on an int
    h = t[j + 1] - t[j]
    a = 0.0 if h <= 0 else (tau - t[j]) / h
    y = (1 - a) * ys[j] + a * ys[j + 1]
    y[6:10] /= np.linalg.norm(y[6:10])
    return y


def _wing_schedule(cycles: list, side: int):
    """Per cycle of one wing: (segment bounds (4,), parameters (3, 6) or (1, 6))."""
    from .sim import WingOscillator

    out = []
    for c in cycles:
        o = WingOscillator(side)
        o.eta_last = c.offset
        o.start(c.t_start, WingCommand(c.omega, c.delta, c.eta))
        segs = []
        for s in range(3 if o.cycle is not None else 1):
            o.segment = s
            segs.append(o.interval_params().copy())
        out.append((np.asarray(o.bounds, float), np.array(segs)))
    return out


def _wing_params_at(schedule, starts: np.ndarray, tau: float) -> np.ndarray:
    k = min(max(int(starts.searchsorted(tau, side="right")) - 1, 0), len(schedule) - 1)
    bounds, segs = schedule[k]
    if len(segs) == 1:
        return segs[0]
    s = min(max(int(bounds.searchsorted(tau, side="right")) - 1, 0), 2)
    return segs[s]


def recompute_loads(res, vehicle, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Stroke angles (n, 2) and body-frame wrench (n, 6) at ``times`` along a recorded flight:
    each wing's forcing function rebuilt from its cycle records, the body state interpolated
    between the recorded samples, the loads of the model flown (truth or quasi-steady; the
    averaged model's loads are its held cycle averages, as recorded)."""
    from .dynamics import kernel_args, with_air, wrench_at

    kargs = with_air(
        kernel_args(vehicle, res.settings.model, res.settings.blade_elements), getattr(res, "air", None)
    )
    t_last = float(np.max(times)) if len(times) else 0.0
    # the cycles that began by the last time asked for (a close-up needs the first few)
    sched = {
        side: _wing_schedule([c for c in res.cycles if c.side == side and c.t_start <= t_last], side)
        for side in (RIGHT, LEFT)
    }
    starts = {side: np.array([b[0] for b, _ in sched[side]]) for side in (RIGHT, LEFT)}
    phi = np.zeros((len(times), 2))
    wr = np.zeros((len(times), 6))
    w = np.empty(6)
    fixed = np.zeros(6)
    for n, tau in enumerate(times):
        wings = np.stack([_wing_params_at(sched[s], starts[s], tau) for s in (RIGHT, LEFT)])
        y = _interp_state(res, float(tau))
        wrench_at(float(tau), y, wings, kargs, fixed, w)
        wr[n] = w
        arg = wings[:, 1] * (tau - wings[:, 3]) + wings[:, 2]
        phi[n] = wings[:, 0] * np.cos(arg) + wings[:, 4]
    return phi, wr


def _loads(res, vehicle, n_cycles: int, samples_per_cycle: int) -> Loads:
    right = [c for c in res.cycles if c.side == RIGHT]
    complete = [c for c in right if c.complete]
    n = min(n_cycles, len(complete)) or min(n_cycles, len(right))
    t_end = right[n].t_start if len(right) > n else float(res.t[-1])
    t_end = min(t_end, float(res.t[-1]))
    period = right[0].period if right and math.isfinite(right[0].period) else float(res.t[-1]) or 1.0
    recorded = float(np.sum(res.t <= period)) if len(res.t) else 0.0
    dense = (
        vehicle is not None
        and bool(right)
        and AERO_MODELS[res.settings.model].within_wingbeat
        and t_end > 0
        and len(res.t) > 1
    )
    if dense:
        times = np.linspace(0.0, t_end, max(2, int(samples_per_cycle * max(n, 1))) + 1)
        phi, wr = recompute_loads(res, vehicle, times)
        return Loads(times, phi, wr, True, samples_per_cycle, recorded, n)
    z = res.t <= t_end
    return Loads(res.t[z], res.wing_phi[z], res.wrench[z], False, int(recorded), recorded, n)


# --------------------------------------------------------------------------- the whole
def flight_data(res, mission=None, zoom_cycles: int = 3, samples_per_cycle: int = 240) -> FlightData:
    """The numbers of every flight figure, from a flight and (optionally) its mission, which
    gives the name, the waypoints, the vehicle's limits and, for the loads at a resolution that
    shows the waveform, the vehicle.

    Parameters
    ----------
    res : FlightResult
    mission : Mission, optional
    zoom_cycles : int
        Wingbeats of the loads' close-up (from the start).
    samples_per_cycle : int
        Points per wingbeat of the close-up.
    """
    vehicle = getattr(mission, "vehicle", None)
    keys = ("X_cmd", "Y_cmd", "Z_cmd")
    pos_cmd = (
        np.stack([np.asarray(res.commanded[k], float) for k in keys], 1) if keys[0] in res.commanded else None
    )
    euler, euler_cmd = _euler_histories(res)
    att, att_cmd = _attitude_histories(res, euler_cmd)
    limits = ControlLimits.of_vehicle(vehicle) if vehicle is not None else None
    wps = tuple(getattr(mission, "waypoints", ()) or ())
    means = [c for c in res.wing_cycles(RIGHT) if c.mean_wrench is not None]
    err = None if pos_cmd is None else res.position - pos_cmd
    return FlightData(
        name=str(getattr(mission, "name", "") or "flight"),
        status=res.status,
        reason=res.reason,
        warnings=list(res.warnings),
        model=res.settings.model,
        closed_loop=pos_cmd is not None,
        t=res.t,
        position=res.position,
        position_cmd=pos_cmd,
        euler_deg=euler,
        euler_cmd_deg=euler_cmd,
        waypoint_times=np.array([w.time for w in wps]) if wps else None,
        waypoints=np.array([w.position for w in wps], float) if wps else None,
        cycle_means=_cycle_means(res, euler, euler_cmd, pos_cmd, att, att_cmd),
        controls=_controls(res, limits),
        limits=limits,
        loads=_loads(res, vehicle, zoom_cycles, samples_per_cycle),
        mean_wrench_t=np.array([c.t_start + 0.5 * c.period for c in means]),
        mean_wrench=np.array([c.mean_wrench for c in means]) if means else np.zeros((0, 6)),
        weight_N=float(vehicle.weight) if vehicle is not None else None,
        position_error=err,
        position_error_norm=None if err is None else np.linalg.norm(err, axis=1),
        samples=len(res.t),
        attitude_deg=att,
        attitude_cmd_deg=att_cmd,
    )
