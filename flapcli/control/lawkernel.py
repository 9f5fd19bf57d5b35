"""Compiled per-wingbeat control law of :class:`flapcli.control.wingbeat.WingbeatController`.

One call per control computation (:func:`wingbeat_law`, hover allocation) does what
:meth:`~flapcli.control.wingbeat.WingbeatController.command` describes: the commanded flight
at five times, the cycle means' errors, the disturbance observer, the rate blend, the position
and heading integrals, the reconstruction of the state at the cycle's start, the gains, the
feedforward, the allocation and what the next cycle needs (the feedback input flown, the
observer's prediction). The scheduled allocation runs in Python between :func:`law_wrench`
and :func:`law_apply`, the two halves :func:`wingbeat_law` joins.

Plain float arrays in; the controller's state in arrays updated in place:

- ``est`` (6,): force estimate (N, inertial) and moment estimate (N m, body);
- ``integ`` (3,): position integrals (m s, inertial);
- ``v_prev`` (7,), ``du_prev`` (6,), ``pred`` (13,), ``u`` (6,): the last cycle's plant input
  (feedback part), input increments (feedback part), the predicted cycle means, the inputs;
- ``sc`` (6,): [theta_dist (rad), heading integral (rad s), t_last (s), phase_last (rad),
  residuals taken by the observer, whether ``pred`` holds a prediction (0/1)].

Same numbers as the numpy form it replaced, bit for bit: the matrix-vector products are numba's
``np.dot`` on contiguous float64 arrays, the same BLAS ``gemv`` numpy's ``@`` calls (with the
transposed operands as transposes, as numpy passes them), and the element-wise steps are the
same IEEE operations in the same order (tests/unit/test_law_kernel.py holds it to that form).
"""

from __future__ import annotations

import math

import numpy as np
from numba import types
from numba.extending import intrinsic

from ..jit import njit
from .refkernel import _rot, _rotation_vector, attitude_commands, attitude_rates

#: ``sc``'s slots (see the module docstring)
SC_THETA, SC_HEADING, SC_T_LAST, SC_PHASE_LAST, SC_OBS_N, SC_HAVE_PRED = range(6)
#: ``par``'s slots: the wingbeat period (s), the trim phase (rad), the heading deadband (rad),
#: the heading integral's time (s, inf: none), its anti-windup bound (share of that time), the
#: position integrals' bound (m s), the observer's first share about z, the phase's yaw moment
#: (N m/rad), the differential frequency's (N m s/rad), the rate readings' weight against
#: their prediction
(
    P_T, P_THETA_TRIM, P_DEADBAND, P_HEADING_TIME, P_HEADING_LIMIT, P_INTEGRAL_LIMIT,
    P_OBS_FIRST_Z, P_PHASE_YAW, P_B_YAW, P_RATE_GAIN,
) = range(10)  # fmt: skip
N_PAR = 10
#: ``info``'s slots: the desired wrench [Fx, Fy, Fz, Mx, My] (N, N m), the total moment about z
#: (N m), the differential frequency's share of it, the differential frequency (rad/s), the
#: primary and secondary saturation scales, whether saturated (0/1), the phase difference (rad)
N_INFO = 12


@intrinsic
def _fma(typingctx, a, b, c):
    """a b + c rounded once (LLVM's fma)."""
    sig = types.float64(types.float64, types.float64, types.float64)

    def codegen(context, builder, signature, args):
        return builder.fma(*args)

    return sig, codegen


@njit(cache=True)
def fused_rows(A, x, out):
    """``out = A @ x`` with each row's sum taken term by term in column order as fused
    multiply-adds from 0: numpy's product of a matrix strided along its columns (a row slice of
    a Fortran-ordered one: the moment rows of an identified stability matrix), which OpenBLAS's
    gemv sums so for three rows (its FMA build, what numpy runs on x86-64 with FMA)."""
    for i in range(A.shape[0]):
        acc = 0.0
        for j in range(A.shape[1]):
            acc = _fma(A[i, j], x[j], acc)
        out[i] = acc


@njit(cache=True, inline="always")
def _np_max(a, b):
    """np.maximum of two floats (a when a >= b or a is nan, else b)."""
    return a if (a >= b or a != a) else b


