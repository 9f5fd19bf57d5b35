"""6-DOF rigid-body equations with flapping-wing loads, and the fixed-step RK4 kernel.

State vector (13,), one order everywhere (see :class:`StateIndex`):
``[X, Y, Z, u, v, w, q0, q1, q2, q3, p, q, r]``: inertial position (m; X up), body velocity
(m/s), attitude quaternion body -> inertial (scalar first), body rates (rad/s). Gravity acts
along -X. At hover the body and inertial frames coincide; "roll" about body x turns the heading.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .aero.kernels import (
    quasi_steady_wing_accumulate,
    truth_wing_accumulate,
    wing_constants,
    wing_kinematics,
)
from .aero.models import AERO_MODELS
from .aero.truth import BladeElements
from .aero.wind import wind_at
from .jit import njit
from .kinematics import segment_times, sigma, xi

MODEL_TRUTH = AERO_MODELS["truth"].code
MODEL_AVERAGED = AERO_MODELS["averaged"].code
N_STATE = 13


class KernelArgs(NamedTuple):
    """Everything the flight kernels need besides time, state and wing parameters (SI).

    model : int
        Kernel code of the aerodynamic model (:data:`flapcli.aero.models.AERO_MODELS`).
    r_nodes, weights, chords : ndarray (2, n)
        Blade elements of each wing (row 0 right, 1 left): span (m), quadrature weight (m),
        chord (m).
    const : ndarray (2, 9)
        Each wing's constants of the aerodynamic kernels (:data:`flapcli.aero.kernels.CONST_FIELDS`).
    mass, gravity : float
        kg, m/s^2.
    inertia : ndarray (3,)
        Principal moments of inertia (kg m^2).
    air : bool
        Whether the air moves (:func:`with_air`); then the loads see the body's velocity
        relative to the wind ``wind_at(t, wind, gusts, turbulence, turbulence_dt)``
        (:mod:`flapcli.environment`); still air otherwise.
    """

    model: int
    r_nodes: np.ndarray
    weights: np.ndarray
    chords: np.ndarray
    const: np.ndarray
    mass: float
    gravity: float
    inertia: np.ndarray
    air: bool = False
    wind: np.ndarray = np.zeros(3)
    gusts: np.ndarray = np.zeros((0, 6))
    turbulence: np.ndarray = np.zeros((0, 3))
    turbulence_dt: float = 0.0


_KERNEL_ARGS: dict = {}


def kernel_args(vehicle, model: str = "truth", blade_elements: int = 12) -> KernelArgs:
    """:class:`KernelArgs` of a vehicle flown with ``model`` and ``blade_elements`` per wing
    (built once per vehicle and setting: a controller's design flies dozens of short flights;
    the kernels only read them)."""
    key = (vehicle, model, int(blade_elements))
    args = _KERNEL_ARGS.get(key)
    if args is None:
        if len(_KERNEL_ARGS) > 256:
            _KERNEL_ARGS.clear()
        args = _KERNEL_ARGS[key] = _kernel_args(vehicle, model, int(blade_elements))
    return args


def with_air(args: KernelArgs, field) -> KernelArgs:
    """``args`` flown in the wind ``field`` (:class:`flapcli.environment.AirField`; None: still
    air, ``args`` as they are)."""
    if field is None:
        return args
    return args._replace(
        air=True,
        wind=np.ascontiguousarray(field.wind, dtype=np.float64),
        gusts=np.ascontiguousarray(field.gusts, dtype=np.float64).reshape(-1, 6),
        turbulence=np.ascontiguousarray(field.turbulence, dtype=np.float64).reshape(-1, 3),
        turbulence_dt=float(field.dt),
    )


def _kernel_args(vehicle, model: str, blade_elements: int) -> KernelArgs:
    els = [BladeElements.from_vehicle(vehicle, blade_elements, side) for side in (1, -1)]
    return KernelArgs(
        AERO_MODELS[model].code,
        np.ascontiguousarray(np.stack([el.r for el in els]), dtype=np.float64),
        np.ascontiguousarray(np.stack([el.weight for el in els]), dtype=np.float64),
        np.ascontiguousarray(np.stack([el.chord for el in els]), dtype=np.float64),
        wing_constants(vehicle),
        float(vehicle.mass),
        float(vehicle.gravity),
        vehicle.inertia_diag.astype(np.float64),
    )


class StateIndex:
    """Slices of the state vector."""

    position = slice(0, 3)
    velocity = slice(3, 6)
    quaternion = slice(6, 10)
    rates = slice(10, 13)


def initial_state(position, velocity_body, quaternion, rates) -> np.ndarray:
    y = np.zeros(N_STATE)
    y[StateIndex.position] = position
    y[StateIndex.velocity] = velocity_body
    y[StateIndex.quaternion] = np.asarray(quaternion) / np.linalg.norm(quaternion)
    y[StateIndex.rates] = rates
    return y


# --------------------------------------------------------------------------- attitude helpers
def quat_from_euler(roll, pitch, yaw) -> np.ndarray:
    """Quaternion (body -> inertial) of Z-Y-X Euler angles (rad): R = Rz(yaw) Ry(pitch) Rx(roll).
    Scalars give shape (4,), arrays of angles (...,) give (..., 4)."""
    cr, sr = np.cos(np.multiply(roll, 0.5)), np.sin(np.multiply(roll, 0.5))
    cp, sp = np.cos(np.multiply(pitch, 0.5)), np.sin(np.multiply(pitch, 0.5))
    cy, sy = np.cos(np.multiply(yaw, 0.5)), np.sin(np.multiply(yaw, 0.5))
    return np.stack(
        [
            cr * cp * cy + sr * sp * sy,
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
        ],
        -1,
    )


def quat_multiply(a, b) -> np.ndarray:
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


def attitude_error(q: np.ndarray, q_cmd: np.ndarray) -> np.ndarray:
    """Small rotation vector (rad, body axes of ``q_cmd``) taking the commanded attitude
    ``q_cmd`` to ``q``: twice the vector part of conj(q_cmd) q, on the short way round."""
    # the product of quat_multiply in Python floats (the same IEEE arithmetic; no np.r_ and
    # numpy scalars: this runs once per wingbeat of every closed-loop flight)
    a0, a1, a2, a3 = np.asarray(q_cmd, dtype=float).tolist()
    b0, b1, b2, b3 = np.asarray(q, dtype=float).tolist()
    a1, a2, a3 = -a1, -a2, -a3
    e0 = a0 * b0 - a1 * b1 - a2 * b2 - a3 * b3
    s = 2.0 if e0 >= 0 else -2.0
    return np.array(
        [
            s * (a0 * b1 + a1 * b0 + a2 * b3 - a3 * b2),
            s * (a0 * b2 - a1 * b3 + a2 * b0 + a3 * b1),
            s * (a0 * b3 + a1 * b2 - a2 * b1 + a3 * b0),
        ]
    )


def quat_to_matrix(q: np.ndarray) -> np.ndarray:
    """Rotation matrix body -> inertial, shape (..., 3, 3)."""
    q = np.asarray(q, dtype=float)
    q0, q1, q2, q3 = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    return np.stack(
        [
            np.stack([1 - 2 * (q2**2 + q3**2), 2 * (q1 * q2 - q0 * q3), 2 * (q1 * q3 + q0 * q2)], -1),
            np.stack([2 * (q1 * q2 + q0 * q3), 1 - 2 * (q1**2 + q3**2), 2 * (q2 * q3 - q0 * q1)], -1),
            np.stack([2 * (q1 * q3 - q0 * q2), 2 * (q2 * q3 + q0 * q1), 1 - 2 * (q1**2 + q2**2)], -1),
        ],
        -2,
    )


def rotation(q) -> np.ndarray:
    """Rotation matrix body -> inertial of one quaternion (fast scalar path)."""
    q0, q1, q2, q3 = float(q[0]), float(q[1]), float(q[2]), float(q[3])
    return np.array(
        [
            [1 - 2 * (q2 * q2 + q3 * q3), 2 * (q1 * q2 - q0 * q3), 2 * (q1 * q3 + q0 * q2)],
            [2 * (q1 * q2 + q0 * q3), 1 - 2 * (q1 * q1 + q3 * q3), 2 * (q2 * q3 - q0 * q1)],
            [2 * (q1 * q3 - q0 * q2), 2 * (q2 * q3 + q0 * q1), 1 - 2 * (q1 * q1 + q2 * q2)],
        ]
    )


def quat_to_euler(q: np.ndarray) -> np.ndarray:
    """Z-Y-X Euler angles (rad) [roll, pitch, yaw], shape (..., 3)."""
    q = np.asarray(q, dtype=float)
    q0, q1, q2, q3 = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    roll = np.arctan2(2 * (q0 * q1 + q2 * q3), 1 - 2 * (q1**2 + q2**2))
    pitch = np.arcsin(np.clip(2 * (q0 * q2 - q3 * q1), -1, 1))
    yaw = np.arctan2(2 * (q0 * q3 + q1 * q2), 1 - 2 * (q2**2 + q3**2))
    return np.stack([roll, pitch, yaw], -1)


def heading_tilt(q: np.ndarray) -> np.ndarray:
    """Heading and tilts (rad) [psi, theta_y, theta_z] of attitudes ``q`` (..., 4), whatever the
    heading: the attitude split as ``R = Rx(psi) T``, a turn ``psi`` about the vertical inertial X
    after a tilt ``T`` about an axis perpendicular to body x. ``(theta_y, theta_z)`` is T's
    rotation vector in body axes: theta_y about body y tilts body x fore/aft (the paper's pitch),
    theta_z about body z tilts it sideways. At zero heading and small tilts they are the Z-Y-X
    Euler angles roll, pitch, yaw; at other headings the Euler pitch and yaw are tilts about
    inertial axes instead (at heading 90 deg a rotation about body y is an Euler yaw).
    Undefined only for body x pointing straight down."""
    q = np.asarray(q, dtype=float)
    q0, q1, q2, q3 = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    c = np.hypot(q0, q1)  # the tilt's cosine of half its angle (>= 0: q and -q alike)
    safe = np.where(c > 0, c, 1.0)
    a0, a1 = np.where(c > 0, q0 / safe, 1.0), np.where(c > 0, q1 / safe, 0.0)
    psi = 2.0 * np.arctan2(a1, a0)
    psi = (psi + np.pi) % (2 * np.pi) - np.pi
    # T = conj(q_x(psi)) q = (c, 0, ty, tz)
    ty = a0 * q2 + a1 * q3
    tz = a0 * q3 - a1 * q2
    s = np.hypot(ty, tz)
    angle = 2.0 * np.arctan2(s, c)
    k = np.where(s > 1e-12, angle / np.where(s > 1e-12, s, 1.0), 2.0 / np.where(c > 0, c, 1.0))
    return np.stack([psi, k * ty, k * tz], -1)


# --------------------------------------------------------------------------- kernels
@njit(cache=True)
def wrench_at(t, y, wings, k, fixed_wrench, out):
    """Body-frame aerodynamic wrench (6,) of both wings at (t, y) into ``out``; ``k`` is a
    :class:`KernelArgs`. An ``out`` of 8 entries also receives, on the truth model, both wings'
    flapping power and power into the air (W; zero on the other models)."""
    for i in range(out.shape[0]):
        out[i] = 0.0
    if k.model == MODEL_AVERAGED:
        for i in range(6):
            out[i] = fixed_wrench[i]
        return
    wb = y[10:13]
    vb = y[3:6]
    if k.air:
        vb = air_relative_velocity(t, y, k)
    for j in range(2):
        side = 1 if j == 0 else -1
        phi, phidot = wing_kinematics(wings[j], t)
        if k.model == MODEL_TRUTH:
            truth_wing_accumulate(
                side,
                phi,
                phidot,
                wings[j, 5],
                vb,
                wb,
                k.r_nodes[j],
                k.weights[j],
                k.chords[j],
                k.const[j],
                out,
            )
        else:  # the simplified model has no velocity terms: the air's motion does not enter it
            quasi_steady_wing_accumulate(side, phi, phidot, wings[j, 5], k.const[j], out)


@njit(cache=True)
def air_relative_velocity(t, y, k):
    """The body's velocity relative to the air (3,), body frame: ``v_body - R^T w(t)``, the
    wind ``w`` (inertial) of :class:`KernelArgs` at time t (s), R of the attitude in ``y``."""
    w = np.empty(3)
    wind_at(t, k.wind, k.gusts, k.turbulence, k.turbulence_dt, w)
    q0, q1, q2, q3 = y[6], y[7], y[8], y[9]
    # R^T w, R body -> inertial (rows of R are the columns of R^T)
    w0, w1, w2 = w[0], w[1], w[2]
    wx = (1 - 2 * (q2 * q2 + q3 * q3)) * w0 + 2 * (q1 * q2 + q0 * q3) * w1 + 2 * (q1 * q3 - q0 * q2) * w2
    wy = 2 * (q1 * q2 - q0 * q3) * w0 + (1 - 2 * (q1 * q1 + q3 * q3)) * w1 + 2 * (q2 * q3 + q0 * q1) * w2
    wz = 2 * (q1 * q3 + q0 * q2) * w0 + 2 * (q2 * q3 - q0 * q1) * w1 + (1 - 2 * (q1 * q1 + q2 * q2)) * w2
    v = np.empty(3)
    v[0] = y[3] - wx
    v[1] = y[4] - wy
    v[2] = y[5] - wz
    return v


@njit(cache=True)
def rigid_body_rhs(y, wrench, mass, gravity, inertia, dy):
    """Derivative of the state under a body-frame wrench (N, N m)."""
    u, v, w = y[3], y[4], y[5]
    q0, q1, q2, q3 = y[6], y[7], y[8], y[9]
    p, q, r = y[10], y[11], y[12]
    R00 = 1 - 2 * (q2 * q2 + q3 * q3)
    R01 = 2 * (q1 * q2 - q0 * q3)
    R02 = 2 * (q1 * q3 + q0 * q2)
    R10 = 2 * (q1 * q2 + q0 * q3)
    R11 = 1 - 2 * (q1 * q1 + q3 * q3)
    R12 = 2 * (q2 * q3 - q0 * q1)
    R20 = 2 * (q1 * q3 - q0 * q2)
    R21 = 2 * (q2 * q3 + q0 * q1)
    R22 = 1 - 2 * (q1 * q1 + q2 * q2)
    dy[0] = R00 * u + R01 * v + R02 * w
    dy[1] = R10 * u + R11 * v + R12 * w
    dy[2] = R20 * u + R21 * v + R22 * w
    # gravity (-g along inertial X) in body axes: R^T [-g, 0, 0]
    gx, gy, gz = -gravity * R00, -gravity * R01, -gravity * R02
    dy[3] = wrench[0] / mass + gx - (q * w - r * v)
    dy[4] = wrench[1] / mass + gy - (r * u - p * w)
    dy[5] = wrench[2] / mass + gz - (p * v - q * u)
    dy[6] = 0.5 * (-q1 * p - q2 * q - q3 * r)
    dy[7] = 0.5 * (q0 * p + q2 * r - q3 * q)
    dy[8] = 0.5 * (q0 * q + q3 * p - q1 * r)
    dy[9] = 0.5 * (q0 * r + q1 * q - q2 * p)
    Ix, Iy, Iz = inertia[0], inertia[1], inertia[2]
    dy[10] = (wrench[3] - (Iz - Iy) * q * r) / Ix
    dy[11] = (wrench[4] - (Ix - Iz) * r * p) / Iy
    dy[12] = (wrench[5] - (Iy - Ix) * p * q) / Iz


@njit(cache=True)
def _rk4_step(t, y, h, wings, k, fixed_wrench, K, W, tmp, means):
    """One RK4 step of ``h`` from ``t``, ``y`` updated in place (quaternion renormalised);
    ``W[0]`` holds the wrench at (t, y) on return. ``means`` (13 + m,) accumulates the time
    integral of the state (13, trapezoid) and of the m entries of the stage outputs ``W``
    (4, m): the wrench, and the power when m = 8 (RK4 weights)."""
    c = (0.0, 0.5, 0.5, 1.0)  # stage times, and the weights of the previous stage's slope
    b = (1.0, 2.0, 2.0, 1.0)  # stage weights (over 6)
    for st in range(4):
        for j in range(13):
            tmp[j] = y[j] if st == 0 else y[j] + c[st] * h * K[st - 1, j]
        wrench_at(t + c[st] * h, tmp, wings, k, fixed_wrench, W[st])
        rigid_body_rhs(tmp, W[st], k.mass, k.gravity, k.inertia, K[st])
    for j in range(13):
        yn = y[j]
        for st in range(4):
            yn += h / 6.0 * b[st] * K[st, j]
        means[j] += 0.5 * h * (y[j] + yn)  # trapezoid: cycle means for feedback
        y[j] = yn
    for j in range(W.shape[1]):
        for st in range(4):
            means[13 + j] += h / 6.0 * b[st] * W[st, j]
    nq = math.sqrt(y[6] ** 2 + y[7] ** 2 + y[8] ** 2 + y[9] ** 2)
    for j in range(6, 10):
        y[j] /= nq


@njit(cache=True)
def rk4_interval(t0, y, h, n, wings, k, fixed_wrench, states, means):
    """Advance ``y`` in place by ``n`` RK4 steps of ``h`` from ``t0``; the wing parameters are
    fixed over the interval (no stroke event inside it). ``k`` is a :class:`KernelArgs`.

    ``states`` (n, 13) receives the state after each step; ``means`` (19,) accumulates the
    time integral of the state (13, trapezoid) and of the wrench (6, RK4 weights); a ``means``
    of 21 entries also that of the power (2, see :func:`wrench_at`).
    """
    K = np.empty((4, 13))  # stage derivatives
    W = np.empty((4, means.shape[0] - 13))  # stage wrenches (and power)
    tmp = np.empty(13)
    t = t0
    for i in range(n):
        _rk4_step(t, y, h, wings, k, fixed_wrench, K, W, tmp, means)
        for j in range(13):
            states[i, j] = y[j]
        t = t0 + (i + 1) * h
    return t


@njit(cache=True)
def _record_state(rec, counter, t, y, wings):
    """Fill the next row of ``rec`` (``counter[1]``) with the time, the state and the wing
    angles (the wrench columns follow, from the next RK4 stage); return the row's index."""
    r = counter[1]
    rec[r, 0] = t
    for j in range(13):
        rec[r, 1 + j] = y[j]
    for w in range(2):
        phi, _ = wing_kinematics(wings[w], t)
        rec[r, 14 + w] = phi
    counter[1] += 1
    return r


#: Why :func:`fly_events` returned (``EV_PAUSE``: its step budget ran out, mid-segment perhaps).
EV_DONE, EV_CYCLE, EV_FULL, EV_NONFINITE, EV_TILT, EV_GROUND, EV_SPEED, EV_PAUSE = 0, 1, 2, 3, 4, 5, 6, 7

# the kinematics' closed forms, compiled into the kernels (the same functions: one definition)
_segment_times = njit(inline="always")(segment_times)
_sigma = njit(inline="always")(sigma)
_xi = njit(inline="always")(xi)


@njit(cache=True)
def cycle_segments(t, omega, delta, offset, dA, params, bounds):
    """A wing's cycle started at ``t`` (s) with frequency ``omega`` and split cycle ``delta``
    (rad/s), bias ``offset`` (rad) and amplitude term ``dA``: its three segments' parameters
    ``params`` (3, 6) (``[A, Omega, phase0, t_start, offset, stroke_sign]``, :func:`fly_events`)
    and the four event times ``bounds`` (4,) (s). A stopped wing (``omega <= 0``) holds its
    stroke at ``offset``: one segment (the others zero) and no event (``bounds`` [t, inf, ...])."""
    if omega > 0:
        t1, t2, period = _segment_times(omega, delta)
        up = omega - delta
        dn = omega + _sigma(omega, delta)
        x = _xi(omega, delta)
        for s in range(3):
            params[s, 0] = 1.0
            params[s, 1] = dn
            params[s, 2] = x
            params[s, 3] = t
            params[s, 4] = offset
            params[s, 5] = 1.0
        params[0, 1] = up
        params[0, 2] = 0.0
        params[0, 5] = -1.0
        params[2, 0] = 1.0 + dA
        bounds[0] = t + 0.0
        bounds[1] = t + t1
        bounds[2] = t + t2
        bounds[3] = t + period
    else:
        for s in range(3):
            for j in range(6):
                params[s, j] = 0.0
        params[0, 0] = 1.0
        params[0, 3] = t
        params[0, 4] = offset
        params[0, 5] = -1.0
        bounds[0] = t
        for j in range(1, 4):
            bounds[j] = math.inf


#: the columns of ``cycles`` (2, CY_WIDTH), each wing's cycle bookkeeping in :func:`fly_events`:
#: the running integrals when its cycle started (21, ``cum``'s), that start's time (s), whether
#: the means of the cycle that ended are in (0/1), a start waiting for the kernel (0/1) and its
#: ``[t, omega, delta, offset, dA]`` (:func:`cycle_segments`), the means of the cycle that
#: ended (21: state, wrench, power; over [t0, t])
CY_CUM0, CY_T0, CY_HAVE_MEAN, CY_START, CY_CMD, CY_MEAN = 0, 21, 22, 23, 24, 29
CY_WIDTH = 50


@njit(cache=True)
def start_cycles(cycles, seg_params, bounds, seg):
    """Start each wing's cycle that waits in ``cycles`` (``CY_START``): its segments into
    ``seg_params[w]``, ``bounds[w]`` (:func:`cycle_segments`), its segment ``seg[w]`` back to 0."""
    for w in range(2):
        c = cycles[w]
        if c[CY_START] != 0.0:
            c[CY_START] = 0.0
            cycle_segments(
                c[CY_CMD],
                c[CY_CMD + 1],
                c[CY_CMD + 2],
                c[CY_CMD + 3],
                c[CY_CMD + 4],
                seg_params[w],
                bounds[w],
            )
            seg[w] = 0


@njit(cache=True)
def _close_cycle(c, cum, t):
    """A wing's cycle ends at ``t``: the means over it (when it lasted) into ``c`` (a row of
    ``cycles``), and the integrals and time its next cycle starts from."""
    t0 = c[CY_T0]
    n = cum.shape[0]
    if t > t0:
        d = t - t0
        for j in range(n):
            c[CY_MEAN + j] = (cum[j] - c[CY_CUM0 + j]) / d
        c[CY_HAVE_MEAN] = 1.0
    else:
        c[CY_HAVE_MEAN] = 0.0
    for j in range(n):
        c[CY_CUM0 + j] = cum[j]
    c[CY_T0] = t


@njit(cache=True)
def fly_events(
    t, y, duration, h_nom, seg_params, bounds, seg, fixed, k, limits, every, counter, rec, cum, pause, cycles
):
    """Integrate from ``t`` through the stroke events of both wings until one of them ends its
    cycle (it needs a command), the flight ends, a stop rule fires, or the record buffer fills.

    Between events, ``ceil(dt / h_nom)`` equal RK4 steps. Wing ``w`` flies segment ``seg[w]``
    of its cycle with the parameters ``seg_params[w, seg[w]]`` (``[A, Omega, phase0, t_start,
    offset, stroke_sign]``) until ``bounds[w, seg[w] + 1]`` (absolute times; a stopped wing has
    ``inf``); its cycle ends when ``seg[w]`` reaches 3. ``fixed`` (2, 6): each wing's held cycle
    average (averaged model). ``limits``: [largest tilt (rad), ground X (m, nan: none), largest
    speed (m/s)]. Every ``every``-th step (``counter[0]`` counts them across calls) the state
    is recorded in ``rec`` (rows: time, state (13), wing angles (2), wrench (6)); ``counter[1]``
    is the number of rows filled. ``cum`` (21,) accumulates the integrals of state, wrench and
    power (flapping, into the air; truth model only).

    ``pause`` (5,): ``[budget, i, n, h, pending]``. After ``budget`` steps (0: none) the call
    returns ``EV_PAUSE``, keeping in ``pause[1:]`` where it is in the segment (its step ``i``
    of ``n`` of size ``h``, and the recorded row waiting for its wrench), so that the next call
    goes on bit for bit as if it had not returned: a fine flight (4000 steps x 400 elements,
    seconds per segment) comes back to Python, which honours a stop request, several times a
    second.

    ``cycles`` (2, :data:`CY_WIDTH`): each wing's cycle bookkeeping (the ``CY_*`` columns). On
    entry the cycles waiting there start (:func:`start_cycles`); when a wing ends its cycle its
    means over it are left there, and the integrals its next cycle starts from.

    Returns
    -------
    t : float
        Time reached (s).
    code : int
        ``EV_*``: why it returned.
    """
    start_cycles(cycles, seg_params, bounds, seg)
    K = np.empty((4, 13))
    W = np.empty((4, cum.shape[0] - 13))
    tmp = np.empty(13)
    wings = np.empty((2, 6))
    fx = np.empty(6)
    cap = rec.shape[0]
    pending = -1  # row waiting for the wrench at its state (the next step's first stage)
    cos_tilt = math.cos(limits[0])
    budget = int(pause[0])
    taken = 0
    while True:
        t_next = min(bounds[0, seg[0] + 1], bounds[1, seg[1] + 1], duration)
        if pause[1] > 0:  # a segment the last call paused in: its steps, size and pending row
            i0, n, h, pending = int(pause[1]), int(pause[2]), pause[3], int(pause[4])
            pause[1] = 0.0
        else:
            i0 = 0
            n = max(1, int(math.floor((t_next - t) / h_nom + 0.5)))  # steps of h_nom on average
            if counter[1] + n // every + 2 > cap:
                return t, EV_FULL
            h = (t_next - t) / n
        for w in range(2):
            for j in range(6):
                wings[w, j] = seg_params[w, seg[w], j]
        for j in range(6):
            fx[j] = fixed[0, j] + fixed[1, j]
        for i in range(i0, n):
            if budget > 0 and taken >= budget:
                pause[1], pause[2], pause[3], pause[4] = i, n, h, pending
                return t, EV_PAUSE
            taken += 1
            _rk4_step(t, y, h, wings, k, fx, K, W, tmp, cum)
            if pending >= 0:
                for j in range(6):
                    rec[pending, 16 + j] = W[0, j]
                pending = -1
            t = t_next if i == n - 1 else t + h
            counter[0] += 1
            if counter[0] % every == 0:
                pending = _record_state(rec, counter, t, y, wings)
        # the wrench of the last recorded state, if no step followed it
        if pending >= 0:
            wrench_at(t, y, wings, k, fx, W[0])
            for j in range(6):
                rec[pending, 16 + j] = W[0, j]
            pending = -1
        # stop rules (the last state is recorded whenever the flight ends)
        s = 0.0
        for j in range(13):
            s += y[j]
        code = -1
        if not math.isfinite(s):
            code = EV_NONFINITE
        elif 1.0 - 2.0 * (y[8] * y[8] + y[9] * y[9]) < cos_tilt:  # body x against inertial X
            code = EV_TILT
        elif not math.isnan(limits[1]) and y[0] < limits[1]:
            code = EV_GROUND
        elif y[3] * y[3] + y[4] * y[4] + y[5] * y[5] > limits[2] * limits[2]:
            code = EV_SPEED
        elif t >= duration - 1e-12:
            code = EV_DONE
        if code >= 0:
            if counter[0] % every != 0:
                r = _record_state(rec, counter, t, y, wings)
                wrench_at(t, y, wings, k, fx, W[0])
                for j in range(6):
                    rec[r, 16 + j] = W[0, j]
            return t, code
        ended = False
        for w in range(2):
            if bounds[w, seg[w] + 1] <= t:
                seg[w] += 1
                if seg[w] >= 3:
                    ended = True
                    _close_cycle(cycles[w], cum, t)
        if ended:
            return t, EV_CYCLE
