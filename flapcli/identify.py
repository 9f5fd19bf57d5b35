"""What only a free flight reveals, for the controller design: the flown model's trim,
stability derivatives, wing-phase loads and control effectiveness on its periodic orbit (short
open-loop perturbation flights), and the trim refined in a closed-loop hover."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from .aero.models import AERO_MODELS
from .analysis import StabilityDerivatives
from .averaging import hover_frequency
from .control.health import DEFAULT_TOLERANCE
from .control.open_loop import OpenLoop
from .control.wingbeat import DesignModel, WingbeatController, hover_trim
from .dynamics import quat_to_matrix
from .errors import RunError, warn
from .sim import InitialConditions, SimulationSettings, simulate
from .vehicle import Vehicle


def _fly(vehicle, controller, duration, initial, settings, strict: bool = True):
    """simulate() with the vehicle's own numerics but not the mission's stop rules (its ground,
    its speed limit); an interrupt stops the identification instead of returning a partial
    flight to fit, and a flight that does not finish is a clear error, not a fit of garbage."""
    st = replace(settings, ground_altitude=None, max_speed=1e3, max_tilt_deg=180.0)
    res = simulate(vehicle, controller, duration, initial, st)
    if res.status == "interrupted":
        raise KeyboardInterrupt
    if strict and (res.status != "ok" or not res.wing_cycles(1)):
        raise RunError(
            f"an identification flight of the controller design failed ({res.status}"
            f"{': ' + res.reason if res.reason else ''}); the vehicle may be outside the model's range"
        )
    return res


TRIM_ROWS = (0, 2, 3, 4, 5)  # Fx, Fz, Mx, My, Mz: what the inputs hold (Fy only by the phase)


def orbit_residual(vehicle: Vehicle, u: np.ndarray, settings, stability=None, cycles: int = 3) -> np.ndarray:
    """What the periodic orbit at constant inputs ``u`` (6,) (increments about omega0:
    delta_R, delta_L, d_omega_R, d_omega_L, eta_R, eta_L) leaves unbalanced, as a body-frame
    wrench (6,): the mean aerodynamic load that the body's mean acceleration (inertial, the
    rocking's rectification included, from the velocities at the starts of the cycles, where
    the orbit has the same phase) and mean angular acceleration imply, less the weight and less
    the share of the body's own drift (``stability`` times its mean velocity and rates; an
    unstable vehicle moves during the ``cycles`` wingbeats flown)."""
    ctl, period = _trim_loop(vehicle, u)
    st = replace(settings, record_every=1)
    res = _fly(vehicle, ctl, (cycles + 0.3) * period, InitialConditions(), st)
    right = [c for c in res.cycles if c.side == 1]
    starts = [c.t_start for c in right][: cycles + 1]
    idx = [int(np.argmin(np.abs(res.t - ts))) for ts in starts]
    vi = res.velocity_inertial()
    dt = res.t[idx[-1]] - res.t[idx[0]]
    acc = (vi[idx[-1]] - vi[idx[0]]) / dt
    alpha = (res.states[idx[-1], 10:13] - res.states[idx[0], 10:13]) / dt
    ms = np.mean([c.mean_state for c in right[:cycles]], axis=0)
    Rm = quat_to_matrix(ms[6:10] / np.linalg.norm(ms[6:10]))
    load = np.r_[
        Rm.T @ (vehicle.mass * (acc + np.array([vehicle.gravity, 0.0, 0.0]))), vehicle.inertia_diag * alpha
    ]
    load[0] -= vehicle.weight
    if stability is not None:
        load -= stability.matrix @ np.r_[ms[3:6], ms[10:13]]
    return load


def orbit_trim(
    vehicle: Vehicle,
    u0: np.ndarray,
    P: np.ndarray,
    lower,
    upper,
    settings,
    stability=None,
    iterations: int = 3,
):
    """Trim inputs on the flown model's periodic orbit: Newton steps from ``u0`` (the
    closed-form trim) with the persistent effectiveness ``P`` until the orbit's unbalanced
    load (:func:`orbit_residual`) vanishes on the axes the inputs hold.

    Why: within each wingbeat the body rocks in pitch (the two wings' drag and lift moments
    add about y; +-0.2 deg for Table 2, +-7 to 10 deg on a 50 mg vehicle with 20 mm wings on a
    10 mm body), and the lift turning with it rectifies into a mean force the cycle averages
    do not contain (on that corner of the design box about 10 % of the weight less lift), plus,
    on the truth model, a mean pitching moment."""
    u = np.array(u0, float)
    rows = list(TRIM_ROWS)
    scale = np.maximum(np.abs(lower), np.abs(upper))
    Pinv = scale[:, None] * np.linalg.pinv(P[rows] * scale[None, :])
    for _ in range(iterations):
        r = orbit_residual(vehicle, u, settings, stability)
        u = np.clip(u - Pinv @ r[rows], lower, upper)
    return u


def _trim_loop(vehicle: Vehicle, u: np.ndarray) -> tuple[OpenLoop, float]:
    w0 = hover_frequency(vehicle)
    ctl = OpenLoop((w0 + u[2],), (w0 + u[3],), (u[0],), (u[1],), (u[4],), (u[5],))
    return ctl, 2 * math.pi / (w0 + u[2])


def _mean_phase(cycles: list, t_a: float, t_b: float) -> float:
    """Mean over [t_a, t_b] of the phase difference right minus left (rad of wingbeat phase),
    exact for phases that advance linearly within each wing's cycle."""
    starts = {1: [], -1: []}
    for c in cycles:
        starts[c.side].append((c.t_start, c.index, c.omega))

    def phase(side, t):
        ts, idx, om = max((x for x in starts[side] if x[0] <= t + 1e-15), key=lambda x: x[0])
        return 2 * math.pi * idx + om * (t - ts)

    cuts = sorted({t_a, t_b, *[x[0] for x in starts[-1] + starts[1] if t_a < x[0] < t_b]})
    total = 0.0
    for a, b in zip(cuts[:-1], cuts[1:], strict=True):
        m = 0.5 * (a + b)
        total += (b - a) * (phase(1, m) - phase(-1, m))
    return total / (t_b - t_a)