@njit(cache=True, inline="always")
def _np_min(a, b):
    """np.minimum of two floats (a when a <= b or a is nan, else b)."""
    return a if (a <= b or a != a) else b


@njit(cache=True, inline="always")
def _clip(a, lo, hi):
    """np.clip of a float: the larger of a and lo (lo on a tie), then the smaller of that and hi."""
    if a == a:
        a = a if a > lo else lo
        a = a if a < hi else hi
    return a


@njit(cache=True, inline="always")
def _py_min(a, b):
    """Python's min(a, b): b only when b < a."""
    return b if b < a else a


@njit(cache=True, inline="always")
def _py_max(a, b):
    """Python's max(a, b): b only when b > a."""
    return b if b > a else a


@njit(cache=True, error_model="numpy")
def max_scale(base, du, lower, upper):
    """The largest s in [0, 1] with ``lower <= base + s du <= upper`` (s = 1: no saturation)."""
    s = 1.0
    for j in range(du.shape[0]):
        if du[j] > 0:
            s = _py_min(s, (upper[j] - base[j]) / du[j])
        elif du[j] < 0:
            s = _py_min(s, (lower[j] - base[j]) / du[j])
    return _py_max(0.0, s)


@njit(cache=True, error_model="numpy")
def allocate(P, index, primary, lower, upper, wrench, u):
    """Inputs ``u`` (6,) for the desired wrench increment ``wrench`` (6,) through the scaled
    pseudoinverse ``P`` (6, k) of the commanded rows ``index`` (k,): the primary commands
    (``primary`` (k,) true) first, scaled down uniformly to stay within ``lower``/``upper``,
    then the secondary ones with what is left (:class:`flapcli.control.allocation.Allocator`).
    Returns the two scales (s1, s2)."""
    k = index.shape[0]
    w1 = np.empty(k)
    w2 = np.empty(k)
    for j in range(k):
        w = wrench[index[j]]
        w1[j] = w if primary[j] else 0.0
        w2[j] = 0.0 if primary[j] else w
    u1 = np.dot(P, w1)
    s1 = max_scale(np.zeros(u1.shape[0]), u1, lower, upper)
    base = s1 * u1
    u2 = np.dot(P, w2)
    s2 = max_scale(base, u2, lower, upper)
    for j in range(u.shape[0]):
        u[j] = _np_min(_np_max(base[j] + s2 * u2[j], lower[j]), upper[j])
    return s1, s2


