"""Compiled kernels of the commanded flight (the controller asks for it five times a wingbeat).

Plain float arrays in, plain float arrays out (numba, no allocation in the hot paths):
minimum-jerk legs and the heading schedule of :class:`flapcli.control.reference.Trajectory`,
and the commanded attitude of :meth:`flapcli.control.wingbeat.WingbeatController.
_attitude_command`. Those methods call these kernels; they are the one implementation.
"""

from __future__ import annotations

import math

import numpy as np

from ..jit import njit


@njit(cache=True)
def min_jerk(tau):
    """s, ds/dtau, d2s/dtau2 of 10 t^3 - 15 t^4 + 6 t^5 on [0, 1] (held outside)."""
    if tau <= 0:
        return 0.0, 0.0, 0.0
    if tau >= 1:
        return 1.0, 0.0, 0.0
    s = tau**3 * (10 - 15 * tau + 6 * tau**2)
    ds = 30 * tau**2 * (1 - tau) ** 2
    dds = 60 * tau * (1 - tau) * (1 - 2 * tau)
    return s, ds, dds


@njit(cache=True)
def leg_index(t, times):
    """The leg t (s) lies on: the last waypoint index at or before t, clamped."""
    i = np.searchsorted(times, t, side="right") - 1
    return min(max(i, 0), times.shape[0] - 1)


@njit(cache=True)
def trajectory_state(t, times, points, out):
    """Commanded position (m), velocity (m/s), acceleration (m/s^2) at t (s) into ``out`` (3, 3)."""
    n = times.shape[0]
    i = leg_index(t, times)
    if i >= n - 1 or t < times[0]:
        j = min(i, n - 1) if t >= times[0] else 0
        for k in range(3):
            out[0, k] = points[j, k]
            out[1, k] = 0.0
            out[2, k] = 0.0
        return
    T = times[i + 1] - times[i]
    s, ds, dds = min_jerk((t - times[i]) / T)
    for k in range(3):
        d = points[i + 1, k] - points[i, k]
        out[0, k] = points[i, k] + s * d
        out[1, k] = ds / T * d
        out[2, k] = dds / T**2 * d


@njit(cache=True)
def trajectory_heading(t, times, headings, turn_fraction, max_rate, max_acc):
    """Commanded heading (rad), its rate (rad/s) and acceleration (rad/s^2) at t (s)."""
    n = times.shape[0]
    i = leg_index(t, times)
    if t < times[0]:
        return headings[0], 0.0, 0.0
    if i >= n - 1:
        return headings[n - 1], 0.0, 0.0
    h0, h1 = headings[i], headings[i + 1]
    d = h1 - h0
    leg = times[i + 1] - times[i]
    T = leg * turn_fraction
    T = max(T, 1.875 * abs(d) / max_rate, math.sqrt(5.77 * abs(d) / max_acc))
    T = min(leg, T)
    s, ds, dds = min_jerk((t - times[i]) / T)
    return h0 + s * d, ds / T * d, dds / T**2 * d


@njit(cache=True, inline="always")
def _rot(q0, q1, q2, q3, R):
    R[0, 0] = 1 - 2 * (q2 * q2 + q3 * q3)
    R[0, 1] = 2 * (q1 * q2 - q0 * q3)
    R[0, 2] = 2 * (q1 * q3 + q0 * q2)
    R[1, 0] = 2 * (q1 * q2 + q0 * q3)
    R[1, 1] = 1 - 2 * (q1 * q1 + q3 * q3)
    R[1, 2] = 2 * (q2 * q3 - q0 * q1)
    R[2, 0] = 2 * (q1 * q3 - q0 * q2)
    R[2, 1] = 2 * (q2 * q3 + q0 * q1)
    R[2, 2] = 1 - 2 * (q1 * q1 + q2 * q2)


@njit(cache=True, inline="always")
def _tilt(nx, ny, nz):
    """The rotation (quaternion) taking body x onto the unit vector n about an axis normal to both."""
    ay, az = -nz, ny
    s = math.hypot(ay, az)
    if s < 1e-15:
        return 1.0, 0.0, 0.0, 0.0
    ang = math.atan2(s, nx)
    k = math.sin(0.5 * ang) / s
    return math.cos(0.5 * ang), 0.0, k * ay, k * az