class _OrbitFlights:
    """Short open-loop flights from the orbit at the inputs ``u``, each with one thing changed,
    compared wingbeat by wingbeat with the unperturbed orbit (:func:`orbit_stability`,
    :func:`orbit_phase_loads`)."""

    def __init__(self, vehicle: Vehicle, u: np.ndarray, settings, cycles: int = 3):
        self.vehicle, self.u, self.settings, self.cycles = vehicle, np.asarray(u, float), settings, cycles
        self.w0 = hover_frequency(vehicle)
        self.duration = (cycles + 0.3) * 2 * math.pi / (self.w0 + self.u[2])
        self.base = self.fly()

    def fly(self, vel=(0.0, 0.0, 0.0), rates=(0.0, 0.0, 0.0), theta=0.0, du=None):
        """Per wingbeat: mean [velocity, rates] (n, 6), mean phase (n,), mean wrench (n, 6)."""
        x, w0 = self.u if du is None else self.u + du, self.w0
        left = (w0 + x[3],)
        if theta:  # the left wing held back by theta (its first cycle longer)
            left = (2 * math.pi * (w0 + x[3]) / (2 * math.pi + theta), w0 + x[3])
        ctl = OpenLoop((w0 + x[2],), left, (x[0],), (x[1],), (x[4],), (x[5],))
        res = _fly(
            self.vehicle, ctl, self.duration, InitialConditions(velocity=vel, rates=rates), self.settings
        )
        right = [c for c in res.cycles if c.side == 1]
        X, th, W = [], [], []
        for k in range(self.cycles):
            ms = right[k].mean_state
            X.append(np.r_[ms[3:6], ms[10:13]])
            th.append(_mean_phase(res.cycles, right[k].t_start, right[k + 1].t_start))
            W.append(right[k].mean_wrench)
        return np.array(X), np.array(th), np.array(W)

    def delta(self, **kw):
        X, th, W = self.fly(**kw)
        X0, th0, W0 = self.base
        return X - X0, th - th0, W - W0