@njit(cache=True, error_model="numpy")
def law_wrench(
    t, x_meas, phase, times, points, headings, turn, mass, gravity, S, c, PN, inertia_x, with_phase,
    phase_limit, wind, Rm, Rv, K, S_moment, moment_fortran, inertia, obs_inv, obs_gain,
    obs_limit, obs_rows, layout, observer, integral, rate_on, par, est, integ, v_prev, du_prev, pred, sc,
    z, ff, wrench, info,
):  # fmt: skip
    """The control law up to the allocation: the errors of the cycle means ``x_meas`` (13,)
    measured until ``t`` (s), with the wing phase difference ``phase`` (rad) now, into the
    state ``z`` (the design's, :mod:`flapcli.control.design`), the feedforward ``ff`` (6,) and
    the desired wrench increment ``wrench`` (6,: [Fx, -, Fz, Mx, My, nu]); ``info[0:8]``.

    ``times`` ... ``wind``: the commanded flight's (:func:`~flapcli.control.refkernel.
    attitude_commands`; ``phase_limit`` also bounds the observer's phase offset); ``Rm``,
    ``Rv``: the reconstruction; ``K`` the gains; ``S_moment`` (3, 6) the stability derivatives'
    moment rows (``moment_fortran``: held in Fortran order, :func:`fused_rows`); ``inertia`` (3,) the body's
    principal inertias (kg m^2); the observer's inverse map,
    steady shares, bounds and the cycle means it compares (``obs_rows``); ``layout`` =
    [hover states, first position integral, phase, first bias input] of ``z``."""
    n_phys, i_int, i_phase, n_z = layout[0], layout[1], layout[2], layout[3]
    T = par[P_T]
    t_last = sc[SC_T_LAST]
    t_meas = 0.5 * (t_last + t)  # the middle of the cycle the mean is over
    nq = math.sqrt(np.dot(x_meas[6:10], x_meas[6:10]))
    q = np.empty(4)
    for k in range(4):
        q[k] = x_meas[6 + k] / nq
    # the commanded flight at five times: the middle of the last cycle (errors), now (heading,
    # phase), the middle of the next cycle (feedforward) and one step either side for rates
    h_m = t - t_meas
    t_n = t + 0.5 * T
    ts = np.array([t_meas - h_m, t_meas, t, t_n, t_n + 0.5 * T])
    forces = np.empty((5, 3))
    for i in range(5):
        for k in range(3):
            forces[i, k] = est[k]
    ref = np.empty((5, 19))
    attitude_commands(
        ts, times, points, headings, turn, mass, gravity, S, c, PN, inertia_x, with_phase, phase_limit,
        wind, forces, ref,
    )  # fmt: skip
    th_c, th_now, thrust, th_n = ref[1, 15], ref[2, 15], ref[3, 14], ref[3, 15]
    psi = ref[2, 13]
    Rc = np.empty((3, 3))
    _rot(math.cos(0.5 * psi), math.sin(0.5 * psi), 0.0, 0.0, Rc)
    w_c = np.empty(3)
    w_n = np.empty(3)
    wdot_n = np.empty(3)
    scratch = np.empty(3)
    attitude_rates(ref[0, 9:13], ref[1, 9:13], ref[2, 9:13], h_m, h_m, w_c, scratch)
    attitude_rates(ref[2, 9:13], ref[3, 9:13], ref[4, 9:13], 0.5 * T, 0.5 * T, w_n, wdot_n)
    R = np.empty((3, 3))
    _rot(q[0], q[1], q[2], q[3], R)
    # cycle means of the hover states' errors and of the phase
    ny = Rm.shape[1]
    ybar = np.empty(ny)
    dp = np.empty(3)
    v_c = np.empty(3)
    for k in range(3):
        dp[k] = x_meas[k] - ref[1, k]
        v_c[k] = ref[1, 3 + k]
    e_pos = np.dot(Rc.T, dp)
    v_b = np.dot(R.T, v_c)
    e_att = np.empty(3)
    _rotation_vector(q, ref[1, 9:13], e_att)
    for k in range(3):
        ybar[k] = e_pos[k]
        ybar[3 + k] = x_meas[3 + k] - v_b[k]
        ybar[6 + k] = e_att[k]
        ybar[9 + k] = x_meas[10 + k] - w_c[k]
    ybar[12] = 0.5 * (phase + sc[SC_PHASE_LAST]) - th_c - par[P_THETA_TRIM] - sc[SC_THETA]
    have_pred = sc[SC_HAVE_PRED] != 0.0
    if observer and have_pred:
        # one wingbeat of the disturbance observer: the residual of the cycle means against
        # their prediction, a share of it into the estimate (a Kalman gain for a constant of
        # large initial uncertainty: the first residual whole, then 1/n, down to the steady share)
        sc[SC_OBS_N] += 1.0
        n_obs = sc[SC_OBS_N]
        r = np.empty(obs_rows.shape[0])
        for j in range(obs_rows.shape[0]):
            r[j] = ybar[obs_rows[j]] - pred[obs_rows[j]]
        dd = np.dot(obs_inv, r)
        for j in range(6):
            g = obs_gain[j]
            gain = _np_max(g, 1.0 / n_obs) if g > 0 else 0.0
            if j == 5:
                gain = par[P_OBS_FIRST_Z] if n_obs == 1.0 else g
            dd[j] = gain * dd[j]
        df = np.dot(R, dd[0:3])
        for k in range(3):
            est[k] = _clip(est[k] + df[k], -obs_limit[k], obs_limit[k])
            est[3 + k] = _clip(est[3 + k] + dd[3 + k], -obs_limit[3 + k], obs_limit[3 + k])
        if with_phase:
            th = -est[5] / par[P_PHASE_YAW]
            sc[SC_THETA] = _py_min(_py_max(th, -phase_limit), phase_limit)
    if rate_on and have_pred:
        gk = par[P_RATE_GAIN]
        for k in range(9, 12):
            ybar[k] = pred[k] + gk * (ybar[k] - pred[k])
    if integral and t > t_last:
        # accumulated in the inertial frame, so that a heading turn does not carry one axis's
        # integral onto another
        lim = par[P_INTEGRAL_LIMIT]
        dt = t - t_last
        for k in range(3):
            integ[k] += dp[k] * dt
            integ[k] = _np_min(_np_max(integ[k], -lim), lim)
    sc[SC_T_LAST] = t
    sc[SC_PHASE_LAST] = phase
    # the hover states at the start of the cycle the command is held for, from their cycle
    # means and the last cycle's input (the integrals and the phase are exact already)
    y = np.dot(Rm, ybar) + np.dot(Rv, v_prev)
    for k in range(n_phys):
        z[k] = y[k]
    e_int = np.dot(Rc.T, integ)
    for k in range(3):
        z[i_int + k] = e_int[k]
    z[i_phase] = phase - th_now - par[P_THETA_TRIM] - sc[SC_THETA]
    z[n_z] = du_prev[4]
    z[n_z + 1] = du_prev[5]
    w5 = np.dot(-K, z)
    hit = par[P_HEADING_TIME]
    if math.isfinite(hit):
        # the heading error's cycle mean times the cycle's length (t - t_meas is half of it)
        e = ybar[6]
        e = math.copysign(_py_max(abs(e) - par[P_DEADBAND], 0.0), e)
        hs = sc[SC_HEADING] + e * 2.0 * (t - t_meas)
        lim = par[P_HEADING_LIMIT] * hit
        hs = _py_min(_py_max(hs, -lim), lim)
        sc[SC_HEADING] = hs
        w5[2] -= K[2, 6] * hs / hit
    # feedforward over the next cycle: thrust, and the moments of the commanded rotation and
    # of the design model's loads at the commanded velocity, rates and phase
    Rn = np.empty((3, 3))
    _rot(ref[3, 9], ref[3, 10], ref[3, 11], ref[3, 12], Rn)
    va = np.empty(3)
    for k in range(3):
        va[k] = ref[3, 3 + k] - wind[k]
    vb = np.dot(Rn.T, va)
    x_n = np.empty(6)
    for k in range(3):
        x_n[k] = vb[k]
        x_n[3 + k] = w_n[k]
    m_loads = np.empty(3)
    if moment_fortran:
        fused_rows(S_moment, x_n, m_loads)
    else:
        m_loads = np.dot(S_moment, x_n)
    for j in range(6):
        ff[j] = 0.0
    ff[0] = thrust
    for j in range(2):
        ff[3 + j] = inertia[j] * wdot_n[j] - m_loads[j] - c[3 + j] * th_n
        if observer:
            ff[3 + j] -= est[3 + j]
    # the desired wrench [Fx, -, Fz, Mx, My, nu] (allocation.command_matrix)
    for j in range(6):
        wrench[j] = ff[j]
    wrench[0] += w5[0]
    wrench[2] += w5[1]
    wrench[3] += w5[2]
    wrench[4] += w5[3]
    wrench[5] += w5[4]
    for j in range(5):
        info[j] = wrench[j]
    info[5] = par[P_B_YAW] * w5[4] + par[P_PHASE_YAW] * phase
    info[6] = par[P_B_YAW] * wrench[5]
    info[7] = wrench[5]
    info[11] = phase


