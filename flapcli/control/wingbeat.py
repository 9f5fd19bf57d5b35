"""The per-wingbeat controller: the paper's 5-DOF structure (Sec. VII, Fig. 5), redesigned.

Errors of the cycle-averaged states give desired cycle-averaged forces and moments
``[Fx, Fz, Mx, My]`` and a differential frequency (no side-force command); the heading turns
toward the next waypoint by rotating about body x; fore/aft and lateral translation come from
tilting the body (the lift turns with body x), the split cycle's direct fore/aft force being
expensive in the design so that it only trims what the tilt leaves. Allocation by the
range-scaled pseudoinverse of the control effectiveness (:mod:`flapcli.control.allocation`);
the trim inputs are added.

Gains, reconstruction of the state at the start of a cycle and the loop's spectral radius:
:mod:`flapcli.control.design`. The design model is the flown model (default: its stability
derivatives, wing-phase loads, effectiveness and trim identified on its periodic orbit,
:mod:`flapcli.identify`) or the simplified model alone (``design_model: quasi_steady`` or
``averaged``: closed forms, no stability derivatives, and the wing-phase loads the same model
makes on a free body, :mod:`flapcli.rocking`: the paper's robustness experiment).

Why the phase: differential frequency (the yaw input) desynchronises the wings, and out of
phase their drag no longer cancels; the body rolls at the wingbeat and this rectifies into a
persistent yaw moment (and side force) ``c_theta theta`` that the cycle averages do not contain.
For Table 2, c_theta is about +8.7e-7 N m/rad against the direct effect dMz/d(omega_R -
omega_L) = -1.4e-8 N m s/rad: after two wingbeats the phase, not the frequency, is the yaw
actuator, and of the opposite sign. So the design model carries ``theta' = nu`` and the loads
of theta, with the differential frequency ``nu`` as the fifth command (on a model without the
phase loads the phase is not controllable and is left out).

Reference (:meth:`WingbeatController.reference`): minimum-jerk position and heading
(:mod:`flapcli.control.reference`; heading turns paced by the rolling-moment authority) and the
attitude that points the lift along what the commanded acceleration and the design model's
loads at the commanded velocity and rate need; the thrust, the moments of the commanded rotation
and of those loads, and the side effects of the commanded inputs are fed forward.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass, field, replace

import numpy as np

from .. import rocking
from ..analysis import StabilityDerivatives
from ..averaging import (
    OperatingPoint,
    control_matrices_closed,
    total_average_closed,
)
from ..dynamics import attitude_error, quat_to_euler, rotation
from . import design as lin
from . import lawkernel as lk
from .allocation import Allocator, command_matrix, persistent_matrix
from .base import LEFT, RIGHT, CycleContext, PlainInfo, WingCommand
from .health import DEFAULT_TOLERANCE
from .reference import TrackingObserver, Trajectory
from .refkernel import attitude_command, attitude_commands
from .sensors import filter_gain
from .trim import hover_trim

COMMANDS = lin.COMMANDS
COMMAND_ROWS = lin.COMMAND_ROWS
_COMMAND_INDEX = np.array(COMMAND_ROWS)  # the same rows as an index array (no list to convert)
INTEGRAL_LIMIT = 0.05  # m s: anti-windup bound of each position integral
TURN_AUTHORITY = 0.2  # share of the rolling-moment authority a heading turn may use
# designs on the simplified model (design_model quasi_steady or averaged), which has no flapping
# counter-torque: the largest heading rate, as a multiple of the body-rate error scale of the
# design (1.16 rad/s for Table 2), the heading integral's time, as a multiple of the attitude
# time scale (45 ms for Table 2), and its anti-windup bound (rad of heading error times that time)
QS_TURN_RATE = 1.0
QS_HEADING_INTEGRAL = 0.5
# margins of a design on the simplified model for what that model has not (the loads of the
# flow's angle to the wing: docs/guides/controller-design-models.md, "Across the test fleet"):
# attitude time scales at least this many times 1/z, with z the right-half-plane zero of the
# phase channel (the phase's yaw moment over the differential frequency's, both the design
# model's), and the phase loop this many wingbeats (the flown design's: 4)
QS_ZERO_RATIO = 2.0
QS_PHASE_WINGBEATS = 8.0
HEADING_INTEGRAL_LIMIT = 0.5
# rad: the heading error a design for a symmetric vehicle leaves to the proportional loop (its
# own flights stay within a few tenths of a degree; an unknown imbalance is integrated beyond it)
HEADING_DEADBAND = math.radians(0.5)
PHASE_REF_LIMIT = 0.3  # rad: the phase the reference may ask for (its loads are identified at 0.05)
# the disturbance observer (feedback.disturbance_observer): the share of a wingbeat's residual
# taken into the estimate [Fx, Fy, Fz, Mx, My, Mz] (paper mission, measured: 0.5 on the force
# and the moments about x and y together made the wingbeat frequency alternate on a vehicle 10 %
# lighter than its design), and its bounds (force: share of the weight; moments: share of the
# moment authority about x and y; about z, what the phase reference may make).
# The moment about z is cancelled through the phase reference, i.e. through the phase channel
# and its right-half-plane zero at |phase_yaw / b_yaw| (62 rad/s for Table 2, 11 rad/s for a
# 397 Hz vehicle of the test fleet): its first residual is taken whole, so that a moment present
# from the start is met within two wingbeats, where the phase channel can follow that step (a
# share of at most OBSERVER_Z_FIRST times the zero times the wingbeat period: 1 for Table 2,
# 0.054 at 397 Hz, where a whole first residual, a kick read as a moment, threw the phase off by
# radians within four wingbeats); after it the estimate moves with a bandwidth of
# OBSERVER_Z_BANDWIDTH times that zero, at most the share OBSERVER_GAIN[5] a wingbeat. Measured:
# on the paper mission, shares of 1/n down to 0.5 (the earlier schedule) read the phase moment's
# lag behind the phase, while the phase moves fast, as more moment (0.25-0.27 rad of phase
# reference where 0.19 cancels a left chord 3 % short) and overshot; on the 397 Hz vehicle a
# steady share of 0.05 a wingbeat (20 rad/s, above its zero) made the frequency alternate and the
# hover diverge, 0.01 (4 rad/s) held it
OBSERVER_GAIN = (0.2, 0.2, 0.2, 0.2, 0.2, 0.05)
OBSERVER_Z_BANDWIDTH = 0.1
OBSERVER_Z_FIRST = 2.0
OBSERVER_FORCE_LIMIT = 0.5
OBSERVER_MOMENT_LIMIT = 1.0
# with noisy rate readings (sensors: rate_noise), the rate means fed back are blended with their
# prediction from the cycle before (the state rebuilt then and the input flown): the rate change
# per wingbeat the design model does not predict, as a share of the design's rate scale (paper
# vehicle: 0.023 rad/s against 5 deg/s of noise, a weight of 0.33 on the reading). Measured on the
# paper mission with that noise and a rate scale 0.6 of the tilt's pace: the limit-cycle ratio
# of the frequency's jitter fell from 0.0065 to 0.0027; with the default gains it reads 0.00197,
# the attitude error 1.38 deg
RATE_PROCESS = 0.05
#: the cycle means the observer compares with their prediction: body velocities and rates
OBSERVER_ROWS = (3, 4, 5, 9, 10, 11)
#: what :meth:`WingbeatController.info` reports of a control computation, in the order of the
#: compiled law's ``info`` slots (:data:`flapcli.control.lawkernel.N_INFO`)
INFO_KEYS = (
    "Fx_des", "Fy_des", "Fz_des", "Mx_des", "My_des", "Mz_des", "Mz_frequency", "nu_des",
    "saturation_primary", "saturation_secondary", "saturated", "phase_difference_rad",
)  # fmt: skip


@dataclass(frozen=True)
class DesignModel:
    """What the linear design needs of an aerodynamic model: its stability derivatives (6x6),
    the persistent loads of a wing phase difference, d(wrench)/d(theta) (6,), and optionally
    the trim inputs and the persistent control effectiveness (6x6) identified on its periodic
    orbit (:mod:`flapcli.identify`); without them, the closed forms' trim and effectiveness."""

    name: str
    stability: np.ndarray = field(default_factory=lambda: np.zeros((6, 6)))
    phase_wrench: np.ndarray = field(default_factory=lambda: np.zeros(6))
    trim: np.ndarray | None = None  # inputs that hold it on its periodic orbit (else closed forms)
    effectiveness: np.ndarray | None = None  # persistent, on the orbit (else the closed forms')
    rocking: float = 0.0  # rad, peak to peak: the attitude's rocking within a wingbeat it predicts

    @classmethod
    def simplified(cls, name: str = "quasi_steady", vehicle=None) -> DesignModel:
        """The quasi-steady (or averaged) model: loads independent of body motion, so no
        stability derivatives (each wing's cycle mean does not depend on when the other wing
        flaps either). With ``vehicle``, the wing-phase loads of the same model on a free body
        (:func:`flapcli.rocking.phase_loads`: out of phase, the wings' drag rocks the body
        within the wingbeat, which changes their airspeed, and speed-squared loads rectify it),
        at the closed-form trim: the one load the yaw loop cannot do without
        (docs/guides/controller-design-models.md)."""
        if vehicle is None:
            return cls(name)
        hp = hover_trim(vehicle)
        u = np.asarray(hp.u, float)
        omega = hp.omega0 + 0.5 * (u[2] + u[3])  # unequal frequencies: identified at their mean
        cycles = rocking.held_cycles(omega, u)
        m, inertia = vehicle.mass, vehicle.inertia_diag
        stability = rocking.stability_derivatives(hp.k, m, inertia, cycles)
        stability[:3] = 0.0  # the moments only (docs/guides/controller-design-models.md)
        t, x, _ = rocking.rocking_orbit(hp.k, m, inertia, cycles)
        pw = rocking.phase_loads(hp.k, m, inertia, cycles)
        return cls(name, stability, pw, rocking=rocking.attitude_rocking(t, x))