def orbit_stability(vehicle: Vehicle, u: np.ndarray, settings=None, flights=None) -> StabilityDerivatives:
    """Stability derivatives of the free body on its periodic orbit (6x6, rows Fx..Mz, columns
    u, v, w, p, q, r), identified by flying: from the orbit at the inputs ``u`` (increments
    about omega0), twelve flights of three wingbeats start with one body velocity (+-2 mm/s)
    or rate (+-0.05 rad/s) changed, and the cycle-mean wrench of every wingbeat is regressed
    (least squares) on the cycle-mean velocities and rates, relative to the unperturbed orbit.

    Why not the steady derivatives (:func:`flapcli.analysis.stability_derivatives`, the body
    moving at constant velocity without rocking): the body rocks at the wingbeat (+-0.2 deg in
    pitch for Table 2, +-8 deg for a 50 mg vehicle with 20 mm wings on a 10 mm body), and a
    velocity or a rate changes that rocking, which speed-squared lift rectifies. Table 2:
    dMz/dv = +2.1e-7 N m/(m/s) on the orbit against -2.2e-8 steady (a side velocity makes the
    wings' drag unequal, the body rolls at the wingbeat and that rectifies into yaw, as a wing
    phase difference does), dFy/dr -1.7e-7 against -8.1e-8, dMy/dw +4.4e-8 against +5.8e-8. At
    39-41 Hz (the light long-winged corner of the design box) dMy/dw changes sign or grows
    30-fold, and the steady derivatives call an open-loop hover stable that diverges in pitch
    at about 6 1/s. Linear: the same to 4 digits for perturbations 4x smaller or larger."""
    fl = flights or _OrbitFlights(vehicle, u, settings or SimulationSettings())
    dX, dW = [], []
    for j in range(6):
        for sign in (1.0, -1.0):
            e = np.zeros(6)
            e[j] = sign * (2e-3 if j < 3 else 0.05)
            X, _, W = fl.delta(vel=tuple(e[:3]), rates=tuple(e[3:]))
            dX.append(X)
            dW.append(W)
    St, *_ = np.linalg.lstsq(np.vstack(dX), np.vstack(dW), rcond=None)
    return StabilityDerivatives(St.T)


def orbit_phase_loads(
    vehicle: Vehicle, u: np.ndarray, stability: StabilityDerivatives, settings=None, theta=0.05, flights=None
) -> np.ndarray:
    """d(cycle-mean wrench)/d(theta) (6,) (N or N m per rad): the persistent loads of a phase
    difference ``theta`` (right wing ahead of the left, rad of wingbeat phase) between wings
    at the inputs ``u``.

    Out of phase, the wings' drag no longer cancels: the body rolls (about x) at the
    wingbeat, and with the flapping this rectifies into mean loads the cycle averages do not
    contain. Measured with the body free: the left wing held back by +-``theta`` (its first
    cycle longer), the wingbeats after the first, less the stability derivatives' share of
    the body motion, central difference. Table 2, truth model: dFy/dtheta = +5.5e-6 N/rad,
    dMz/dtheta = +8.7e-7 N m/rad, dMx/dtheta = -1.6e-8 N m/rad; the differential frequency's
    direct effect dMz/d(omega_R - omega_L) is -1.4e-8 N m s/rad, so after two wingbeats the
    phase, not the frequency, is the yaw actuator, and of the opposite sign. They scale as
    1/Ixx (the roll rocking), so they depend on the inertia model."""
    fl = flights or _OrbitFlights(vehicle, u, settings or SimulationSettings())
    out = []
    for sign in (1.0, -1.0):
        X, th, W = fl.delta(theta=sign * theta)
        loads = (W - X @ stability.matrix.T)[1:]
        out.append((loads.sum(axis=0), th[1:].sum()))
    return (out[0][0] - out[1][0]) / (out[0][1] - out[1][1])


def orbit_effectiveness(
    vehicle: Vehicle,
    u: np.ndarray,
    stability: StabilityDerivatives,
    P: np.ndarray,
    phase=None,
    settings=None,
    flights=None,
) -> np.ndarray:
    """Persistent control effectiveness of the free body on its orbit (6x6; rows Fx..Mz,
    columns delta_R, delta_L, d_omega_R, d_omega_L, eta_R, eta_L), identified by flying: the
    inputs stepped in symmetric and antisymmetric pairs (split cycle +-0.5 % of omega0,
    frequency +-0.2 %, bias +-0.2 deg), each from the orbit of its own inputs, the cycle-mean
    wrench less the stability derivatives' share of the body motion (and the phase loads'),
    central differences. The differential frequency keeps the closed form of ``P``: it
    desynchronises the wings, and over a few wingbeats its measured mean is dominated by
    when each wing's cycle is sampled, not by its persistent effect.

    Why: the rocking also changes with the inputs. For Table 2 the effectiveness matches the
    closed forms within 1 % on the axes the inputs are for (plus a fore/aft force of the bias,
    -1.2e-6 N/rad per wing); on the light long-winged corner of the design box the
    differential split cycle keeps a quarter of its closed-form rolling moment and the bias
    makes a fore/aft force and a loss of lift."""
    fl = flights or _OrbitFlights(vehicle, u, settings or SimulationSettings())
    c = np.zeros(6) if phase is None else np.asarray(phase, float)
    B = np.array(P, float)
    for j, h in ((0, 0.005 * fl.w0), (2, 0.002 * fl.w0), (4, math.radians(0.2))):
        for anti in (False, True) if j != 2 else (False,):
            d = np.zeros(6)
            d[j], d[j + 1] = h, (-h if anti else h)
            cols = []
            for sign in (1.0, -1.0):
                X, th, W = fl.delta(du=sign * d)
                cols.append((W - X @ stability.matrix.T - np.outer(th, c)).mean(axis=0))
            col = (cols[0] - cols[1]) / (2 * h)  # col_R + col_L (sym) or col_R - col_L (anti)
            other = (B[:, j] - B[:, j + 1]) if not anti else (B[:, j] + B[:, j + 1])
            if anti:
                B[:, j], B[:, j + 1] = 0.5 * (other + col), 0.5 * (other - col)
            else:
                B[:, j], B[:, j + 1] = 0.5 * (col + other), 0.5 * (col - other)
    return B