@njit(cache=True, error_model="numpy")
def law_apply(u, s1, s2, u_trim, P, index, U, W, M0, M1, mean_rows, predict, near_hi, near_lo,
              z, ff, v_prev, du_prev, pred, sc, info):  # fmt: skip
    """The control law after the allocation of the inputs ``u`` (6,) (scales s1, s2): the
    feedback part of what is applied (saturation included: ``u`` less trim and the
    feedforward's inputs through ``P``) into ``du_prev``, the plant input ``v_prev`` the next
    cycle's reconstruction needs, with ``predict`` the cycle means the next cycle should see
    (``pred``), and ``info[8:11]`` (the scales, whether saturated or within 1e-9 of a limit)."""
    k = index.shape[0]
    ffc = np.empty(k)
    for j in range(k):
        ffc[j] = ff[index[j]]
    uf = np.dot(P, ffc)
    du = np.empty(6)
    for j in range(6):
        du[j] = u[j] - (u_trim[j] + uf[j])
    bias = np.empty(2)
    bias[0] = du_prev[4]
    bias[1] = du_prev[5]
    v = np.dot(U, du) + np.dot(W, bias)
    for j in range(v.shape[0]):
        v_prev[j] = v[j]
    for j in range(6):
        du_prev[j] = du[j]
    if predict:
        zm = np.empty(mean_rows.shape[0])
        for j in range(mean_rows.shape[0]):
            zm[j] = z[mean_rows[j]]
        p = np.dot(M0, zm) + np.dot(M1, v_prev)
        for j in range(p.shape[0]):
            pred[j] = p[j]
        sc[SC_HAVE_PRED] = 1.0
    at_limit = False
    for j in range(6):
        if u[j] >= near_hi[j] or u[j] <= near_lo[j]:
            at_limit = True
    info[8] = s1
    info[9] = s2
    info[10] = 1.0 if (s1 < 1.0 or s2 < 1.0 or at_limit) else 0.0