@njit(cache=True)
def attitude_command(
    t, times, points, headings, turn, mass, gravity, S, c, PN, inertia_x, with_phase, phase_limit, wind,
    force, out,
):  # fmt: skip
    """The commanded flight at t (s) on the design model, into ``out`` (19,): position (3),
    velocity (3), acceleration (3) (inertial), attitude quaternion (4), heading (rad), thrust
    increment (N), wing phase difference (rad), heading rate (rad/s), heading acceleration
    (rad/s^2), spare.

    ``turn`` = [turn_fraction, largest heading rate, largest heading acceleration]; ``S`` (6, 6)
    the design model's stability derivatives, ``c`` (6,) its phase loads, ``PN`` (6, 5) the
    wrench the five commands make; ``wind`` (3,) the steady wind (m/s, inertial) the design
    trims against; ``force`` (3,) a steady force (N, inertial) on the vehicle the lift must
    lean against besides (an estimated disturbance; zeros: none). The attitude points the lift
    along what the commanded acceleration needs, less that force, plus the design model's loads
    at the commanded velocity relative to the air and heading rate (three fixed-point passes:
    the loads in body axes depend on the tilt they ask for); the phase cancels the yaw moment
    of those loads.
    """
    pva = np.empty((3, 3))
    trajectory_state(t, times, points, pva)
    psi, psi_dot, psi_acc = trajectory_heading(t, times, headings, turn[0], turn[1], turn[2])
    m, g = mass, gravity
    qh0, qh1 = math.cos(0.5 * psi), math.sin(0.5 * psi)
    Rc = np.empty((3, 3))
    _rot(qh0, qh1, 0.0, 0.0, Rc)
    need = np.empty(3)
    for i in range(3):
        need[i] = m * (Rc[0, i] * pva[2, 0] + Rc[1, i] * pva[2, 1] + Rc[2, i] * pva[2, 2])
    need[0] += m * g
    for i in range(3):
        need[i] -= Rc[0, i] * force[0] + Rc[1, i] * force[1] + Rc[2, i] * force[2]
    h = need.copy()
    theta = 0.0
    va = np.empty(3)  # the commanded velocity relative to the air
    for i in range(3):
        va[i] = pva[1, i] - wind[i]
    moving = va[0] != 0.0 or va[1] != 0.0 or va[2] != 0.0 or psi_dot != 0.0 or psi_acc != 0.0
    if moving:
        v_h = np.empty(3)
        for i in range(3):
            v_h[i] = Rc[0, i] * va[0] + Rc[1, i] * va[1] + Rc[2, i] * va[2]
        x = np.zeros(6)
        x[3] = psi_dot
        Rt = np.eye(3)
        cmd = np.zeros(5)
        loads = np.empty(6)
        side = np.empty(6)
        for _ in range(3):
            for i in range(3):
                x[i] = Rt[0, i] * v_h[0] + Rt[1, i] * v_h[1] + Rt[2, i] * v_h[2]
            for r in range(6):
                acc = 0.0
                for j in range(6):
                    acc += S[r, j] * x[j]
                loads[r] = acc + c[r] * theta
            cmd[0] = math.sqrt(h[0] * h[0] + h[1] * h[1] + h[2] * h[2]) - m * g
            cmd[2] = inertia_x * psi_acc - loads[3]
            cmd[3] = -loads[4]
            for r in range(6):
                acc = 0.0
                for j in range(5):
                    acc += PN[r, j] * cmd[j]
                side[r] = acc
            if with_phase:
                th = -(loads[5] - c[5] * theta + side[5]) / c[5]
                theta = min(max(th, -phase_limit), phase_limit)
            f = np.empty(3)
            for r in range(3):
                acc = 0.0
                for j in range(6):
                    acc += S[r, j] * x[j]
                f[r] = acc + c[r] * theta
            f[1] += side[1]
            f[2] += side[2]
            for r in range(3):
                h[r] = need[r] - (Rt[r, 0] * f[0] + Rt[r, 1] * f[1] + Rt[r, 2] * f[2])
            nh = math.sqrt(h[0] * h[0] + h[1] * h[1] + h[2] * h[2])
            a0, a1, a2, a3 = _tilt(h[0] / nh, h[1] / nh, h[2] / nh)
            _rot(a0, a1, a2, a3, Rt)
    nh = math.sqrt(h[0] * h[0] + h[1] * h[1] + h[2] * h[2])
    b0, b1, b2, b3 = _tilt(h[0] / nh, h[1] / nh, h[2] / nh)
    # q_h (scalar qh0, x qh1) times the tilt
    out[9] = qh0 * b0 - qh1 * b1
    out[10] = qh0 * b1 + qh1 * b0
    out[11] = qh0 * b2 - qh1 * b3
    out[12] = qh0 * b3 + qh1 * b2
    for k in range(3):
        out[k] = pva[0, k]
        out[3 + k] = pva[1, k]
        out[6 + k] = pva[2, k]
    out[13] = psi
    out[14] = nh - m * g
    out[15] = theta
    out[16] = psi_dot
    out[17] = psi_acc
    out[18] = 0.0


