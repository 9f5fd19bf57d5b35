"""The per-wingbeat controller: the paper's 5-DOF structure (Sec. VII, Fig. 5), redesigned.

Errors of the cycle-averaged states give desired cycle-averaged forces and moments
``[Fx, Fz, Mx, My, Mz]`` (no side-force command); the heading turns toward the next waypoint by
rotating about body x; fore/aft and lateral translation use the attitude (tilting body x turns
the lift). Allocation by the range-scaled pseudoinverse of the control effectiveness
(:mod:`flapcli.control.allocation`); the trim frequency is added to the frequency increments.

Gains: discrete-time LQR at the wingbeat period on the cycle-averaged linear hover model with
the truth model's stability derivatives (:func:`flapcli.analysis.hover_model`), augmented with

* integrals of the position errors (the truth model is not the design model), and
* the phase difference between the wings, ``theta = int (omega_R - omega_L) dt``.

Why the phase: differential frequency (the yaw input) desynchronises the wings, and out of
phase their drag no longer cancels; the body rolls at the wingbeat and this rectifies into a
persistent yaw moment ``c_theta theta`` that the cycle averages do not contain (docs/model.md, Sec. 12).
Measured on the truth model (:func:`flapcli.identify.phase_yaw_derivative`), c_theta is about
+8.6e-7 N m/rad for Table 2, against the direct effect b = dMz/d(omega_R - omega_L) =
-1.4e-8 N m s/rad: after two wingbeats the phase, not the frequency, is the yaw actuator, and
of the opposite sign. A design without it (on the averaged model alone the phase is not even
controllable: ``Izz r - b theta - S_rr phi_z - S_rv Y`` is conserved) is unstable on the truth
model from round-off. So the design model carries ``theta' = nu`` and ``Mz = c_theta theta +
b nu`` with the differential frequency ``nu`` as the fifth command; like the paper's B_A2 bias
history, the phase is a history term of the yaw moment.

Feedback uses the state averaged over the asking wing's last cycle (sampled states would read
the periodic hover orbit as an error), predicted half a cycle ahead with the discrete model.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy import linalg

from ..aero.quasi_steady import QuasiSteadyConstants
from ..analysis import hover_model, stability_for_model
from ..averaging import (
    OperatingPoint,
    control_matrices_closed,
    hover_frequency,
    total_average_closed,
)
from ..dynamics import quat_to_euler, rotation
from .allocation import Allocator, persistent_matrix
from .base import RIGHT, CycleContext, WingCommand
from .reference import Trajectory

COMMANDS = ("Fx", "Fz", "Mx", "My", "nu")  # nu = omega_R - omega_L (rad/s)
COMMAND_ROWS = (0, 2, 3, 4, 5)
N_X = 16  # 12 hover states + 3 position integrals + wing phase difference

#: Bryson scales: largest acceptable state error and command (SI).
DEFAULT_WEIGHTS = {
    "position": 1.0e-3,
    "velocity": 1.0e-2,
    "heading": math.radians(3.0),
    "tilt": math.radians(3.0),
    "rate": 3.0,
    "integral": 2.0e-3,
    "phase": 0.3,
    "Fx": 1.0e-4,
    "Fz": 3.0e-5,
    "Mx": 3.0e-8,
    "My": 1.5e-8,
    "nu": 2.0,
}


def _quat_mul(a, b):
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
    """Small rotation vector (rad, body axes) taking the commanded attitude to ``q``."""
    qc_inv = np.array([q_cmd[0], -q_cmd[1], -q_cmd[2], -q_cmd[3]])
    e = _quat_mul(qc_inv, q)
    if e[0] < 0:
        e = -e
    return 2.0 * e[1:4]


def discrete_lqr(A, B, Q, R, T):
    """ZOH discretisation at period T and the discrete LQR gain (u = -K x)."""
    n, m = B.shape
    M = np.zeros((n + m, n + m))
    M[:n, :n] = A
    M[:n, n:] = B
    E = linalg.expm(M * T)
    Ad, Bd = E[:n, :n], E[:n, n:]
    P = linalg.solve_discrete_are(Ad, Bd, Q, R)
    K = np.linalg.solve(R + Bd.T @ P @ Bd, Bd.T @ P @ Ad)
    return Ad, Bd, K


@dataclass
class WingbeatController:
    """Per-wingbeat LQR + pseudoinverse allocation (see module docstring).

    Built by :meth:`from_mission`; called by the simulator once per wing cycle.
    """

    vehicle: object
    trajectory: Trajectory
    allocation: str = "hover"
    weights: dict = field(default_factory=lambda: dict(DEFAULT_WEIGHTS))
    integral: bool = True
    phase_wrench: np.ndarray | None = None  # d(wrench)/d(theta) (6,), flapcli.identify
    model: str = "truth"  # the aerodynamic model flown: its stability derivatives design the loop

    def __post_init__(self):
        v = self.vehicle
        self.k = QuasiSteadyConstants.from_vehicle(v)
        self.omega0 = hover_frequency(v, self.k)
        self.T = 2 * math.pi / self.omega0
        B1, B2 = control_matrices_closed(self.k, OperatingPoint.hover(self.omega0), "realizable")
        self.B1_hover, self.B2_hover = B1, B2
        lim = v.limits
        d_max = lim.delta_max_fraction * self.omega0
        lo, hi = lim.omega_bounds(self.omega0)
        self.lower = np.array(
            [-d_max, -d_max, lo - self.omega0, lo - self.omega0, -lim.eta_max, -lim.eta_max]
        )
        self.upper = np.array([d_max, d_max, hi - self.omega0, hi - self.omega0, lim.eta_max, lim.eta_max])
        self.u_trim = self._solve_trim(persistent_matrix(B1, B2))
        self.allocator_hover = Allocator(
            persistent_matrix(B1, B2), self.lower - self.u_trim, self.upper - self.u_trim
        )
        # design model
        stab = stability_for_model(v, self.model)
        self.S = stab.matrix
        self.inertia = v.inertia_diag
        sel = np.zeros((6, 5))
        for j, r in enumerate(COMMAND_ROWS):
            sel[r, j] = 1.0
        hm = hover_model(v, sel, stab, COMMANDS)
        self.b_yaw = B1[5, 2]  # dMz/d(omega_R - omega_L), N m s/rad
        A = np.zeros((N_X, N_X))
        B = np.zeros((N_X, 5))
        A[:12, :12] = hm.A
        B[:12] = hm.B
        B[:12, 4] = hm.B[:12, 4] * self.b_yaw  # direct yaw moment of nu
        pw = np.zeros(6) if self.phase_wrench is None else np.asarray(self.phase_wrench, float)
        self.phase_yaw = float(pw[5])
        A[:12, 15] = hover_model(v, pw[:, None], stab).B[:12, 0]  # rectified loads of the phase
        B[15, 4] = 1.0  # theta' = nu
        A[12:15, 0:3] = np.eye(3)
        w = self.weights
        qd = (
            [w["position"]] * 3
            + [w["velocity"]] * 3
            + [w["heading"], w["tilt"], w["tilt"]]
            + [w["rate"]] * 3
            + [w["integral"]] * 3
            + [w["phase"]]
        )
        Q = np.diag(1.0 / np.square(qd))
        R = np.diag([1.0 / w[c] ** 2 for c in COMMANDS])
        # on a model without the rectified yaw (c_theta ~ 0) the phase is not controllable
        with_phase = abs(self.phase_yaw) > 1e-3 * abs(self.b_yaw) * self.omega0
        keep = list(range(12)) + (list(range(12, 15)) if self.integral else []) + ([15] if with_phase else [])
        A, B, Q = A[np.ix_(keep, keep)], B[keep], Q[np.ix_(keep, keep)]
        Ad, Bd, K = discrete_lqr(A, B, Q, R, self.T)
        Ah, Bh, _ = discrete_lqr(A, B, Q, R, 0.5 * self.T)
        ix = np.ix_(keep, keep)
        self.Ah, self.Bh = np.eye(N_X), np.zeros((N_X, 5))
        self.Ah[ix], self.Bh[keep] = Ah, Bh
        self.Ad, self.Bd, self.K = np.eye(N_X), np.zeros((N_X, 5)), np.zeros((5, N_X))
        self.Ad[ix], self.Bd[keep], self.K[:, keep] = Ad, Bd, K
        cl = np.abs(np.linalg.eigvals(Ad - Bd @ K))  # the designed states only
        self.closed_loop_radius = float(cl.max())
        # running controller state
        self.integral_state = np.zeros(3)
        self.t_last = 0.0
        self.w_prev = np.zeros(5)
        self.wing_clock = {}  # side -> (t_start, index, omega)
        self.last = {}
        self.u = self.u_trim.copy()
        self.log_times: list[float] = []

    def _solve_trim(self, P: np.ndarray) -> np.ndarray:
        """Inputs that hold the actual vehicle in hover on the averaged model: mean wrench
        [m g, 0, 0, 0, 0, 0] with the bias held (Newton on the closed forms; a wing root off
        the CG's z, for one, needs a bias to cancel its persistent pitching moment)."""
        u = np.zeros(6)
        rows = [0, 2, 3, 4, 5]
        scale = np.maximum(np.abs(self.lower), np.abs(self.upper))
        Pinv = scale[:, None] * np.linalg.pinv(P[rows] * scale[None, :])
        target = np.array([self.vehicle.weight, 0, 0, 0, 0, 0])
        for _ in range(20):
            op = OperatingPoint(self.omega0 + u[2], self.omega0 + u[3], u[0], u[1], u[4], u[5], u[4], u[5])
            r = target - total_average_closed(self.k, op, "realizable")
            if np.all(np.abs(r[rows]) <= 1e-12 * np.array([1, 1, 1e-2, 1e-2, 1e-2]) * target[0]):
                break
            u = np.clip(u + Pinv @ r[rows], self.lower, self.upper)
        return u

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_spec(cls, spec, mission, identified: dict | None = None) -> WingbeatController:
        """Build from its spec (:class:`flapcli.control.specs.WingbeatSpec`) and the mission;
        ``identified["phase_wrench"]`` from :mod:`flapcli.identify`."""
        phase_wrench = (identified or {}).get("phase_wrench")
        from dataclasses import asdict

        w = dict(DEFAULT_WEIGHTS)
        w.update(asdict(spec.weights))
        traj = Trajectory.from_waypoints(mission.waypoints, math.radians(mission.initial.attitude_deg[0]))
        pw = np.zeros(6) if phase_wrench is None else np.array(phase_wrench, float)
        if spec.phase_yaw is not None:
            pw[5] = float(spec.phase_yaw)
        return cls(
            mission.vehicle,
            traj,
            spec.allocation,
            w,
            integral=spec.feedback.integral,
            phase_wrench=pw,
            model=mission.settings.model,
        )

    # ------------------------------------------------------------------ reference
    def reference(self, t: float):
        """Commanded position, velocity, acceleration (inertial) and attitude quaternion."""
        p, v, a = self.trajectory.state(t)
        psi, _, _ = self.trajectory.heading(t)
        g = self.vehicle.gravity
        q_h = np.array([math.cos(0.5 * psi), math.sin(0.5 * psi), 0.0, 0.0])
        Rc = rotation(q_h)
        a_h = Rc.T @ a
        # tilts that turn the lift into the commanded horizontal acceleration
        tilt_y = -a_h[2] / g  # dw/dt = -g phi_y
        tilt_z = a_h[1] / g  # dv/dt = +g phi_z
        q_tilt = np.array([1.0, 0.0, 0.5 * tilt_y, 0.5 * tilt_z])
        q_cmd = _quat_mul(q_h, q_tilt / math.sqrt(q_tilt @ q_tilt))
        return p, v, a, q_cmd, Rc

    # ------------------------------------------------------------------ control law
    def _phase_difference(self, t: float) -> float:
        """Wing phase difference right minus left (rad of wingbeat phase) at time t."""
        ph = {}
        for side, (ts, idx, om) in self.wing_clock.items():
            ph[side] = 2 * math.pi * idx + om * (t - ts)
        if len(ph) < 2:
            return 0.0
        return ph[1] - ph[-1]

    def _allocate(self, wrench: np.ndarray):
        """Inputs for a desired wrench increment about trim.

        ``hover``: the pseudoinverse of the hover matrices (the paper). ``scheduled``: a Newton
        step about the current operating point, ``u = u_cur + B(op)^+ (w_des - dG(op))``, with
        ``dG(op)`` the closed-form cycle average at the current inputs (held: eta_prev = eta)
        minus trim, and ``B(op)`` re-evaluated there (every eighth wingbeat)."""
        if self.allocation != "scheduled" or not self.last:
            du, s1, s2 = self.allocator_hover.allocate(wrench)
            return self.u_trim + du, s1, s2
        u = self.u
        op = OperatingPoint(self.omega0 + u[2], self.omega0 + u[3], u[0], u[1], u[4], u[5], u[4], u[5])
        self._sched_count = getattr(self, "_sched_count", 0) + 1
        if self._sched_count % 8 == 1 or not hasattr(self, "_B_sched"):
            B1, B2 = control_matrices_closed(self.k, op, "realizable")
            self._B_sched = persistent_matrix(B1, B2)
        dG = total_average_closed(self.k, op, "realizable")
        dG[0] -= self.vehicle.weight
        alloc = Allocator(self._B_sched, self.lower - u, self.upper - u)
        du, s1, s2 = alloc.allocate(wrench - dG)
        return np.minimum(np.maximum(u + du, self.lower), self.upper), s1, s2

    def command(self, ctx: CycleContext) -> WingCommand:
        t = ctx.t
        i = 0 if ctx.side == RIGHT else 1
        if self.last and t - self.last["t"] < 0.5 * self.T and ctx.side != self.last["side"]:
            # one control computation per wingbeat serves both wings: the wing that starts
            # second (within half a cycle) takes its share of the first one's (computing again
            # at each wing's own start would hand each wing half of a different solution once
            # the wings desynchronise, and that alternation is unstable)
            u = self.u
            cmd = WingCommand(omega=self.omega0 + u[2 + i], delta=u[i], eta=u[4 + i])
            self.wing_clock[ctx.side] = (t, ctx.cycle_index, cmd.omega)
            return cmd
        prev_clock = self.wing_clock.get(ctx.side)
        if prev_clock is not None:
            self.wing_clock[ctx.side] = (t, ctx.cycle_index, prev_clock[2])
        if ctx.mean_state is None:
            # first wingbeat: no cycle mean yet, and the instantaneous state carries the
            # periodic orbit (a sampled state would read it as an error): hold trim
            self.last = {
                "t": t,
                "wrench": np.zeros(6),
                "s1": 1.0,
                "s2": 1.0,
                "phase": 0.0,
                "Mz_total": 0.0,
                "side": ctx.side,
            }
            self.u = self.u_trim.copy()
            self.t_last = t
            self.wing_clock[ctx.side] = (t, ctx.cycle_index, self.omega0)
            u = self.u
            return WingCommand(omega=self.omega0 + u[2 + i], delta=u[i], eta=u[4 + i])
        x_meas = ctx.mean_state.copy()
        t_meas = t - 0.5 * self.T
        q = x_meas[6:10] / np.linalg.norm(x_meas[6:10])
        p_c, v_c, a_c, q_c, Rc = self.reference(t_meas)
        R = rotation(q)
        e = np.zeros(N_X)
        e[0:3] = Rc.T @ (x_meas[0:3] - p_c)
        e[3:6] = x_meas[3:6] - R.T @ v_c
        e[6:9] = attitude_error(q, q_c)
        _, psi_dot, _ = self.trajectory.heading(t_meas)
        e[9:12] = x_meas[10:13]
        e[9] -= psi_dot  # commanded heading rate (about body x at small tilt)
        if self.integral and t > self.t_last:
            self.integral_state += e[0:3] * (t - self.t_last)
            np.clip(self.integral_state, -0.05, 0.05, out=self.integral_state)
        self.t_last = t
        e[12:15] = self.integral_state
        phase = self._phase_difference(t)
        e[15] = phase
        # the cycle mean stands for the middle of the last cycle: predict it half a cycle ahead,
        # to the start of the cycle the command is held for (where the ZOH design samples)
        e = self.Ah @ e + self.Bh @ self.w_prev
        w5 = -self.K @ e
        self.w_prev = w5.copy()
        # feedforward of the commanded vertical acceleration
        _, _, a_n, _, _ = self.reference(t + 0.5 * self.T)
        _, psi_dot_n, psi_acc_n = self.trajectory.heading(t + 0.5 * self.T)
        wrench = np.zeros(6)
        wrench[list(COMMAND_ROWS)] = w5
        wrench[5] = self.b_yaw * w5[4]  # the allocation's Mz row yields omega_R - omega_L = nu
        wrench[0] += self.vehicle.mass * a_n[0]
        # heading feedforward: overcome the flapping counter-torque and accelerate the turn
        wrench[3] += self.inertia[0] * psi_acc_n - self.S[3, 3] * psi_dot_n
        u, s1, s2 = self._allocate(wrench)
        self.u = u
        self.last = {
            "t": t,
            "wrench": wrench,
            "s1": s1,
            "s2": s2,
            "phase": phase,
            "side": ctx.side,
            "Mz_total": self.b_yaw * w5[4] + self.phase_yaw * phase,
        }
        cmd = WingCommand(omega=self.omega0 + u[2 + i], delta=u[i], eta=u[4 + i])
        # the wing clock uses the new frequency from now on
        self.wing_clock[ctx.side] = (t, ctx.cycle_index, cmd.omega)
        return cmd

    def info(self, side: int) -> dict:
        """What the last control computation did (added to the cycle's record)."""
        if not self.last:
            return {}
        w = self.last["wrench"]
        return {
            "Fx_des": w[0],
            "Fy_des": w[1],
            "Fz_des": w[2],
            "Mx_des": w[3],
            "My_des": w[4],
            "Mz_des": self.last["Mz_total"],
            "Mz_frequency": w[5],
            "saturation_primary": self.last["s1"],
            "saturation_secondary": self.last["s2"],
            "phase_difference_rad": self.last["phase"],
        }

    # ------------------------------------------------------------------ reporting
    def summary(self, res) -> dict:
        """Tracking metrics (and the commanded time histories, set on ``res.commanded``)."""
        t = res.t
        ref = [self.reference(ti) for ti in t]
        pc = np.array([r[0] for r in ref])
        qc = np.array([r[3] for r in ref])
        ec = np.rad2deg(quat_to_euler(qc))
        res.commanded = {
            "X_cmd": pc[:, 0],
            "Y_cmd": pc[:, 1],
            "Z_cmd": pc[:, 2],
            "roll_cmd_deg": ec[:, 0],
            "pitch_cmd_deg": ec[:, 1],
            "yaw_cmd_deg": ec[:, 2],
        }
        err = np.linalg.norm(res.position - pc, axis=1)
        final_target = self.trajectory.points[-1]
        att_err = []
        for c in res.cycles:
            if c.side != RIGHT or c.mean_state is None:
                continue
            ms = c.mean_state
            qm = ms[6:10] / np.linalg.norm(ms[6:10])
            tm = c.t_start + 0.5 * c.period
            att_err.append(np.linalg.norm(attitude_error(qm, self.reference(tm)[3])))
        first = [c.omega for c in res.cycles if c.t_start < 1.0]
        return {
            "rms_position_error_m": float(np.sqrt(np.mean(err**2))),
            "max_position_error_m": float(err.max()),
            "final_position_error_m": float(np.linalg.norm(res.position[-1] - final_target)),
            "trim_frequency_hz": float(np.mean(first) / (2 * math.pi)) if first else math.nan,
            "max_abs_bias_deg": float(max(abs(math.degrees(c.eta)) for c in res.cycles)),
            "max_attitude_error_deg": float(math.degrees(max(att_err))) if att_err else math.nan,
            "allocation": self.allocation,
            "closed_loop_spectral_radius": self.closed_loop_radius,
        }