@njit(cache=True, inline="always")
def _matrix(buf, table, i):
    """Block ``i`` of a packed buffer (:func:`pack`) as a C-ordered matrix."""
    o, r, c = table[i, 0], table[i, 1], table[i, 2]
    return buf[o : o + r * c].reshape((r, c))


@njit(cache=True, inline="always")
def _vector(buf, table, i):
    """Block ``i`` of a packed buffer (:func:`pack`) as a vector."""
    o, r, c = table[i, 0], table[i, 1], table[i, 2]
    return buf[o : o + r * c]


def pack(blocks, dtype) -> tuple[np.ndarray, np.ndarray]:
    """Arrays (vectors or matrices) in one contiguous buffer of ``dtype`` and the table of
    their [offset, rows, columns] (a vector: one column), so that a compiled call takes two
    arguments for all of them (numba's dispatch costs about 0.1 us an argument)."""
    table = np.zeros((len(blocks), 3), dtype=np.intp)
    o = 0
    for i, b in enumerate(blocks):
        b = np.asarray(b)
        r, c = (b.shape[0], 1) if b.ndim == 1 else b.shape
        table[i] = o, r, c
        o += r * c
    buf = np.empty(o, dtype=dtype)
    for i, b in enumerate(blocks):
        buf[table[i, 0] : table[i, 0] + table[i, 1] * table[i, 2]] = np.asarray(b).ravel()
    return buf, table


#: the blocks of :func:`wingbeat_law`'s packed constants, in order: floats, then integers
#: (``moment_fortran``: 1 when the stability derivatives' moment rows are held in Fortran order)
FLOAT_BLOCKS = ("Rm", "Rv", "K", "S_moment", "inertia", "obs_inv", "obs_gain", "obs_limit",
                "lower", "upper", "u_trim", "P", "U", "W", "M0", "M1")  # fmt: skip
INT_BLOCKS = ("obs_rows", "layout", "index", "mean_rows", "primary", "moment_fortran")
#: the blocks of the commanded flight's arguments (:func:`~flapcli.control.refkernel.
#: attitude_commands`), packed for :func:`wingbeat_law`: the trajectory's times, points and
#: headings, ``turn``, the design model's ``S``, ``c``, ``PN``, the steady wind, and ``scalars``
#: [mass, gravity, inertia_x, with_phase (0/1), phase_limit]
REF_BLOCKS = ("times", "points", "headings", "turn", "S", "c", "PN", "wind", "scalars")


#: the float blocks of :func:`wingbeat_law`, in order: the commanded flight's, the constants',
#: and ``near`` (2, 6): the inputs beyond which a command is at its upper, lower limit
F_BLOCKS = (*REF_BLOCKS, *FLOAT_BLOCKS, "near")
#: the blocks of the controller's running state (module docstring), the law's parameters last
STATE_BLOCKS = ("est", "integ", "v_prev", "du_prev", "pred", "sc", "u", "info", "par")
# the rows of wingbeat_law's table where each group of blocks starts
_REF, _CONST, _NEAR, _INT, _STATE = (
    0,
    len(REF_BLOCKS),
    len(F_BLOCKS) - 1,
    len(F_BLOCKS),
    len(F_BLOCKS) + len(INT_BLOCKS),
)


