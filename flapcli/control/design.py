"""Linear design of the per-wingbeat controller, and the discrete loop as it is implemented.

Everything here is linear algebra on the cycle-averaged hover model (no flights, no files).

**Continuous model** (16 states, SI): ``x = [X, Y, Z, u, v, w, phi_x, phi_y, phi_z, p, q, r]``
(:func:`flapcli.analysis.hover_model`), the integrals of the three position errors, and the
phase difference ``theta`` between the wings (rad of wingbeat phase, right minus left).
Inputs ``v = [Fx, Fy, Fz, Mx, My, Mz, nu]``: the cycle-mean wrench increment about trim and
the differential frequency ``nu = omega_R - omega_L`` (``theta' = nu``). A phase difference
makes persistent loads (``phase_wrench`` times theta, measured on the truth model with the
body free, :mod:`flapcli.identify`).

**One wingbeat** (period T): zero-order hold of the inputs gives ``z_(k+1) = Ad z_k + Bd v_k``;
the mean of the state over the cycle is ``zbar_k = M0 z_k + M1 v_k`` (both from one block
exponential).

**Commands and bias timing.** The controller commands ``w = [Fx, Fz, Mx, My, nu]`` (the
paper's five axes, with the yaw input taken as the differential frequency); the allocation
maps them linearly to input increments ``du = N w`` (range-scaled pseudoinverse of the
persistent effectiveness). In the realizable timing a wing flies in cycle k the bias offset
commanded in cycle k-1, so the wrench of cycle k is ``B_A1 du_k + B_A2 deta_(k-1)``, not the
persistent ``P du_k`` the allocation assumed: the design carries ``deta_(k-1)`` as a state.

**Feedback at the start of a cycle.** What the controller has at ``t_k``: the state averaged
over the last cycle (the periodic orbit averages out; a sampled state would read it as an
error), the integrals and the phase *at* ``t_k`` (exact: the integrals are sums of cycle means
times T, the phase comes from the wing clocks), and the inputs it applied. The physical states
and the phase are rebuilt at ``t_k`` from their means and the last inputs with the model
(:func:`reconstruction`); the sampled phase is first turned into its cycle mean, and the
integrals are used as they are. (Advancing the sampled phase by the prediction meant for cycle
means, as an earlier version did, fed T/2 times the last differential-frequency command back
into the phase: an alternating yaw mode, unstable once the phase gain times T passed about
1.1, i.e. on every vehicle hovering below about 105 Hz with weights in absolute units.)

**Gains**: discrete LQR at the wingbeat period on ``[z, deta_prev]`` with Bryson weights
(:func:`default_weights`) scaled to the vehicle, so that the loop's dimensionless gains (each
loop's gain times T) are the same across vehicles: times in wingbeats, forces in weights,
moments in inertia times angular acceleration.

**The loop as implemented** (:func:`implemented_loop`): the plant (the flown model's linear
dynamics), the cycle-mean measurement, the reconstruction with the *design* model, the gain, the
allocation and the bias delay, as one linear map from one wingbeat to the next. Its spectral
radius is the ``closed_loop_spectral_radius`` a flight reports: when the design model is the
flown one it equals the designed loop's; when it is not (``design_model: quasi_steady`` on the
truth model) it is what the mismatch leaves.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import linalg
from ..analysis import StabilityDerivatives, hover_model

N_PHYS = 12  # hover states
I_INT = slice(12, 15)  # position integrals
I_PHASE = 15
N_Z = 16
N_V = 7  # Fx Fy Fz Mx My Mz nu
COMMANDS = ("Fx", "Fz", "Mx", "My", "nu")  # nu = omega_R - omega_L (rad/s)
COMMAND_ROWS = (0, 2, 3, 4, 5)
#: the 13 states rebuilt from cycle means: the hover states and the phase
MEAN_STATES = list(range(N_PHYS)) + [I_PHASE]

#: Dimensionless defaults of the weights (see :func:`default_weights`).
DESIGN_DEFAULTS = {
    "attitude_wingbeats": 4.0,  # shortest attitude time scale, in wingbeats
    "attitude_time": 0.045,  # and in seconds
    "authority_fraction": 0.25,  # share of the moment authority an attitude-scale error may ask
    "position_ratio": 2.0,  # tau_pos / tau_att
    "authority_position_ratio": 3.0,  # tau_pos / tau_att when the moment authority sets tau_att
    "integral_ratio": 5.0,  # tau_int / tau_pos
    "phase_wingbeats": 1.0,  # nu scale = phase scale / (this x T)
    "tilt_deg": 3.0,  # attitude scale (tilt)
    "heading_deg": 1.5,  # heading scale
    "rate_fraction": 0.4,  # body-rate scale, as a share of the tilt scale over the attitude time
    "phase": 0.4,  # phase scale (rad)
    "fore_aft_force": 0.1,  # Fz (split cycle) scale relative to what the same tilt would give
}


def default_weights(
    vehicle, omega0: float, authority: dict, stability=None, design: dict | None = None
) -> dict:
    """Bryson scales (largest acceptable value of each state error and command, SI) scaled to
    the vehicle, so that the loop's dimensionless gains stay in the same range whatever its
    size or frequency.

    ``authority``: the moments (N m) the inputs can still add about trim about x (``Mx``,
    differential split cycle) and y (``My``, bias); ``stability``: the design model's stability
    derivatives (6x6) for the damping of each axis, ``c``. With T = 2 pi / omega0 the wingbeat
    period, theta_s the attitude scale and g the gravity:

    * the moment that moves an axis by theta_s in a time tau, ``M(tau) = theta_s (I / tau^2 +
      c / tau)`` (inertia, and the flapping counter-torque, which dominates on a light vehicle
      with long wings: 270 1/s about x at 39 Hz);
    * attitude time scales, per axis, ``tau = max(n_att T, t_att, tau_auth)`` with
      ``M(tau_auth) = f M_avail``: a few wingbeats (the per-wingbeat loop, its one-cycle delays
      and the cycle averaging need that; n_att = 4), at least t_att = 45 ms, and longer if the
      actuator is too weak, in which case an attitude error of theta_s asks for the share f of
      what the input can still give (a 400 Hz vehicle needs about 10 wingbeats, a 40 Hz one has
      far more authority than it needs in 4). The 45 ms floor is empirical: on the light, small
      corner of the design box (50 mg, 10 mm wings, 10 mm body, 229 Hz) attitude loops faster
      than 28-35 ms made the differential split cycle alternate and the flight diverge within
      0.3 s, although the linear loop has no alternating mode and gain margins of 2 on every
      input: an effect outside the cycle-averaged model;
    * moments ``M(tau)``, rates ``theta_s / tau``;
    * position time scale ``tau_pos = max(r_pos max(tau_x, tau_y), r_auth max(tau_auth))``
      (slower than the attitude it moves through, r_pos = 2; and further from it, r_auth = 3,
      where the moment authority sets the attitude's pace: the tilts the position loop asks
      for spend that authority), position ``p_s = g theta_s tau_pos^2 / 4`` (the error a tilt of theta_s
      corrects in about tau_pos), velocity ``p_s / tau_pos``, integral ``p_s tau_int`` with
      ``tau_int = r_int tau_pos``; vertical force ``p_s (m / tau_pos^2 + c_x / tau_pos)``;
    * fore/aft force (split cycle) a fraction of the force the same tilt makes,
      ``c_z m g theta_s`` (c_z = 0.1: translation by attitude, the split cycle trims what is
      left);
    * phase ``phi_s`` and differential frequency ``phi_s / (n_phase T)``.
    """
    d = dict(DESIGN_DEFAULTS)
    d.update(design or {})
    T = 2 * math.pi / omega0
    g = vehicle.gravity
    m = vehicle.mass
    Ixx, Iyy, _ = vehicle.inertia_diag
    th = math.radians(d["tilt_deg"])
    f = d["authority_fraction"]
    S = np.zeros((6, 6)) if stability is None else np.asarray(stability, float)
    cx, cy, cu = max(-S[3, 3], 0.0), max(-S[4, 4], 0.0), max(-S[0, 0], 0.0)

    def tau_auth(inertia, c, avail):
        # M(tau) = f avail: inertia th x^2 + c th x - f avail = 0 for x = 1 / tau
        if avail <= 0:
            return math.inf
        x = (-c * th + math.sqrt((c * th) ** 2 + 4 * inertia * th * f * avail)) / (2 * inertia * th)
        return 1.0 / x

    a_x, a_y = tau_auth(Ixx, cx, authority["Mx"]), tau_auth(Iyy, cy, authority["My"])
    t_min = max(d["attitude_wingbeats"] * T, d["attitude_time"])
    t_x, t_y = max(t_min, a_x), max(t_min, a_y)
    t_pos = max(d["position_ratio"] * max(t_x, t_y), d["authority_position_ratio"] * max(a_x, a_y))
    t_int = d["integral_ratio"] * t_pos
    p_s = 0.25 * g * th * t_pos**2
    return {
        "position": p_s,
        "velocity": p_s / t_pos,
        "heading": math.radians(d["heading_deg"]),
        "tilt": th,
        "rate": d["rate_fraction"] * th / max(t_x, t_y),
        "integral": p_s * t_int,
        "phase": d["phase"],
        "Fx": p_s * (m / t_pos**2 + cu / t_pos),
        "Fz": d["fore_aft_force"] * m * g * th,
        "Mx": th * (Ixx / t_x**2 + cx / t_x),
        "My": th * (Iyy / t_y**2 + cy / t_y),
        "nu": d["phase"] / (d["phase_wingbeats"] * T),
    }


def moment_authority(P: np.ndarray, u_trim: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> dict:
    """Moments (N m) the inputs can add about trim, the smaller of the two signs: ``Mx`` by the
    differential split cycle, ``My`` by the symmetric bias (persistent effectiveness ``P``)."""
    room = np.minimum(upper - u_trim, u_trim - lower)
    return {
        "Mx": abs(P[3, 0] - P[3, 1]) * min(room[0], room[1]),
        "My": abs(P[4, 4] + P[4, 5]) * min(room[4], room[5]),
    }


def continuous_model(vehicle, stability: StabilityDerivatives, phase_wrench) -> tuple[np.ndarray, np.ndarray]:
    """``A`` (16, 16) and ``B`` (16, 7) of the continuous model (module docstring)."""
    hm = hover_model(vehicle, np.eye(6), stability)
    A = np.zeros((N_Z, N_Z))
    B = np.zeros((N_Z, N_V))
    A[:N_PHYS, :N_PHYS] = hm.A
    B[:N_PHYS, :6] = hm.B
    pw = np.zeros(6) if phase_wrench is None else np.asarray(phase_wrench, float)
    A[:N_PHYS, I_PHASE] = hm.B @ pw
    A[I_INT, 0:3] = np.eye(3)
    B[I_PHASE, 6] = 1.0
    return A, B


@dataclass(frozen=True)
class Wingbeat:
    """One wingbeat of the continuous model: ZOH step and cycle-mean operators."""

    Ad: np.ndarray
    Bd: np.ndarray
    M0: np.ndarray
    M1: np.ndarray


def wingbeat(A: np.ndarray, B: np.ndarray, T: float) -> Wingbeat:
    """``z_(k+1) = Ad z_k + Bd v``, ``mean over the cycle = M0 z_k + M1 v`` (ZOH, period T).

    One block exponential: ``expm([[A, I, 0], [0, 0, I], [0, 0, 0]] T)`` holds ``e^(AT)``,
    ``int_0^T e^(As) ds`` and ``int_0^T (T - s) e^(As) ds``."""
    n = A.shape[0]
    C = np.zeros((3 * n, 3 * n))
    C[:n, :n] = A
    C[:n, n : 2 * n] = np.eye(n)
    C[n : 2 * n, 2 * n :] = np.eye(n)
    E = linalg.expm(C * T)
    F1, F2 = E[:n, n : 2 * n], E[:n, 2 * n :]
    return Wingbeat(E[:n, :n], F1 @ B, F1 / T, F2 @ B / T)


def command_maps(B1: np.ndarray, B2: np.ndarray, N: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """How a command ``w`` (5,) reaches the plant input ``v`` (7,) in the realizable timing.

    ``N`` (6, 5): input increments per unit command (the allocation). Returns ``G`` (7, 5),
    ``H`` (7, 2) and ``E`` (2, 5): ``v_k = G w_k + H deta_(k-1)``, ``deta_k = E w_k``."""
    G = np.zeros((N_V, 5))
    G[:6] = B1 @ N
    G[6] = N[2] - N[3]
    H = np.zeros((N_V, 2))
    H[:6] = B2
    return G, H, N[4:6]


def input_maps(B1: np.ndarray, B2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``v = U du_k + W deta_(k-1)`` for input increments ``du`` (6,) (realizable timing)."""
    U = np.zeros((N_V, 6))
    U[:6] = B1
    U[6, 2], U[6, 3] = 1.0, -1.0
    W = np.zeros((N_V, 2))
    W[:6] = B2
    return U, W