def _known_wind(spec, mission) -> tuple:
    """The steady wind (inertial, m/s) the controller trims against: the mission's
    ``environment.wind`` unless ``controller.feedback.wind_trim`` is false (gusts and
    turbulence are never known to it)."""
    env = getattr(mission, "environment", None)
    if env is None or not getattr(spec.feedback, "wind_trim", True):
        return (0.0, 0.0, 0.0)
    return tuple(float(x) for x in env.wind)


def observer_on(spec) -> bool:
    """Whether the disturbance observer runs: ``controller.feedback.disturbance_observer``, by
    default on for the flown design model and off for the simplified ones (their margins,
    :meth:`WingbeatController._simplified_margins`, are tuned without it; a design model without
    the loads of the body's motion would read them as disturbances that change with the motion,
    docs/guides/robustness.md)."""
    on = getattr(spec.feedback, "disturbance_observer", None)
    return spec.design_model == "flown" if on is None else bool(on)


def _state_scalar(slot: int, doc: str) -> property:
    """A scalar of the controller's running state, held in the array the compiled law updates."""
    return property(
        lambda self: float(self._sc[slot]), lambda self, v: self._sc.__setitem__(slot, v), doc=doc
    )


def _state_view(name: str, doc: str) -> property:
    """An array of the controller's running state: a view of the array the compiled law updates
    (assigning writes into it, so that the law sees what is set)."""

    def set_(self, value) -> None:
        getattr(self, name)[:] = value

    return property(lambda self: getattr(self, name), set_, doc=doc + " (a view of the state)")