def closed_loop_trim(controller, settings=None, time_scales: float = 4.0) -> np.ndarray | None:
    """The trim refined in a closed-loop hover: ``controller``'s hover twin (position
    integrals as fast as the position loop) flies ``time_scales`` position time scales from
    the orbit, and the mean of the feedback's input increments over the last 40 % is added to
    its trim. None if that flight did not finish or asks for more than half an input's range.

    Why: the open-loop trim flights (:func:`orbit_trim`) are three wingbeats long, and on a
    vehicle that rocks strongly (+-8 deg in pitch at 41 Hz) the rocking has not settled on its
    periodic orbit by then (pitch damping of about 0.5 per wingbeat): the closed-loop hover
    there needs 0.8 % less lift than they say, which climbed the vehicle 4.5 mm. For Table 2
    the correction is 0.01 rad/s of frequency."""
    st = settings or SimulationSettings()
    twin = controller.hover_twin()
    twin.record = []
    res = _fly(
        twin.vehicle, twin, time_scales * twin.position_time_scale, InitialConditions(), st, strict=False
    )
    if res.status != "ok" or not twin.record:
        return None
    t = np.array([r[0] for r in twin.record])
    du = np.array([r[1] for r in twin.record])
    du = du[t >= 0.6 * t[-1]].mean(axis=0)
    room = 0.5 * (twin.upper - twin.lower)
    if np.any(np.abs(du) > 0.5 * room):
        return None
    return np.clip(twin.u_trim + du, twin.lower, twin.upper)


def wings_slip(u: np.ndarray, omega0: float) -> bool:
    """Whether the trim ``u`` flaps the wings at different frequencies (an asymmetric vehicle
    whose left and right wings lift differently can hold the moment about body z no other way):
    then the wings slip in phase and the hover has no periodic orbit."""
    return abs(float(u[2]) - float(u[3])) > 1e-9 * omega0


def aero_model(vehicle: Vehicle, settings=None, trim=None) -> DesignModel:
    """What the controller design needs of the aerodynamic model ``settings.model``.

    Truth model: the stability derivatives and the wing-phase loads of the free body on its
    periodic orbit (:func:`orbit_stability`, :func:`orbit_phase_loads`) and, with ``trim`` =
    (u0, P, lower, upper) (the closed-form trim, the persistent effectiveness and the input
    bounds), the trim on that orbit (:func:`orbit_trim`). The quasi-steady model has no
    stability derivatives and no phase loads (its loads do not depend on body motion, and each
    wing's cycle mean does not depend on when the other flaps) but a periodic orbit, so a
    trim of its own; the averaged model has neither orbit nor any of these."""
    st = settings or SimulationSettings()
    flown = AERO_MODELS[st.model]
    if not flown.within_wingbeat:  # cycle averages held: no orbit
        return DesignModel(st.model)
    if not flown.body_motion_loads:  # no stability derivatives, no phase loads
        if trim is None or wings_slip(trim[0], hover_frequency(vehicle)):
            return DesignModel(st.model, trim=None if trim is None else np.asarray(trim[0], float))
        return DesignModel(st.model, trim=orbit_trim(vehicle, *trim, settings=st))
    u = hover_trim(vehicle).u if trim is None else np.asarray(trim[0], float)
    # the body's own drift during the trim flights is taken out with S; wings that slip in
    # phase have no periodic orbit to trim on (three wingbeats see a third of a radian of the
    # slip's phase loads, and the Newton steps chase them: the closed-form trim is kept)
    if trim is not None and not wings_slip(u, hover_frequency(vehicle)):
        u = orbit_trim(vehicle, *trim, settings=st, stability=orbit_stability(vehicle, u, st))
    # identified about equal wing frequencies (their mean when the trim has them differ): an
    # orbit whose wings slip has no wingbeat-by-wingbeat baseline to compare with
    ui = np.array(u, float)
    if wings_slip(u, hover_frequency(vehicle)):
        ui[2] = ui[3] = 0.5 * (u[2] + u[3])
    fl = _OrbitFlights(vehicle, ui, st)
    stab = orbit_stability(vehicle, ui, flights=fl)
    pw = orbit_phase_loads(vehicle, ui, stab, flights=fl)
    P = hover_trim(vehicle).P if trim is None else trim[1]
    B = orbit_effectiveness(vehicle, ui, stab, P, pw, flights=fl)
    return DesignModel("truth", stab.matrix, pw, trim=None if trim is None else u, effectiveness=B)