def discrete_lqr(Phi, Gam, Q, R) -> np.ndarray:
    """Discrete LQR gain K (``w = -K x``) for ``x_(k+1) = Phi x_k + Gam w_k``."""
    P = linalg.solve_discrete_are(Phi, Gam, Q, R)
    return np.linalg.solve(R + Gam.T @ P @ Gam, Gam.T @ P @ Phi)


@dataclass(frozen=True)
class Design:
    """The gains and the matrices the controller runs with (see module docstring).

    ``K`` (5, 18) acts on ``[z (16), deta_prev (2)]``; ``Rm`` (13, 13) and ``Rv`` (13, 7)
    rebuild the hover states and the phase at the start of a cycle from their cycle means and
    the last plant input: ``y_k = Rm ybar_(k-1) + Rv v_(k-1)``. ``keep`` lists the states
    designed on (the phase is left out where it has no loads)."""

    K: np.ndarray
    Rm: np.ndarray
    Rv: np.ndarray
    beat: Wingbeat
    Phi: np.ndarray
    Gam: np.ndarray
    keep: tuple
    with_phase: bool

    @property
    def designed_radius(self) -> float:
        k = list(self.keep)
        cl = self.Phi[np.ix_(k, k)] - self.Gam[k] @ self.K[:, k]
        return float(np.max(np.abs(np.linalg.eigvals(cl))))