def _estimate_view(start: int, doc: str) -> property:
    """Three numbers of the disturbance observer's estimate, a view of the array the compiled
    law updates (assigning writes into it)."""

    def set_(self, value) -> None:
        self._est[start : start + 3] = value

    return property(lambda self: self._est[start : start + 3], set_, doc=doc + " (a view of the state)")


@dataclass
class WingbeatController:
    """Per-wingbeat LQR + pseudoinverse allocation (see module docstring).

    Built by :meth:`from_mission`; called by the simulator once per wing cycle. ``weights``
    overrides some of the vehicle-scaled Bryson scales (SI, :func:`~flapcli.control.design.
    default_weights`); ``design_model`` is the model the gains are designed on and ``plant``
    the model flown (used only to report the loop's spectral radius).
    """

    vehicle: object
    trajectory: Trajectory
    allocation: str = "hover"
    weights: dict | None = None
    integral: bool = True
    design_model: DesignModel = field(default_factory=DesignModel.simplified)
    plant: DesignModel | None = None
    tolerance: dict | None = None
    design_choice: str = "flown"
    wind: tuple = (0.0, 0.0, 0.0)
    observer: bool = False

    def __post_init__(self):
        v = self.vehicle
        self.inertia = v.inertia_diag
        hp = hover_trim(v)
        self.k, self.omega0 = hp.k, hp.omega0
        self.T = 2 * math.pi / self.omega0
        B2 = hp.B2
        self.lower, self.upper = hp.lower, hp.upper
        dm = self.design_model
        self.u_trim = hp.u if dm.trim is None else np.asarray(dm.trim, float)
        # the effectiveness the design and the allocation use: identified on the orbit, or the
        # closed forms; the one-wingbeat transient of a bias change (B_A2) from the closed forms
        P = hp.P if dm.effectiveness is None else np.asarray(dm.effectiveness, float)
        B1 = hp.B1 + (P - hp.P)
        # a trim at different wing frequencies (unequal wings; the closed forms have no other
        # persistent moment about z): on a model with wing-phase loads the wings are held, at
        # their mean frequency, at the phase whose yaw moment replaces the frequency
        # difference's; otherwise they would slip in phase and pass through antiphase
        self.theta_trim = 0.0
        nu_trim = float(self.u_trim[2] - self.u_trim[3])
        b_yaw, phase_yaw = float(B1[5, 2]), float(dm.phase_wrench[5])
        if abs(nu_trim) > 1e-9 * self.omega0 and abs(phase_yaw) > 1e-3 * abs(b_yaw) * self.omega0:
            self.theta_trim = b_yaw * nu_trim / phase_yaw
            self.u_trim = self.u_trim.copy()
            self.u_trim[2] = self.u_trim[3] = 0.5 * (self.u_trim[2] + self.u_trim[3])
        self.allocator_hover = Allocator(
            command_matrix(P), self.lower - self.u_trim, self.upper - self.u_trim
        )
        self.b_yaw = B1[5, 2]  # dMz/d(omega_R - omega_L), N m s/rad
        # the allocation as a linear map of the five commands [Fx, Fz, Mx, My, nu]
        self.N = self.allocator_hover._P
        self._side_map = P @ self.N  # the wrench the five commands make
        auth = lin.moment_authority(P, self.u_trim, self.lower, self.upper)
        margins = self._simplified_margins(B1)
        scaled = lin.default_weights(v, self.omega0, auth, dm.stability, margins)
        # the body-rate scale's share of the tilt scale over the attitude time (1/s): the
        # attitude time scale of the design is that share times tilt / rate
        rate_fraction = {**lin.DESIGN_DEFAULTS, **(margins or {})}["rate_fraction"]
        self.weight_overrides = {k: float(x) for k, x in (self.weights or {}).items()}
        scaled.update(self.weight_overrides)
        self.weights = scaled
        # heading turns no faster than a share of the rolling-moment authority sustains against
        # the flapping counter-torque (a 41 Hz vehicle with long wings needs 2.9 s for 90 deg)
        m_turn = TURN_AUTHORITY * auth["Mx"]
        damping = max(-float(dm.stability[3, 3]), 0.0)
        max_rate = m_turn / damping if damping > 0 else math.inf
        self.heading_integral_time = math.inf
        if self.design_choice != "flown":
            # designed on the simplified model, which has no flapping counter-torque: turns no
            # faster than the body-rate error the design accepts, and integral action on the
            # heading against the load it does not know (docs/guides/controller-design-models.md)
            attitude_rate = self.weights["rate"] / rate_fraction
            max_rate = min(max_rate, QS_TURN_RATE * attitude_rate)
        # heading integral action on every design: a flown vehicle is never exactly the design
        # vehicle, and unequal wings held at a phase offset (to make the moment about z their
        # unequal lift needs) leave a steady rolling moment no trim of the design vehicle
        # contains (paper mission, nominal design, flown left chord -3 %: 7.8 deg of steady
        # heading error without it; on the asymmetric design vehicle itself, frequency trim:
        # 11.5 deg). On a design for a symmetric vehicle on the flown model, which has no such
        # moment of its own, only the heading error beyond HEADING_DEADBAND is integrated: the
        # flights it is designed for (heading errors of a tenth of a degree) stay as they were
        tau_att = rate_fraction * self.weights["tilt"] / self.weights["rate"]
        self.heading_integral_time = QS_HEADING_INTEGRAL * tau_att
        self.heading_deadband = 0.0
        if self.design_choice == "flown" and v.symmetric:
            self.heading_deadband = HEADING_DEADBAND
        self.trajectory = replace(
            self.trajectory,
            max_heading_rate=max_rate,
            max_heading_acc=m_turn / self.inertia[0] if m_turn > 0 else math.inf,
        )
        self.S = np.asarray(dm.stability, float)
        self.phase_yaw = float(dm.phase_wrench[5])
        A, B = lin.continuous_model(v, StabilityDerivatives(self.S), dm.phase_wrench)
        # on a model without the rectified yaw (c_theta ~ 0) the phase is not controllable
        with_phase = abs(self.phase_yaw) > 1e-3 * abs(self.b_yaw) * self.omega0
        self.lin = lin.design(A, B, self.T, B1, B2, self.N, self.weights, self.integral, with_phase)
        tr = self.trajectory
        self._turn = np.array([tr.turn_fraction, tr.max_heading_rate, tr.max_heading_acc])
        self._ref_out = np.empty(19)
        # the steady wind (inertial, m/s) the reference trims against: the design model's
        # loads at the velocity relative to the air (its stability derivatives' drag)
        self._wind = np.array(self.wind, dtype=float).reshape(3)
        self._rates_out = (np.empty(3), np.empty(3), np.empty(3), np.empty(3))
        self.K = self.lin.K
        self.designed_radius = self.lin.designed_radius
        pm = self.plant or dm
        Ap, Bp = lin.continuous_model(
            v, StabilityDerivatives(np.asarray(pm.stability, float)), pm.phase_wrench
        )
        B1p = hp.B1 if pm.effectiveness is None else hp.B1 + (np.asarray(pm.effectiveness, float) - hp.P)
        loop = lin.implemented_loop(lin.wingbeat(Ap, Bp, self.T), self.lin, B1p, B1, B2, self.N)
        plant_phase = abs(float(pm.phase_wrench[5])) > 1e-3 * abs(self.b_yaw) * self.omega0
        self.closed_loop_radius = lin.spectral_radius(loop, drop_phase=not (with_phase or plant_phase))
        self.U, self.W = lin.input_maps(B1, B2)
        # the disturbance observer: a constant unknown wrench d (body axes) enters the design
        # model as the commanded wrench does; over a cycle it moves the cycle means away from
        # their prediction (from the state rebuilt at the cycle's start and the input flown) by
        # (M0 Rv + M1) d: the rebuilt start missed it over the cycle before, the cycle's own
        # mean over the cycle itself. A force shows in the velocities' means, a moment in the
        # rates', so the six rows separate them
        beat = self.lin.beat
        mi = lin.MEAN_STATES
        self._obs_M0 = beat.M0[np.ix_(mi, mi)]
        self._obs_M1 = beat.M1[mi]
        J = (self._obs_M0 @ self.lin.Rv + self._obs_M1)[:, :6]
        self._obs_inv = np.linalg.pinv(J[list(OBSERVER_ROWS)])
        self._obs_limit = np.array(
            [OBSERVER_FORCE_LIMIT * v.weight] * 3
            + [OBSERVER_MOMENT_LIMIT * auth["Mx"], OBSERVER_MOMENT_LIMIT * auth["My"]]
            + [abs(self.phase_yaw) * PHASE_REF_LIMIT]
        )
        g = np.array(OBSERVER_GAIN, float)
        self._obs_first_z = 1.0
        if with_phase:
            zero = abs(self.phase_yaw / self.b_yaw)  # rad/s: the phase channel's right-half-plane zero
            g[5] = min(g[5], OBSERVER_Z_BANDWIDTH * zero * self.T)
            self._obs_first_z = min(1.0, OBSERVER_Z_FIRST * zero * self.T)
        self._obs_gain = g
        # the running state, in one array the compiled law (flapcli.control.lawkernel) updates in
        # place, its parts views of it (_bind_state): the estimates (_est: force N inertial,
        # leaned against in the reference; moment N m body, cancelled by the inputs), the position
        # integrals, the last cycle's plant input and input increments (feedback part), the cycle
        # means predicted for the next cycle (_pred), the scalars (_sc: the properties below name
        # them), the inputs u, what the last computation did (_info, for info()), the law's
        # parameters (_par)
        blocks = {"v_prev": lin.N_V, "pred": len(lin.MEAN_STATES), "info": lk.N_INFO, "par": lk.N_PAR}
        sizes = [blocks.get(n, 3 if n == "integ" else 6) for n in lk.STATE_BLOCKS]
        self._state, self._state_table = lk.pack([np.zeros(n) for n in sizes], float)
        self._bind_state()
        self._u[:] = self.u_trim
        self._info_dict: dict | None = None  # the same as a dict, once asked for
        self._last_t: float | None = None  # when the last computation ran (None: none yet)
        self._last_side = 0
        self.rate_noise = 0.0  # rad/s: the noise of the rates read (set by the sensors that read them)
        self._rate_gain: float | None = None
        self.force_log: list = []  # (t, force estimate in effect from t on)
        self._force_t: list = []  # the times of force_log
        self.wing_clock = {}  # side -> (t_start, index, omega)
        self.record: list | None = None  # (t, feedback input increments) per computation, if set
        self._ref_forces: dict = {}  # number of times -> the force rows of _reference_now
        self._near_key: tuple | None = None
        self._near: tuple = ()
        self._law_key: tuple | None = None  # (trajectory, lower, upper) of _law_args
        self._law_args: tuple = ()
        self._law_setup(with_phase)

    def _bind_state(self) -> None:
        """The running state's parts as views of the one array the compiled law updates."""
        (
            self._est, self._integ, self._v_prev, self._du_prev, self._pred, self._sc, self._u,
            self._info, self._par,
        ) = lk.views(self._state, self._state_table)  # fmt: skip

    def __setstate__(self, state: dict) -> None:
        # a copy (pickle, deepcopy) holds the running state's parts as arrays of their own: views again
        self.__dict__.update(state)
        self._bind_state()

    def _law_setup(self, with_phase: bool) -> None:
        """The compiled law's constant arguments (:func:`~flapcli.control.lawkernel.wingbeat_law`)."""
        par = self._par
        par[lk.P_T] = self.T
        par[lk.P_THETA_TRIM] = self.theta_trim
        par[lk.P_DEADBAND] = self.heading_deadband
        par[lk.P_HEADING_TIME] = self.heading_integral_time
        par[lk.P_HEADING_LIMIT] = HEADING_INTEGRAL_LIMIT
        par[lk.P_INTEGRAL_LIMIT] = INTEGRAL_LIMIT
        par[lk.P_OBS_FIRST_Z] = self._obs_first_z
        par[lk.P_PHASE_YAW] = self.phase_yaw
        par[lk.P_B_YAW] = self.b_yaw
        # the moment rows of the stability derivatives, and whether numpy's product reads them
        # with unit stride along a column (a Fortran-ordered matrix, as the identified ones are:
        # lawkernel.fused_rows sums those the way numpy does), so that the numbers are the same
        Sm = self.S[3:6]
        fortran = bool(Sm.strides[1] != Sm.itemsize and Sm.strides[0] == Sm.itemsize)
        al = self.allocator_hover
        c = np.ascontiguousarray
        k = {  # the law's constants by the names of lawkernel's blocks
            "Rm": c(self.lin.Rm), "Rv": c(self.lin.Rv), "K": c(self.K), "S_moment": c(Sm),
            "inertia": c(self.inertia, dtype=float), "obs_inv": c(self._obs_inv),
            "obs_gain": c(self._obs_gain), "obs_limit": c(self._obs_limit),
            "lower": c(al.lower, dtype=float), "upper": c(al.upper, dtype=float), "u_trim": c(self.u_trim),
            "P": c(al._P), "U": c(self.U), "W": c(self.W), "M0": c(self._obs_M0), "M1": c(self._obs_M1),
            "obs_rows": np.array(OBSERVER_ROWS, dtype=np.intp),
            "layout": np.array([lin.N_PHYS, lin.I_INT.start, lin.I_PHASE, lin.N_Z], dtype=np.intp),
            "index": al._index, "mean_rows": np.array(lin.MEAN_STATES, dtype=np.intp), "primary": al._primary,
        }  # fmt: skip
        first = ("Rm", "Rv", "K", "S_moment")  # law_wrench's arguments, moment_fortran after them
        rest = ("inertia", "obs_inv", "obs_gain", "obs_limit", "obs_rows", "layout")
        self._law_matrices = (*(k[n] for n in first), fortran, *(k[n] for n in rest))
        self._law_apply = tuple(k[n] for n in ("u_trim", "P", "index", "U", "W", "M0", "M1", "mean_rows"))
        # the same, packed for the hover law's one call (lawkernel.pack: fewer arguments to
        # dispatch; the floats again with the commanded flight's, _law_arguments)
        k["moment_fortran"] = np.array([int(fortran)], dtype=np.intp)
        self._law_floats = [k[n] for n in lk.FLOAT_BLOCKS]
        self._law_ints = lk.pack([k[n] for n in lk.INT_BLOCKS], np.intp)

    def _law_arguments(self) -> tuple:
        """The compiled law's arrays (:func:`~flapcli.control.lawkernel.wingbeat_law`): its floats
        (the commanded flight's arguments, the constants, the at-a-limit thresholds), integers,
        the running state and the table of all three, packed again when the trajectory or the
        limits are replaced."""
        key = self._law_key
        if (
            key is None
            or key[0] is not self.trajectory
            or key[1] is not self.lower
            or key[2] is not self.upper
        ):
            near = np.stack(self._near_limits())
            times, points, headings, turn, mass, gravity, S, c, PN, inertia_x, with_phase, limit, wind = (
                self._reference_arguments()
            )
            scalars = [mass, gravity, inertia_x, 1.0 if with_phase else 0.0, limit]
            ref = [times, points, headings, turn, S, c, PN, wind, scalars]
            cf, tf = lk.pack([*ref, *self._law_floats, near], float)
            ci, ti = self._law_ints
            self._law_args = (cf, ci, self._state, np.concatenate((tf, ti, self._state_table)))
            self._law_key = (self.trajectory, self.lower, self.upper)
        return self._law_args

    # the running state's scalars, kept in the array the compiled law updates
    theta_dist = _state_scalar(
        lk.SC_THETA, "rad: the phase offset whose yaw moment cancels moment_estimate[2]"
    )
    heading_state = _state_scalar(lk.SC_HEADING, "integral of the heading error (rad s)")
    t_last = _state_scalar(lk.SC_T_LAST, "s: when the last cycle mean ended")
    phase_last = _state_scalar(lk.SC_PHASE_LAST, "rad: the wing phase difference then")

    force_estimate = _estimate_view(0, "N, inertial: the disturbance force the reference leans against")
    # the running state's arrays (views of the array the compiled law updates; assigning writes into it)
    u = _state_view(
        "_u", "the inputs held over the cycle under way, [delta_R, delta_L, domega_R, domega_L, eta_R, eta_L]"
    )
    integral_state = _state_view("_integ", "m s, inertial: the position integrals")
    v_prev = _state_view("_v_prev", "plant input of the last cycle (feedback part)")
    du_prev = _state_view("_du_prev", "input increments of the last cycle (feedback part)")
    moment_estimate = _estimate_view(3, "N m, body: the disturbance moment the inputs cancel")

    @property
    def _obs_pred(self) -> np.ndarray | None:
        """The cycle means predicted for the cycle under way (None before the first prediction)."""
        return self._pred if self._sc[lk.SC_HAVE_PRED] else None

    @property
    def last(self) -> dict:
        """What the last control computation did ({} before the first)."""
        if self._last_t is None:
            return {}
        w = self._info.tolist()
        return {
            "t": self._last_t,
            "wrench": np.array(w[0:5] + [w[7]]),
            "s1": w[8],
            "s2": w[9],
            "phase": w[11],
            "side": self._last_side,
            "Mz_total": w[5],
            "saturated": w[10],
        }

    @property
    def phase_wrench(self) -> np.ndarray:
        return np.asarray(self.design_model.phase_wrench, float)

    @property
    def trim_frequency_hz(self) -> float:
        """The trim solve's hover frequency (Hz): the mean of the two wings' trim frequencies."""
        return float((self.omega0 + 0.5 * (self.u_trim[2] + self.u_trim[3])) / (2 * math.pi))

    # ------------------------------------------------------------------ construction
    def _simplified_margins(self, B1: np.ndarray) -> dict | None:
        """The design time scales (:data:`~flapcli.control.design.DESIGN_DEFAULTS` keys) of a design
        on the simplified model, which knows neither the vertical damping nor the pitch and yaw
        damping of the wings' lift: attitude loops no faster than :data:`QS_ZERO_RATIO` over the
        phase channel's right-half-plane zero (the differential frequency's direct moment about
        z, ``B1[5, 2]``, against its phase's, ``phase_wrench[5]``: at the light, small corner of
        the design box, 229 Hz, the zero is at 17.6 1/s, below the 22 1/s of a 45 ms loop), and
        the phase loop :data:`QS_PHASE_WINGBEATS` wingbeats long. None for the flown design, and
        for a simplified design without phase loads (flying the simplified model itself)."""
        b_yaw, phase_yaw = abs(float(B1[5, 2])), abs(float(self.design_model.phase_wrench[5]))
        if self.design_choice == "flown" or not (b_yaw > 0 and phase_yaw > 1e-3 * b_yaw * self.omega0):
            return None  # the flown design, or the simplified one flying the simplified model
        zero = phase_yaw / b_yaw  # 1/s
        return {
            # the phase, heading and rate scales of the flown design before it was made faster
            # for unknown moments about z (its observer is off on these designs)
            "phase": 0.2,
            "heading_deg": lin.DESIGN_DEFAULTS["tilt_deg"],
            "rate_fraction": 1.0,
            "phase_wingbeats": QS_PHASE_WINGBEATS,
            "attitude_time": max(lin.DESIGN_DEFAULTS["attitude_time"], QS_ZERO_RATIO / zero),
        }

    @classmethod
    def from_spec(
        cls, spec, mission, design_model: DesignModel | None = None, plant: DesignModel | None = None
    ) -> WingbeatController:
        """Build from its spec (:class:`flapcli.control.specs.WingbeatSpec`) and the mission;
        ``design_model`` designs the gains, ``plant`` is the model flown (both from
        :func:`flapcli.identify.design_wingbeat`; default the simplified model)."""
        traj = Trajectory.from_waypoints(mission.waypoints, math.radians(mission.initial.attitude_deg[0]))
        dm = design_model or DesignModel.simplified(mission.settings.model)
        if spec.phase_yaw is not None:
            pw = np.array(dm.phase_wrench, float)
            pw[5] = float(spec.phase_yaw)
            dm = replace(dm, phase_wrench=pw)
        return cls(
            mission.vehicle,
            traj,
            spec.allocation,
            spec.weights.overrides(),
            integral=spec.feedback.integral,
            design_model=dm,
            plant=plant,
            tolerance={
                "position": spec.tolerance.position,
                "attitude": spec.tolerance.attitude,
                "rocking": spec.tolerance.rocking,
            },
            design_choice=spec.design_model,
            wind=_known_wind(spec, mission),
            observer=observer_on(spec),
        )

    def hover_twin(self, integral_ratio: float = 1.0) -> WingbeatController:
        """The same controller holding a hover at the origin, with position integrals
        ``integral_ratio`` times the position time scale (faster than the default, so that a
        short flight settles: :func:`flapcli.identify.closed_loop_trim`)."""
        hover = Trajectory(np.zeros(1), np.zeros((1, 3)), np.zeros(1))
        w = dict(self.weight_overrides)
        t_pos = self.weights["position"] / self.weights["velocity"]
        w.setdefault("integral", self.weights["position"] * integral_ratio * t_pos)
        return WingbeatController(
            self.vehicle, hover, self.allocation, w, self.integral, self.design_model, self.plant
        )

    @property
    def position_time_scale(self) -> float:
        """tau_pos (s) of the design (:func:`~flapcli.control.design.default_weights`)."""
        return self.weights["position"] / self.weights["velocity"]

    # ------------------------------------------------------------------ reference
    def _attitude_command(self, t: float):
        """The commanded flight at t on the design model: position, velocity, acceleration
        (inertial), attitude quaternion, heading frame, the increment of the body-x force
        (thrust) and the wing phase difference it needs.

        The attitude points the lift along what the commanded acceleration needs plus the
        design model's loads at the commanded velocity and heading rate (drag, and the rates'
        and phase's loads); the phase is the one whose yaw moment cancels the design model's
        yaw moment at that velocity and rate (a body-velocity yaw, the phase is the yaw
        actuator). Tilting the body, not the split cycle, makes the horizontal force."""
        out = self._ref_out
        attitude_command(t, *self._reference_arguments(), self._force_at(t), out)
        psi = out[13]
        Rc = rotation(np.array([math.cos(0.5 * psi), math.sin(0.5 * psi), 0.0, 0.0]))
        return out[0:3].copy(), out[3:6].copy(), out[6:9].copy(), out[9:13].copy(), Rc, out[14], out[15]

    def _reference_at(self, *ts: float) -> np.ndarray:
        """:func:`~flapcli.control.refkernel.attitude_command` rows (19 numbers each) at the
        times ``ts`` (s), in one compiled call, with the force estimate in effect now."""
        ts_ = np.array(ts, dtype=float)
        return self._references(ts_, np.repeat(self.force_estimate[None, :], len(ts_), axis=0))

    def _reference_now(self, ts: tuple) -> np.ndarray:
        """:meth:`_reference_at` at the times ``ts`` (s), as the control law calls it once per
        wingbeat: the same compiled call, its arguments kept between wingbeats."""
        k = len(ts)
        forces = self._ref_forces.get(k)
        if forces is None:
            forces = self._ref_forces[k] = np.empty((k, 3))
        forces[:] = self.force_estimate
        out = np.empty((k, 19))
        attitude_commands(np.array(ts, dtype=float), *self._reference_arguments(), forces, out)
        return out

    def _near_limits(self) -> tuple[np.ndarray, np.ndarray]:
        """The inputs beyond which a command counts as at its limit (within 1e-9 of it),
        computed again only when the limits are replaced."""
        lo, hi = self.lower, self.upper
        key = self._near_key
        if key is None or key[0] is not lo or key[1] is not hi:
            self._near = (hi - 1e-9 * np.abs(hi), lo + 1e-9 * np.abs(lo))
            self._near_key = (lo, hi)
        return self._near

    def _force_at(self, t: float) -> np.ndarray:
        """The force estimate (N, inertial) the controller leaned against at time t (s)."""
        j = bisect.bisect_right(self._force_t, t) - 1
        return np.zeros(3) if j < 0 else self.force_log[j][1]

    def _forces_at(self, ts: np.ndarray) -> np.ndarray:
        """:meth:`_force_at` at each time of ``ts`` (k, 3)."""
        out = np.zeros((len(ts), 3))
        if self.force_log:
            t_log = np.array([x for x, _ in self.force_log])
            f_log = np.array([f for _, f in self.force_log])
            j = np.searchsorted(t_log, ts, side="right") - 1
            out[j >= 0] = f_log[j[j >= 0]]
        return out

    def _references(self, ts: np.ndarray, forces: np.ndarray | None = None) -> np.ndarray:
        """:meth:`_reference_at` for an array of times (s); ``forces`` (k, 3): the force
        estimates leaned against (default: those in effect at each time)."""
        if forces is None:
            forces = self._forces_at(ts)
        out = np.empty((len(ts), 19))
        attitude_commands(ts, *self._reference_arguments(), np.ascontiguousarray(forces, dtype=float), out)
        return out

    def _reference_arguments(self) -> tuple:
        """What :func:`~flapcli.control.refkernel.attitude_command` (and its array form) read
        besides the time, the force estimate and the output: the trajectory and the design
        model's loads."""
        tr = self.trajectory
        return (
            tr.times,
            tr.points,
            tr.headings,
            self._turn,
            self.vehicle.mass,
            self.vehicle.gravity,
            self.S,
            self.design_model.phase_wrench,
            self._side_map,
            float(self.inertia[0]),
            self.lin.with_phase,
            PHASE_REF_LIMIT,
            self._wind,
        )

    def reference(self, t: float):
        """Commanded position, velocity, acceleration (inertial), attitude quaternion and the
        heading frame (rotation about X)."""
        return self._attitude_command(t)[:5]

    # ------------------------------------------------------------------ control law
    def _phase_difference(self, t: float) -> float:
        """Wing phase difference right minus left (rad of wingbeat phase) at time t."""
        right, left = self.wing_clock.get(RIGHT), self.wing_clock.get(LEFT)
        if right is None or left is None:
            return 0.0
        return (2 * math.pi * right[1] + right[2] * (t - right[0])) - (
            2 * math.pi * left[1] + left[2] * (t - left[0])
        )

    def _allocate(self, wrench: np.ndarray):
        """Inputs for a desired wrench increment about trim.

        ``hover``: the pseudoinverse of the hover matrices (the paper). ``scheduled``: a Newton
        step about the current operating point, ``u = u_cur + B(op)^+ (w_des - dG(op))``, with
        ``dG(op)`` the closed-form cycle average at the current inputs (held: eta_prev = eta)
        minus trim, and ``B(op)`` re-evaluated there (every eighth wingbeat)."""
        if self.allocation != "scheduled" or self._last_t is None:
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
        dG[5] = u[2] - u[3]  # the fifth command is the differential frequency
        alloc = Allocator(command_matrix(self._B_sched), self.lower - u, self.upper - u)
        du, s1, s2 = alloc.allocate(wrench - dG)
        return np.minimum(np.maximum(u + du, self.lower), self.upper), s1, s2

    def _rate_filter_gain(self) -> float:
        """The weight of a noisy rate reading against the rates predicted from the last cycle
        (:func:`~flapcli.control.sensors.filter_gain`: process noise the share
        RATE_PROCESS of the design's rate scale per wingbeat, measurement noise the readings')."""
        if self._rate_gain is None:
            q = (RATE_PROCESS * self.weights["rate"]) ** 2
            self._rate_gain = filter_gain(q, self.rate_noise**2)
        return self._rate_gain

    def _hold(self, ctx: CycleContext, i: int) -> WingCommand:
        u = self._u
        omega = self.omega0 + u[2 + i]
        self.wing_clock[ctx.side] = (ctx.t, ctx.cycle_index, float(omega))  # (the same double)
        return WingCommand.of(omega, u[i], u[4 + i])

    def command(self, ctx: CycleContext) -> WingCommand:
        """The asking wing's command for its next cycle: once per wingbeat, from the cycle
        means of the wingbeat that ended (:func:`~flapcli.control.lawkernel.wingbeat_law`,
        compiled: the errors against the commanded flight, the disturbance observer, the rate
        blend, the integrals, the reconstruction of the state at the cycle's start, the gains,
        the feedforward and the allocation); the wing that starts second takes its share."""
        t = ctx.t
        i = 0 if ctx.side == RIGHT else 1
        last_t = self._last_t
        if last_t is not None and t - last_t < 0.5 * self.T and ctx.side != self._last_side:
            # one control computation per wingbeat serves both wings: the wing that starts
            # second (within half a cycle) takes its share of the first one's (computing again
            # at each wing's own start would hand each wing half of a different solution once
            # the wings desynchronise, and that alternation is unstable)
            return self._hold(ctx, i)
        prev_clock = self.wing_clock.get(ctx.side)
        if prev_clock is not None:
            self.wing_clock[ctx.side] = (t, ctx.cycle_index, prev_clock[2])
        self._last_side = ctx.side
        if ctx.mean_state is None:
            # first wingbeat: no cycle mean yet, and the instantaneous state carries the
            # periodic orbit (a sampled state would read it as an error): hold trim
            info = self._info
            info[:] = 0.0
            info[6] = self.b_yaw * 0.0
            info[8] = info[9] = 1.0
            self._info_dict = None
            self._last_t = t
            self._u[:] = self.u_trim
            self.t_last = t
            return self._hold(ctx, i)
        x_meas = np.ascontiguousarray(ctx.mean_state, dtype=float)
        phase = self._phase_difference(t)
        rate_on = self.rate_noise > 0
        if rate_on:
            self._par[lk.P_RATE_GAIN] = self._rate_filter_gain()
        if self.allocation != "scheduled" or last_t is None:
            lk.wingbeat_law(t, x_meas, phase, *self._law_arguments(), self.observer, self.integral, rate_on)
        else:
            near_hi, near_lo = self._near_limits()
            state = (self._est, self._integ, self._v_prev, self._du_prev, self._pred, self._sc)
            z, ff, wrench = np.empty(self.K.shape[1]), np.empty(6), np.empty(6)
            lk.law_wrench(
                t, x_meas, phase, *self._reference_arguments(), *self._law_matrices,
                self.observer, self.integral, rate_on, self._par, *state, z, ff, wrench, self._info,
            )  # fmt: skip
            u, s1, s2 = self._allocate(wrench)
            self._u[:] = u
            lk.law_apply(
                u, s1, s2, *self._law_apply, self.observer or rate_on, near_hi, near_lo,
                z, ff, self._v_prev, self._du_prev, self._pred, self._sc, self._info,
            )  # fmt: skip
        if self.observer:
            self.force_log.append((t, self._est[0:3].copy()))
            self._force_t.append(t)
        if self.record is not None:
            self.record.append((t, self._du_prev.copy()))
        self._info_dict = None
        self._last_t = t
        return self._hold(ctx, i)

    def info(self, side: int) -> dict:
        """What the last control computation did (added to the cycle's record)."""
        if self._last_t is None:
            return {}
        if self._info_dict is None:  # once per computation (both wings' records report it)
            self._info_dict = dict(zip(INFO_KEYS, self._info.tolist(), strict=True))
        return PlainInfo(self._info_dict)  # plain floats, the caller's own

    # ------------------------------------------------------------------ reporting
    def commanded(self, ts: np.ndarray) -> dict[str, np.ndarray]:
        """The commanded flight at the times ``ts`` (s): position ``X_cmd``, ``Y_cmd``,
        ``Z_cmd`` (m) and attitude ``roll_cmd_deg``, ``pitch_cmd_deg``, ``yaw_cmd_deg`` (Z-Y-X
        Euler angles, deg), each evaluated at its own time (one compiled call)."""
        ts = np.ascontiguousarray(ts, dtype=float)
        ref = self._references(ts)
        ec = np.rad2deg(quat_to_euler(ref[:, 9:13]))
        return {
            "X_cmd": ref[:, 0].copy(),
            "Y_cmd": ref[:, 1].copy(),
            "Z_cmd": ref[:, 2].copy(),
            "roll_cmd_deg": ec[:, 0],
            "pitch_cmd_deg": ec[:, 1],
            "yaw_cmd_deg": ec[:, 2],
        }

    def history_observer(self) -> TrackingObserver:
        """A fresh observer of a flight's recorded rows (the flight loop hands it every chunk),
        so that the tracking errors cover every recorded state even when the flight keeps only
        some of them in memory."""
        return TrackingObserver(self.trajectory)

    def summary(self, res) -> dict:
        """Tracking metrics (and the commanded time histories, set on ``res.commanded``): the
        position errors over every recorded state (``res.tracking`` when the loop observed
        them, else the kept history), the attitude error of the cycle means."""
        t = res.t
        res.commanded = self.commanded(t)
        tr = res.tracking
        if not tr or not tr.get("rows"):
            pc = np.stack([res.commanded[k] for k in ("X_cmd", "Y_cmd", "Z_cmd")], axis=1)
            err = np.linalg.norm(res.position - pc, axis=1)
            tr = {"rows": err.size, "sum_sq": float(err @ err), "max": float(err.max())}
        final_target = self.trajectory.points[-1]
        # the cycle means' attitude against the command at each cycle's middle (the commands
        # in one compiled call: the same kernel, with the force estimate in effect then)
        means = [c for c in res.cycles if c.side == RIGHT and c.mean_state is not None]
        q_cmd = self._references(np.array([c.t_start + 0.5 * c.period for c in means]))[:, 9:13]
        att_err = []
        for c, qc in zip(means, q_cmd, strict=True):
            ms = c.mean_state
            qm = ms[6:10] / np.linalg.norm(ms[6:10])
            att_err.append(np.linalg.norm(attitude_error(qm, qc)))
        first = [c.omega for c in res.cycles if c.t_start < 1.0]
        out = {
            "rms_position_error_m": math.sqrt(tr["sum_sq"] / tr["rows"]),
            "max_position_error_m": tr["max"],
            "final_position_error_m": float(np.linalg.norm(res.position[-1] - final_target)),
            "trim_frequency_hz": self.trim_frequency_hz,
            "mean_frequency_hz": float(np.mean(first) / (2 * math.pi)) if first else math.nan,
            "max_abs_bias_deg": float(max(abs(math.degrees(c.eta)) for c in res.cycles)),
            "max_attitude_error_deg": float(math.degrees(max(att_err))) if att_err else math.nan,
            "allocation": self.allocation,
            "design_model": self.design_choice,
            "closed_loop_spectral_radius": self.closed_loop_radius,
            "designed_spectral_radius": self.designed_radius,
        }
        out["tolerance"] = {**DEFAULT_TOLERANCE, **(self.tolerance or {})}  # SI: m, rad
        return out