def views(buf: np.ndarray, table: np.ndarray) -> list[np.ndarray]:
    """The vector blocks of a packed buffer (:func:`pack`) as views of it."""
    return [buf[o : o + r * c] for o, r, c in table.tolist()]


@njit(cache=True, error_model="numpy")
def wingbeat_law(t, x_meas, phase, cf, ci, st, table, observer, integral, rate_on):
    """One control computation with the hover allocation: :func:`law_wrench`, the inputs
    ``u = u_trim + allocate(wrench)`` (:func:`allocate` through ``P``, the primary commands
    first, within ``lower``/``upper`` about trim), :func:`law_apply` (predicting the next cycle's
    means when the observer or the rate blend needs them). Its arrays come packed (:func:`pack`):
    ``cf`` the float blocks :data:`F_BLOCKS`, ``ci`` the integer blocks :data:`INT_BLOCKS`, ``st``
    the running state :data:`STATE_BLOCKS` (updated in place; ``info`` (N_INFO,) receives what
    the computation did), ``table`` the [offset, rows, columns] of all of them, in that order
    (fewer arguments to dispatch: numba's dispatch costs about 0.1 us an array)."""
    r, k = _REF, _CONST
    times, points, headings = _vector(cf, table, r), _matrix(cf, table, r + 1), _vector(cf, table, r + 2)
    turn, S, c = _vector(cf, table, r + 3), _matrix(cf, table, r + 4), _vector(cf, table, r + 5)
    PN, wind, scalars = _matrix(cf, table, r + 6), _vector(cf, table, r + 7), _vector(cf, table, r + 8)
    mass, gravity, inertia_x = scalars[0], scalars[1], scalars[2]
    with_phase, phase_limit = scalars[3] != 0.0, scalars[4]
    Rm, Rv, K = _matrix(cf, table, k), _matrix(cf, table, k + 1), _matrix(cf, table, k + 2)
    S_moment, inertia = _matrix(cf, table, k + 3), _vector(cf, table, k + 4)
    obs_inv, obs_gain = _matrix(cf, table, k + 5), _vector(cf, table, k + 6)
    obs_limit, lower, upper = _vector(cf, table, k + 7), _vector(cf, table, k + 8), _vector(cf, table, k + 9)
    u_trim, P, U = _vector(cf, table, k + 10), _matrix(cf, table, k + 11), _matrix(cf, table, k + 12)
    W, M0, M1 = _matrix(cf, table, k + 13), _matrix(cf, table, k + 14), _matrix(cf, table, k + 15)
    near = _matrix(cf, table, _NEAR)
    i = _INT
    obs_rows, layout, index = _vector(ci, table, i), _vector(ci, table, i + 1), _vector(ci, table, i + 2)
    mean_rows, primary = _vector(ci, table, i + 3), _vector(ci, table, i + 4) != 0
    moment_fortran = _vector(ci, table, i + 5)[0] != 0
    o = _STATE
    est, integ, v_prev = _vector(st, table, o), _vector(st, table, o + 1), _vector(st, table, o + 2)
    du_prev, pred, sc = _vector(st, table, o + 3), _vector(st, table, o + 4), _vector(st, table, o + 5)
    u, info, par = _vector(st, table, o + 6), _vector(st, table, o + 7), _vector(st, table, o + 8)
    predict = observer or rate_on
    near_hi, near_lo = near[0], near[1]
    z = np.empty(K.shape[1])
    ff = np.empty(6)
    wrench = np.empty(6)
    law_wrench(
        t, x_meas, phase, times, points, headings, turn, mass, gravity, S, c, PN, inertia_x, with_phase,
        phase_limit, wind, Rm, Rv, K, S_moment, moment_fortran, inertia, obs_inv, obs_gain,
        obs_limit, obs_rows, layout, observer, integral, rate_on, par, est, integ, v_prev, du_prev, pred, sc,
        z, ff, wrench, info,
    )  # fmt: skip
    du = np.empty(6)
    s1, s2 = allocate(P, index, primary, lower, upper, wrench, du)
    for j in range(6):
        u[j] = u_trim[j] + du[j]
    law_apply(u, s1, s2, u_trim, P, index, U, W, M0, M1, mean_rows, predict, near_hi, near_lo,
              z, ff, v_prev, du_prev, pred, sc, info)  # fmt: skip