def state_weights(w: dict) -> np.ndarray:
    return np.array(
        [w["position"]] * 3
        + [w["velocity"]] * 3
        + [w["heading"], w["tilt"], w["tilt"]]
        + [w["rate"]] * 3
        + [w["integral"]] * 3
        + [w["phase"]]
    )


def design(A, B, T, B1, B2, N, weights: dict, integral: bool = True, with_phase: bool = True) -> Design:
    """Discrete LQR on ``[z, deta_prev]`` and the reconstruction matrices."""
    beat = wingbeat(A, B, T)
    G, H, E = command_maps(B1, B2, N)
    n = N_Z + 2
    Phi = np.zeros((n, n))
    Phi[:N_Z, :N_Z] = beat.Ad
    Phi[:N_Z, N_Z:] = beat.Bd @ H
    Gam = np.zeros((n, 5))
    Gam[:N_Z] = beat.Bd @ G
    Gam[N_Z:] = E
    Q = np.zeros((n, n))
    Q[:N_Z, :N_Z] = np.diag(1.0 / np.square(state_weights(weights)))
    R = np.diag([1.0 / weights[c] ** 2 for c in COMMANDS])
    keep = list(range(N_PHYS)) + (list(range(12, 15)) if integral else []) + ([I_PHASE] if with_phase else [])
    keep += [N_Z, N_Z + 1]
    ix = np.ix_(keep, keep)
    K = np.zeros((5, n))
    K[:, keep] = discrete_lqr(Phi[ix], Gam[keep], Q[ix], R)
    mi = np.ix_(MEAN_STATES, MEAN_STATES)
    Ad13, M013 = beat.Ad[mi], beat.M0[mi]
    Bd13, M113 = beat.Bd[MEAN_STATES], beat.M1[MEAN_STATES]
    Rm = Ad13 @ np.linalg.inv(M013)
    Rv = Bd13 - Rm @ M113
    return Design(K, Rm, Rv, beat, Phi, Gam, tuple(keep), with_phase)