def _simplified_design_warnings(ctl: WingbeatController, choice: str) -> None:
    """Say so when a design on the simplified model may not hold on the flown model: when the
    simplified model itself rocks the vehicle within a wingbeat beyond the rocking tolerance
    (then the flow's angle to the wings swings with the rocking, the loads of which the
    simplified model has not: on the rocking corner of the design box, 15 deg peak to peak, the
    design's loop is stable on the identified flown model but the flight diverges within 2.2 s
    unless the design is given the yaw damping of the wings' lift), and when its loop as
    implemented is unstable on the flown model identified on its orbit."""
    tol = (ctl.tolerance or {}).get("rocking") or DEFAULT_TOLERANCE["rocking"]
    rock = float(ctl.design_model.rocking)
    if rock > tol:
        warn(
            f"controller.design_model {choice}: the simplified model rocks this vehicle "
            f"{math.degrees(rock):.3g} deg peak to peak within a wingbeat (beyond the "
            f"{math.degrees(tol):.3g} deg of controller.tolerance.rocking), and the loads of the flow's "
            "angle that rocking brings are not in it: the loop designed on it may not hold on the flown "
            "model (design_model: flown identifies them)"
        )
    if ctl.closed_loop_radius >= 1.0:
        warn(
            f"controller.design_model {choice}: the loop designed on the simplified model is unstable on "
            f"the flown model identified on its orbit (spectral radius {ctl.closed_loop_radius:.4g} per "
            "wingbeat); design_model: flown designs on the flown model"
        )


def design_wingbeat(spec, mission):
    """The wingbeat controller of a mission, designed on ``spec.design_model``: ``flown``
    (default) uses the flown model's stability derivatives, phase loads and effectiveness
    identified by flying it on its periodic orbit, and the trim on that orbit refined in a short
    closed-loop hover; ``quasi_steady`` and ``averaged`` the simplified model alone (no stability
    derivatives; the wing-phase loads the same model makes on a free body,
    :func:`flapcli.rocking.phase_loads`, when the flown model's loads depend on body motion at
    all: flying the simplified model itself, whose loads do not, it has none), while the flown
    model is still identified to report the spectral radius of the loop as it flies."""
    choice = spec.design_model
    hp = hover_trim(mission.vehicle)
    trim = (hp.u, hp.P, hp.lower, hp.upper) if choice == "flown" else None
    flown = aero_model(mission.vehicle, mission.settings, trim=trim)
    if choice == "flown":
        design = flown
    else:
        moving = AERO_MODELS[mission.settings.model].body_motion_loads
        design = DesignModel.simplified(choice, mission.vehicle if moving else None)
    ctl = WingbeatController.from_spec(spec, mission, design_model=design, plant=flown)
    if choice != "flown":
        _simplified_design_warnings(ctl, choice)
    slip = wings_slip(hp.u, hp.omega0)
    if trim is not None and AERO_MODELS[mission.settings.model].within_wingbeat and not slip:
        u = closed_loop_trim(ctl, mission.settings)
        if u is not None:
            flown = replace(flown, trim=u)
            ctl = WingbeatController.from_spec(spec, mission, design_model=flown, plant=flown)
    return ctl