@njit(cache=True)
def trajectory_states(ts, times, points, out):
    """:func:`trajectory_state` at many times: positions (n, 3) into ``out``."""
    pva = np.empty((3, 3))
    for i in range(ts.shape[0]):
        trajectory_state(ts[i], times, points, pva)
        for k in range(3):
            out[i, k] = pva[0, k]


@njit(cache=True)
def position_errors(rows, times, points, out):
    """The distance (m) of each recorded row's position from the commanded one at its time, into
    ``out`` (n,): rows (n, >= 4) of time (s) and inertial position (m) first (the numbers of
    ``norm(rows[:, 1:4] - positions(rows[:, 0]), axis=1)``: the squares summed in order)."""
    pva = np.empty((3, 3))
    for i in range(rows.shape[0]):
        trajectory_state(rows[i, 0], times, points, pva)
        d0, d1, d2 = rows[i, 1] - pva[0, 0], rows[i, 2] - pva[0, 1], rows[i, 3] - pva[0, 2]
        out[i] = math.sqrt((d0 * d0 + d1 * d1) + d2 * d2)


@njit(cache=True)
def attitude_commands(
    ts, times, points, headings, turn, mass, gravity, S, c, PN, inertia_x, with_phase, phase_limit, wind,
    forces, out,
):  # fmt: skip
    """:func:`attitude_command` at each time of ``ts`` (k,), rows of ``out`` (k, 19); ``forces``
    (k, 3) the force of each time."""
    for i in range(ts.shape[0]):
        attitude_command(
            ts[i],
            times,
            points,
            headings,
            turn,
            mass,
            gravity,
            S,
            c,
            PN,
            inertia_x,
            with_phase,
            phase_limit,
            wind,
            forces[i],
            out[i],
        )


@njit(cache=True, inline="always")
def _rotation_vector(a, b, out):
    """Small rotation vector (rad, body axes) taking the attitude ``b`` to ``a`` (quaternions
    scalar first): 2 x the vector part of conj(b) a, the short way round."""
    b0, b1, b2, b3 = b[0], -b[1], -b[2], -b[3]
    e0 = b0 * a[0] - b1 * a[1] - b2 * a[2] - b3 * a[3]
    e1 = b0 * a[1] + b1 * a[0] + b2 * a[3] - b3 * a[2]
    e2 = b0 * a[2] - b1 * a[3] + b2 * a[0] + b3 * a[1]
    e3 = b0 * a[3] + b1 * a[2] - b2 * a[1] + b3 * a[0]
    s = -2.0 if e0 < 0 else 2.0
    out[0], out[1], out[2] = s * e1, s * e2, s * e3


@njit(cache=True)
def attitude_rates(q0, q1, q2, h0, h1, w, wdot):
    """Body rates (rad/s) at the middle point and angular acceleration (rad/s^2) of the
    attitudes q0, q1, q2 at t - h0, t, t + h1, into ``w`` and ``wdot`` (3,) (central differences
    over about a wingbeat: means over the cycle)."""
    r0 = np.empty(3)
    r1 = np.empty(3)
    _rotation_vector(q1, q0, r0)
    _rotation_vector(q2, q1, r1)
    for k in range(3):
        a, b = r0[k] / h0, r1[k] / h1
        w[k] = (h1 * a + h0 * b) / (h0 + h1)
        wdot[k] = 2.0 * (b - a) / (h0 + h1)
