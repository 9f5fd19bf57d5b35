"""Aerodynamic power of the wings at hover (profile plus induced), power loading and the
Reynolds number (SI).

Hover power
-----------
``hover_power_W = profile_power_W + induced_power_W``: the drag of the wings moving through
the air (profile) plus the kinetic energy left in the wake that carries the weight (induced).
Power loading and specific power use that total.

Profile power
-------------
A blade element at span r (m) with chord c(r) moves at r |phidot| through still air; its drag
``(1/2) rho C_D(alpha) c (r phidot)^2 dr`` opposes that motion, so it costs
``(1/2) rho C_D c r^3 |phidot|^3 dr`` (W). Summed over the span, one wing costs

    P(t) = (1/2) rho C_D(alpha) I3 |phidot|^3,      I3 = integral c(r) r^3 dr   (m^5),

and lift, perpendicular to the relative wind, does no work. This is the power of the
simplified quasi-steady model (drag ``kD phidot^2`` at the centre of pressure ``ycp``, moving
at ``ycp |phidot|``, since ``kD ycp = rho C_D I3 / 2``). The quasi-steady force model has no
wake, so the flights' power (:func:`flight_power`) is profile power only.

Cycle averages in closed form. On each segment of the forcing function the stroke is
``phi = A cos(theta) + offset`` with the phase advancing at a constant rate ``Omega``, so
``integral |phidot|^3 dt = A^3 Omega^2 integral |sin theta|^3 dtheta``: 4/3 over the upstroke
(theta in [0, pi)) and 2/3 over each half of the downstroke. One wing, one cycle of frequency
omega, split-cycle parameter delta and second-half amplitude term dA (the bias offset does not
matter):

    <P> = omega/(2 pi) (rho/2) C_D I3 [ 4/3 (omega - delta)^2
                                        + 2/3 (omega + sigma)^2 (1 + (1 + dA)^3) ].

For the symmetric stroke of unit amplitude at omega, ``<|phidot|^3> = omega^3 4/(3 pi)`` and
both wings together cost ``P = rho C_D I3 omega^3 4/(3 pi)``.

Three independent routes are provided and tested equal: the closed form above; Gauss
quadrature in time of the instantaneous vector model (the aerodynamic torque about the wing's
flapping axis times the flapping rate, from :func:`flapcli.aero.quasi_steady.wing_wrench`);
and the blade-element truth model with the body at rest
(:func:`flapcli.aero.kernels.truth_wing_power_accumulate`).

Induced power
-------------
Actuator-disk momentum theory: the wings push a column of air down through the area they
sweep. Supporting a thrust T (the weight at hover) through a disk of area A induces a velocity
``v_i = sqrt(T / (2 rho A))`` at the disk (the far wake moves at 2 v_i), and the ideal power is
the rate of kinetic energy given to the wake, ``T v_i``. Real flapping wakes are not uniform
nor steady and cost more; the induced-power factor k (``aero.induced_power_factor``, 1.2 by
default, Ellington 1984 for hovering insects) multiplies the ideal:

    P_ind = k T sqrt(T / (2 rho A)),   T = m g,   A = Phi R^2,   Phi = 2 rad.

Each wing sweeps a sector of angle Phi and radius R; the unit-amplitude stroke
``phi = cos(theta)`` covers Phi = 2 rad, so both wings together sweep ``2 * (Phi / 2) R^2``.
Table 2: T = 0.8829 mN, A = 4.5e-4 m^2, ideal 0.790 mW, with k = 1.2 0.948 mW beside 4.810 mW
of profile power.

Reynolds number
---------------
Mean-chord Reynolds number at the centre of pressure, at hover:

    Re = U c_mean / nu,   U = ycp * mean|phidot| = ycp * 2 omega0 / pi,
    c_mean = area / R,    nu = mu / rho.

``mean|phidot|`` is the mean flapping speed of the symmetric unit-amplitude stroke (the wing
sweeps 4 rad per cycle): the usual insect-flight reference speed "twice the stroke amplitude
times the wingbeat frequency", taken at ``ycp = I3 / IA``, where the r^2-weighted load acts.
``mu`` is :attr:`flapcli.vehicle.Vehicle.air_viscosity`.

No I/O, no plotting.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from .aero.coefficients import drag_coefficient, lift_coefficient
from .aero.quasi_steady import QuasiSteadyConstants, wing_wrench
from .aero.truth import BladeElements
from .averaging import DEFAULT_TIMING, SIDES, OperatingPoint, Timing, hover_frequency
from .geometry import gauss_legendre, planform_moments
from .kinematics import StrokeCycle, cycle_from_bias
from .vehicle import Vehicle

#: Mean of |sin|^3 over a period: <|phidot|^3> = omega^3 * this, for a unit-amplitude stroke.
MEAN_ABS_SIN_CUBED = 4.0 / (3.0 * math.pi)
#: Mean of |sin| over a period: <|phidot|> = omega * this, for a unit-amplitude stroke.
MEAN_ABS_SIN = 2.0 / math.pi
#: The metrics this module adds to a design's row (sweeps, optimisation, derivatives).
POWER_METRICS = (
    "hover_power_W",
    "profile_power_W",
    "induced_power_W",
    "power_loading_N_per_W",
    "specific_power_W_per_kg",
    "reynolds_number",
)
#: Stroke angle Phi (rad) that the unit-amplitude stroke sweeps: the actuator disk of both
#: wings is A = Phi R^2.
STROKE_ANGLE_RAD = 2.0


# --------------------------------------------------------------------------- planform moments
def third_moment(vehicle: Vehicle, side: int = 1) -> float:
    """Third moment of the planform, I3 = integral c(r) r^3 dr (m^5), about the wing root
    (the right wing's, or the left's with ``side`` -1)."""
    w = vehicle.wing_of(side)
    return float(planform_moments(w.chord, w.taper_start, w.length)["I3"])


# --------------------------------------------------------------------------- closed form
def profile_power(vehicle: Vehicle, omega: float | None = None) -> float:
    """Cycle-averaged profile power (W) of both wings, symmetric stroke of unit amplitude.

    ``P = rho C_D(alpha) I3 omega^3 4 / (3 pi)``.

    Parameters
    ----------
    vehicle : Vehicle
    omega : float, optional
        Wingbeat frequency (rad/s); default the hover frequency omega0 = sqrt(m g / kL). At
        any other frequency the wings still cost this power, but lift no longer equals weight.
    """
    w = hover_frequency(vehicle) if omega is None else float(omega)
    if vehicle.wing_left is None:
        cd = float(drag_coefficient(vehicle.wing.alpha))
        return float(vehicle.air_density * cd * third_moment(vehicle) * w**3 * MEAN_ABS_SIN_CUBED)
    # two different wings: half of that expression each
    per = [float(drag_coefficient(vehicle.wing_of(s).alpha)) * third_moment(vehicle, s) for s in SIDES]
    return float(vehicle.air_density * 0.5 * sum(per) * w**3 * MEAN_ABS_SIN_CUBED)


def induced_power_closed(thrust, air_density, length, factor, length_left=None):
    """Induced power (W) of an actuator disk carrying ``thrust`` (N): ``k T sqrt(T / (2 rho A))``
    with ``A = Phi R^2`` (each wing a sector of angle Phi and radius R; ``length_left`` the left
    wing's span when it differs: ``A = Phi (R^2 + R_left^2) / 2``). Broadcasts over arrays; see
    the module docstring."""
    R = np.asarray(length, dtype=float)
    RL = R if length_left is None else np.asarray(length_left, dtype=float)
    area = STROKE_ANGLE_RAD * 0.5 * (R**2 + RL**2)
    t = np.asarray(thrust, dtype=float)
    return factor * t * np.sqrt(t / (2.0 * np.asarray(air_density, dtype=float) * area))


def induced_power(vehicle: Vehicle) -> float:
    """Induced power (W) at hover, momentum theory with the vehicle's induced-power factor:
    ``k m g sqrt(m g / (2 rho Phi R^2))`` (both wings' sectors for unequal wings)."""
    return float(
        induced_power_closed(
            vehicle.weight,
            vehicle.air_density,
            vehicle.wing_of(1).length,
            vehicle.aero.induced_power_factor,
            vehicle.wing_of(-1).length,
        )
    )


def hover_power(vehicle: Vehicle, omega: float | None = None) -> float:
    """Hover power (W): :func:`profile_power` at ``omega`` (default the hover frequency) plus
    :func:`induced_power` of carrying the weight."""
    return profile_power(vehicle, omega) + induced_power(vehicle)


def cycle_power_closed(vehicle: Vehicle, cycle: StrokeCycle, side: int = 1) -> float:
    """Profile power (W) of one wing (``side`` +1 right, -1 left) averaged over one cycle of
    the forcing function.

    Closed form, valid for any admissible cycle (split cycle ``delta``, bias ``offset`` and
    amplitude term ``dA``); see the module docstring. The root's position does not enter, so
    mirror-image wings cost the same.
    """
    w, d = cycle.omega, cycle.delta
    s = cycle.sigma
    A = 1.0 + cycle.dA
    alpha = vehicle.wing_of(side).alpha
    c = 0.5 * vehicle.air_density * float(drag_coefficient(alpha)) * third_moment(vehicle, side)
    return float(w / (2 * np.pi) * c * (4 / 3 * (w - d) ** 2 + 2 / 3 * (w + s) ** 2 * (1 + A**3)))


# --------------------------------------------------------------------------- quadrature
def instantaneous_power_quasi_steady(
    k: QuasiSteadyConstants, side: int, phi: np.ndarray, phidot: np.ndarray
) -> np.ndarray:
    """Instantaneous aerodynamic power (W) of one wing in the simplified vector model.

    The wing turns about the body x axis through its root at ``side * phidot`` (rad/s); the
    air takes ``-side * phidot * M_root_x``, with ``M_root`` the aerodynamic moment about the
    root (moment about the CG minus ``root x F``). This route never uses C_D or I3 directly.
    """
    phidot = np.asarray(phidot, dtype=float)
    wr = wing_wrench(k, side, phi, phidot)
    root = k.root_of(side)
    m_root_x = wr[..., 3] - (root[1] * wr[..., 2] - root[2] * wr[..., 1])
    return -side * phidot * m_root_x


def cycle_power_quadrature(
    vehicle: Vehicle, side: int, cycle: StrokeCycle, nodes_per_segment: int = 40
) -> float:
    """Profile power (W) of one wing over one cycle by Gauss-Legendre quadrature in time of
    :func:`instantaneous_power_quasi_steady` on each segment of the forcing function.

    The integrand is smooth inside each segment (|phidot|^3 with phidot of one sign), so the
    quadrature converges spectrally; 40 nodes per segment reach round-off.
    """
    k = QuasiSteadyConstants.from_vehicle(vehicle)
    x, wts = gauss_legendre(nodes_per_segment)
    bounds = cycle.segment_bounds()
    total = 0.0
    for a, b in zip(bounds[:-1], bounds[1:], strict=True):
        t = a + (b - a) * (x + 1) / 2
        p = instantaneous_power_quasi_steady(k, side, cycle.position(t), cycle.rate(t))
        total += (b - a) / 2 * float(wts @ p)
    return float(total / cycle.period)


# --------------------------------------------------------------------------- truth model
def segment_parameters(cycle: StrokeCycle) -> np.ndarray:
    """Kernel wing parameters ``[A, Omega, phase0, t_start, offset, stroke_sign]`` (3, 6) of
    the three segments of a cycle starting at t = 0 (as the flight loop's oscillators)."""
    up = cycle.omega - cycle.delta
    dn = cycle.omega + cycle.sigma
    return np.array(
        [
            [1.0, up, 0.0, 0.0, cycle.offset, -1.0],
            [1.0, dn, cycle.xi, 0.0, cycle.offset, 1.0],
            [1.0 + cycle.dA, dn, cycle.xi, 0.0, cycle.offset, 1.0],
        ]
    )


def cycle_power_truth(
    vehicle: Vehicle,
    side: int,
    cycle: StrokeCycle,
    n_elements: int = 12,
    nodes_per_segment: int = 40,
    v_body=(0.0, 0.0, 0.0),
    w_body=(0.0, 0.0, 0.0),
) -> tuple[float, float]:
    """Truth-model power (W) of one wing averaged over one cycle, body moving at a constant
    body velocity (m/s) and rate (rad/s); at rest by default.

    Returns
    -------
    (flapping, air) : tuple of float
        The power the wing's flapping spends against the air (what an actuator supplies) and
        the power that goes into the air; see
        :func:`flapcli.aero.kernels.truth_wing_power_accumulate`. Equal with the body at rest.

    Notes
    -----
    Gauss points on each straight piece of the planform integrate the still-air load exactly
    from 3 points per piece (the integrand c(r) r^3 is of degree 4), so at rest the blade
    elements add no error; the time quadrature is spectral inside each segment.
    """
    from .aero.kernels import constants_array, truth_wing_power_accumulate, wing_kinematics

    el = BladeElements.from_vehicle(vehicle, n_elements, side)
    const = constants_array(vehicle, side)
    vb = np.asarray(v_body, dtype=float)
    wb = np.asarray(w_body, dtype=float)
    params = segment_parameters(cycle)
    bounds = cycle.segment_bounds()
    x, wts = gauss_legendre(nodes_per_segment)
    acc = np.zeros(2)
    for seg in range(3):
        a, b = bounds[seg], bounds[seg + 1]
        wp = params[seg]
        for xi, wi in zip(x, wts, strict=True):
            t = a + (b - a) * (xi + 1) / 2
            phi, phidot = wing_kinematics(wp, t)
            out = np.zeros(2)
            truth_wing_power_accumulate(
                side, phi, phidot, wp[5], vb, wb, el.r, el.weight, el.chord, const, out
            )
            acc += (b - a) / 2 * wi * out
    acc /= cycle.period
    return float(acc[0]), float(acc[1])


# --------------------------------------------------------------------------- both wings
ROUTES = ("closed_form", "quadrature", "truth")


def wingbeat_power(
    vehicle: Vehicle,
    op: OperatingPoint | None = None,
    timing: Timing = DEFAULT_TIMING,
    route: str = "closed_form",
    **numerics,
) -> float:
    """Profile power (W) of both wings over one cycle at an operating point.

    Parameters
    ----------
    vehicle : Vehicle
    op : OperatingPoint, optional
        Per-wing commands (frequency, split cycle, bias now and before); default hover.
    timing : str
        Bias timing (``realizable`` | ``paper``): how (eta, eta_prev) become the cycle's
        offset and amplitude term. Only the amplitude term matters for power, and it is
        eta - eta_prev in both timings.
    route : str
        ``closed_form`` | ``quadrature`` (simplified instantaneous model) | ``truth`` (blade
        elements, body at rest).
    **numerics
        ``nodes_per_segment`` (both numerical routes), ``n_elements`` (truth).
    """
    if route not in ROUTES:
        raise ValueError(f"unknown power route {route!r} ({' | '.join(ROUTES)})")
    op = op or OperatingPoint.hover(hover_frequency(vehicle))
    total = 0.0
    for side in SIDES:
        omega, delta, eta, eta_prev = op.wing(side)
        cyc = cycle_from_bias(omega, delta, eta, eta_prev, timing)
        if route == "closed_form":
            total += cycle_power_closed(vehicle, cyc, side)
        elif route == "quadrature":
            total += cycle_power_quadrature(vehicle, side, cyc, **numerics)
        else:
            total += cycle_power_truth(vehicle, side, cyc, **numerics)[0]
    return total


# --------------------------------------------------------------------------- derived metrics
def reynolds_number(vehicle: Vehicle, omega: float | None = None) -> float:
    """Mean-chord Reynolds number at the centre of pressure (dimensionless).

    ``Re = ycp * (2 omega / pi) * (area / R) / (mu / rho)``, with omega the wingbeat
    frequency (rad/s; default the hover frequency). See the module docstring.
    """
    w = vehicle.wing
    m = planform_moments(w.chord, w.taper_start, w.length)
    omega = hover_frequency(vehicle) if omega is None else float(omega)
    ycp = float(m["I3"] / m["IA"])
    c_mean = float(m["area"]) / w.length
    return float(ycp * MEAN_ABS_SIN * omega * c_mean * vehicle.air_density / vehicle.air_viscosity)


@dataclass(frozen=True)
class HoverPower:
    """Power and flow regime of a vehicle at hover (SI).

    Attributes
    ----------
    hover_power_W : float
        Hover power (W): profile plus induced, closed forms.
    power_loading_N_per_W : float
        Weight / hover power (N/W).
    specific_power_W_per_kg : float
        Hover power / mass (W/kg).
    reynolds_number : float
        Mean-chord Reynolds number at the centre of pressure.
    omega0_rad_s : float
        Hover frequency (rad/s).
    third_moment_m5 : float
        I3 = integral c r^3 dr (m^5).
    mean_chord_m : float
        Area / span (m).
    reference_speed_m_s : float
        ycp * mean|phidot| (m/s), the Reynolds number's speed.
    kinematic_viscosity_m2_s : float
        mu / rho (m^2/s).
    hover_power_quadrature_W, hover_power_truth_W : float
        The profile power by quadrature of the instantaneous model and by the truth model at
        rest (nan unless asked for; the models have no induced power).
    profile_power_W : float
        Profile power of both wings (W), closed form.
    induced_power_W : float
        Induced power (W), momentum theory times the induced-power factor.
    """

    hover_power_W: float
    power_loading_N_per_W: float
    specific_power_W_per_kg: float
    reynolds_number: float
    omega0_rad_s: float
    third_moment_m5: float
    mean_chord_m: float
    reference_speed_m_s: float
    kinematic_viscosity_m2_s: float
    hover_power_quadrature_W: float = math.nan
    hover_power_truth_W: float = math.nan
    profile_power_W: float = math.nan
    induced_power_W: float = math.nan

    def to_dict(self) -> dict:
        return asdict(self)


def hover_power_report(vehicle: Vehicle, check: bool = False) -> HoverPower:
    """Hover power, power loading, specific power and Reynolds number of a vehicle.

    With ``check``, also the power by the two numerical routes (quadrature of the simplified
    model, truth model at rest), for reports that show the agreement.
    """
    w0 = hover_frequency(vehicle)
    p_profile = profile_power(vehicle, w0)
    p_induced = induced_power(vehicle)
    p = p_profile + p_induced
    w = vehicle.wing
    m = planform_moments(w.chord, w.taper_start, w.length)
    ycp = float(m["I3"] / m["IA"])
    extra = {}
    if check:
        extra = {
            "hover_power_quadrature_W": wingbeat_power(vehicle, route="quadrature"),
            "hover_power_truth_W": wingbeat_power(vehicle, route="truth"),
        }
    return HoverPower(
        hover_power_W=p,
        power_loading_N_per_W=vehicle.weight / p,
        specific_power_W_per_kg=p / vehicle.mass,
        reynolds_number=reynolds_number(vehicle, w0),
        omega0_rad_s=w0,
        third_moment_m5=float(m["I3"]),
        mean_chord_m=float(m["area"]) / w.length,
        reference_speed_m_s=ycp * MEAN_ABS_SIN * w0,
        kinematic_viscosity_m2_s=vehicle.air_viscosity / vehicle.air_density,
        profile_power_W=p_profile,
        induced_power_W=p_induced,
        **extra,
    )


# --------------------------------------------------------------------------- batches
def power_metrics_batch(
    chord,
    taper_start,
    length,
    alpha,
    mass,
    gravity,
    air_density,
    air_viscosity,
    left=None,
    induced_power_factor=1.2,
) -> dict[str, np.ndarray]:
    """:data:`POWER_METRICS` for arrays of designs at once (closed forms, broadcast).

    Parameters are SI arrays (or scalars): chord, taper start and span (m), hinge angle
    (rad), mass (kg), gravity (m/s^2), air density (kg/m^3), air viscosity (Pa s); ``left``
    the left wing's (chord, taper_start, length, alpha) when it differs (None: the mirror
    image); the induced-power factor (dimensionless). The Reynolds number is the right wing's.

    Returns
    -------
    dict of ndarray
        ``hover_power_W`` (profile plus induced), ``profile_power_W``, ``induced_power_W``,
        ``power_loading_N_per_W``, ``specific_power_W_per_kg``, ``reynolds_number``; each of
        the broadcast shape (at least 1-D).
    """
    arrs = [
        np.atleast_1d(np.asarray(a, dtype=float))
        for a in (alpha, mass, gravity, air_density, air_viscosity, induced_power_factor)
    ]
    m = planform_moments(chord, taper_start, length)
    alpha, mass, g, rho, mu, kf = np.broadcast_arrays(*arrs, m["IA"])[:6]
    IA, I3, area = (np.broadcast_to(m[k], alpha.shape) for k in ("IA", "I3", "area"))
    R = np.broadcast_to(np.asarray(length, dtype=float), alpha.shape)
    weight = mass * g
    kL = 0.5 * rho * lift_coefficient(alpha) * IA
    if left is None:
        w0 = np.sqrt(weight / kL)
        p_profile = rho * drag_coefficient(alpha) * I3 * w0**3 * MEAN_ABS_SIN_CUBED
        R_left = None
    else:  # each wing half the symmetric expression, both at omega0 of the mean kL
        ml = planform_moments(*left[:3])
        al = np.broadcast_to(np.asarray(left[3], dtype=float), alpha.shape)
        kL_l = 0.5 * rho * lift_coefficient(al) * np.broadcast_to(ml["IA"], alpha.shape)
        w0 = np.sqrt(2 * weight / (kL + kL_l))
        cd_i3 = drag_coefficient(alpha) * I3 + drag_coefficient(al) * np.broadcast_to(ml["I3"], alpha.shape)
        p_profile = rho * 0.5 * cd_i3 * w0**3 * MEAN_ABS_SIN_CUBED
        R_left = np.broadcast_to(np.asarray(left[2], dtype=float), alpha.shape)
    p_induced = induced_power_closed(weight, rho, R, kf, R_left)
    p = p_profile + p_induced
    re = (I3 / IA) * MEAN_ABS_SIN * w0 * (area / R) * rho / mu
    return {
        "hover_power_W": p,
        "profile_power_W": p_profile,
        "induced_power_W": p_induced,
        "power_loading_N_per_W": weight / p,
        "specific_power_W_per_kg": p / mass,
        "reynolds_number": re,
    }


def power_metrics(vehicles: list[Vehicle]) -> dict[str, np.ndarray]:
    """:func:`power_metrics_batch` of a list of vehicles (one entry per vehicle)."""
    cols = {
        "chord": [v.wing.chord for v in vehicles],
        "taper_start": [v.wing.taper_start for v in vehicles],
        "length": [v.wing.length for v in vehicles],
        "alpha": [v.wing.alpha for v in vehicles],
        "mass": [v.mass for v in vehicles],
        "gravity": [v.gravity for v in vehicles],
        "air_density": [v.air_density for v in vehicles],
        "air_viscosity": [v.air_viscosity for v in vehicles],
        "induced_power_factor": [v.aero.induced_power_factor for v in vehicles],
    }
    return power_metrics_batch(**{k: np.asarray(v, dtype=float) for k, v in cols.items()})


# --------------------------------------------------------------------------- flights
@dataclass(frozen=True)
class FlightPower:
    """Aerodynamic power of a flown flight (truth model), integrated over its wing cycles.

    Attributes
    ----------
    mean_power_W : float
        Mean flapping power (W): the work the wings' flapping does against the air over the
        flight, divided by the flight's duration (what an actuator supplies on average).
    energy_J : float
        That work (J).
    mean_air_power_W : float
        Mean power that goes into the air (W); it differs from ``mean_power_W`` by the mean
        aerodynamic power delivered to the body (climbing, accelerating).
    duration_s : float
        Time integrated (s).
    """

    mean_power_W: float
    energy_J: float
    mean_air_power_W: float
    duration_s: float

    def to_dict(self) -> dict:
        return asdict(self)


def _flight_power_nodes(cycles, t_end: float, nodes_per_segment: int):
    """Gauss nodes in time of every stroke segment of every recorded cycle, cut at ``t_end``:
    wing side, kernel segment parameters (as :func:`segment_parameters`, started at the
    cycle's start), node time and quadrature weight, one row per node, in cycle, segment and
    node order."""
    cyc = [c for c in cycles if c.omega > 0]
    x, wts = gauss_legendre(nodes_per_segment)
    if not cyc:
        return np.zeros(0), np.zeros((0, 6)), np.zeros(0), np.zeros(0)
    w = np.array([c.omega for c in cyc], dtype=float)
    d = np.array([c.delta for c in cyc], dtype=float)
    off = np.array([c.offset for c in cyc], dtype=float)
    dA = np.array([c.dA for c in cyc], dtype=float)
    t0 = np.array([c.t_start for c in cyc], dtype=float)
    side = np.array([c.side for c in cyc], dtype=float)
    n = w.size
    dn = w + d * w / (w - 2.0 * d)  # omega + sigma
    xi = -2.0 * np.pi * d / (w - 2.0 * d)
    # (cycle, segment, 6): [A, Omega, phase0, t_start, offset, stroke_sign]
    par = np.empty((n, 3, 6))
    par[:, 0] = np.stack([np.ones(n), w - d, np.zeros(n), t0, off, -np.ones(n)], axis=1)
    par[:, 1] = np.stack([np.ones(n), dn, xi, t0, off, np.ones(n)], axis=1)
    par[:, 2] = np.stack([1.0 + dA, dn, xi, t0, off, np.ones(n)], axis=1)
    bounds = np.stack(
        [np.zeros(n), np.pi / (w - d), np.pi * (3 * w - 2 * d) / (2 * w * (w - d)), 2 * np.pi / w], axis=1
    )
    bounds = t0[:, None] + bounds
    a = bounds[:, :3]
    b = np.minimum(bounds[:, 1:], t_end)
    keep = b > a  # (cycle, segment)
    half = (b - a) / 2
    tt = a[:, :, None] + half[:, :, None] * (x + 1)  # (cycle, segment, node)
    wq = half[:, :, None] * wts
    rows = np.broadcast_to(keep[:, :, None], tt.shape)
    par_n = np.broadcast_to(par[:, :, None, :], (*tt.shape, 6))
    side_n = np.broadcast_to(side[:, None, None], tt.shape)
    return side_n[rows], par_n[rows], tt[rows], wq[rows]


def flight_power(
    vehicle: Vehicle, result, n_elements: int | None = None, nodes_per_segment: int = 12
) -> FlightPower:
    """Truth-model aerodynamic power of a flight, after the fact.

    Each wing's recorded cycles (:attr:`flapcli.sim.FlightResult.cycles`) give its stroke
    exactly; on every segment of every cycle the power kernel is integrated by Gauss
    quadrature in time, with the body velocity and rates interpolated linearly between the
    recorded states. The body's motion changes the wings' airspeed by a few percent at most,
    so the interpolation error is far below the model's; a flight loop that accumulates
    :func:`flapcli.aero.kernels.truth_wing_power_accumulate` at its RK4 stages avoids it.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle flown.
    result : flapcli.sim.FlightResult
    n_elements : int, optional
        Blade elements per wing; default the flight's own setting.
    nodes_per_segment : int
        Gauss points in time per stroke segment.
    """
    from .aero.kernels import constants_array, integrate_power_nodes

    n_el = int(n_elements or result.settings.blade_elements)
    t_end = float(result.simulated_time)
    sides, params, tt, wq = _flight_power_nodes(result.cycles, t_end, nodes_per_segment)
    ts = np.asarray(result.t, dtype=float)
    ys = np.asarray(result.states, dtype=float)
    body = np.empty((tt.size, 6))
    for k, j in enumerate((3, 4, 5, 10, 11, 12)):  # body velocity and rates, linear in time
        body[:, k] = np.interp(tt, ts, ys[:, j])
    if vehicle.symmetric:
        el = BladeElements.from_vehicle(vehicle, n_el)
        acc = integrate_power_nodes(
            sides, params, tt, wq, body, el.r, el.weight, el.chord, constants_array(vehicle)
        )
    else:  # each wing with its own planform and constants
        acc = np.zeros(2)
        for side in SIDES:
            el = BladeElements.from_vehicle(vehicle, n_el, side)
            on = sides == side
            acc += integrate_power_nodes(
                sides[on],
                params[on],
                tt[on],
                wq[on],
                body[on],
                el.r,
                el.weight,
                el.chord,
                constants_array(vehicle, side),
            )
    T = t_end if t_end > 0 else math.nan
    return FlightPower(
        mean_power_W=float(acc[0] / T),
        energy_J=float(acc[0]),
        mean_air_power_W=float(acc[1] / T),
        duration_s=t_end,
    )