def implemented_loop(plant: Wingbeat, d: Design, B1_plant, B1_design, B2, N) -> np.ndarray:
    """The closed loop from one wingbeat to the next as the controller runs it (linear, no
    saturation): plant ``plant`` with effectiveness ``B1_plant`` (the flown model), controller
    ``d`` with ``B1_design`` (the design model), allocation ``N``, bias delay ``B2``.

    State ``s_k = [z_k (16), deta_(k-1) (2), ybar_(k-1) (13), vhat_(k-1) (7)]``: the plant at
    ``t_k``, the bias the wings fly as offset in cycle k, the cycle means the controller
    receives at ``t_k`` and the controller's account of the last cycle's plant input."""
    Gp, H, E = command_maps(B1_plant, B2, N)
    Gd, _, _ = command_maps(B1_design, B2, N)
    nz, ny = N_Z, len(MEAN_STATES)
    n = nz + 2 + ny + N_V
    iz, ie = slice(0, nz), slice(nz, nz + 2)
    iy, iv = slice(nz + 2, nz + 2 + ny), slice(nz + 2 + ny, n)
    # command w_k = -K [zhat_k, deta_(k-1)]: the hover states and the phase rebuilt from the
    # means and the controller's account of the last input, the integrals exact
    Kz, Ke = d.K[:, :nz], d.K[:, nz:]
    Kmean = Kz[:, MEAN_STATES]
    Wz = np.zeros((5, n))  # w_k as a function of s_k
    Wz[:, iy] = -Kmean @ d.Rm
    Wz[:, iv] = -Kmean @ d.Rv
    Wz[:, I_INT] = -Kz[:, I_INT]
    Wz[:, ie] = -Ke
    Vp = Gp @ Wz  # the plant's input over cycle k
    Vp[:, ie] += H
    Vd = Gd @ Wz  # the controller's account of it
    Vd[:, ie] += H
    L = np.zeros((n, n))
    L[iz] = plant.Ad @ np.eye(nz, n) + plant.Bd @ Vp
    L[ie] = E @ Wz
    L[iy] = plant.M0[MEAN_STATES] @ np.eye(nz, n) + plant.M1[MEAN_STATES] @ Vp
    L[iv] = Vd
    return L


def spectral_radius(M: np.ndarray, drop_phase: bool = False) -> float:
    """Largest |eigenvalue| of a loop matrix from :func:`implemented_loop`. ``drop_phase``:
    leave out the phase and its cycle mean, a neutral integrator of the differential frequency
    (eigenvalue 1) when neither the plant nor the design has phase loads."""
    if drop_phase:
        ph = [I_PHASE, N_Z + 2 + MEAN_STATES.index(I_PHASE)]
        keep = [i for i in range(M.shape[0]) if i not in ph]
        M = M[np.ix_(keep, keep)]
    return float(np.max(np.abs(np.linalg.eigvals(M))))
