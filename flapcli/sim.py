"""The flight loop: wing oscillators, event-aligned RK4 on the 6-DOF, a controller per cycle.

Three pieces, kept apart: the simulator (:class:`Flight`, run by :func:`simulate`), its
result (:class:`FlightResult`, with :class:`CycleRecord` per wing cycle), and the exporters
(:mod:`flapcli.report.flight`). The loop is event driven: every stroke event of either wing
(upstroke end, mid-downstroke, cycle end) ends an interval of equal RK4 steps. The compiled
:func:`flapcli.dynamics.fly_events` runs through the events, records the history and checks the
stop rules; it comes back to Python only when a wing ends its cycle (the controller is asked
for that wing's next command), its buffer is full, or the flight stops.
"""

from __future__ import annotations

import gc
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from .aero.models import AERO_MODELS
from .aero.quasi_steady import QuasiSteadyConstants, hover_frequency
from .averaging import cycle_average_closed
from .control.base import LEFT, RIGHT, Controller, CycleContext, PlainInfo, WingCommand
from .control.health import RockingObserver
from .dynamics import (
    CY_CMD,
    CY_CUM0,
    CY_HAVE_MEAN,
    CY_MEAN,
    CY_START,
    CY_T0,
    CY_WIDTH,
    EV_CYCLE,
    EV_DONE,
    EV_FULL,
    EV_PAUSE,
    MODEL_AVERAGED,
    MODEL_TRUTH,
    KernelArgs,
    StateIndex,
    attitude_error,
    cycle_segments,
    fly_events,
    heading_tilt,
    initial_state,
    kernel_args,
    quat_from_euler,
    quat_multiply,
    quat_to_euler,
    quat_to_matrix,
    start_cycles,
    with_air,
    wrench_at,
)
from .environment import AirField, Environment, air_field
from .errors import stop_requested
from .geometry import gauss_legendre
from .kinematics import StrokeCycle
from .mission import InitialConditions, SimulationSettings  # noqa: F401 - re-exported
from .result import jsonable, short_repr
from .vehicle import Vehicle


# --------------------------------------------------------------------------- records
def _plain_dict(d: dict | None) -> dict:
    """``d`` with its numpy scalars as Python numbers (a new dict; {} for None)."""
    if type(d) is PlainInfo:  # plain numbers already, and the caller's own
        return d
    if not d:
        return {}
    return {k: v.item() if isinstance(v, np.generic) else v for k, v in d.items()}


@dataclass(slots=True)
class CycleRecord:
    """One wing cycle: the command held over it, and the means measured over it (SI, rad).

    Attributes
    ----------
    side : int
        +1 right wing, -1 left wing.
    index : int
        Cycle number of this wing (0 first).
    t_start : float
        Start of the cycle (s).
    omega, delta : float
        Commanded frequency and split cycle (rad/s).
    eta : float
        Bias command eta_i (rad); the cycle flies offset eta_(i-1) and dA = eta_i - eta_(i-1).
    offset, dA : float
        Bias offset (rad) and amplitude term of the second half-downstroke.
    complete : bool
        Whether the cycle ran to its end.
    mean_state : ndarray (13,) or None
        State averaged over the cycle.
    mean_wrench : ndarray (6,) or None
        Aerodynamic wrench averaged over the cycle (N, N m).
    mean_power : ndarray (2,) or None
        Both wings' flapping power and power into the air averaged over the cycle (W); None
        unless the flight flies the truth model.
    controller : dict
        What the controller reported for this cycle (plain floats).
    """

    side: int
    index: int
    t_start: float
    omega: float
    delta: float
    eta: float
    offset: float
    dA: float
    complete: bool = False
    mean_state: np.ndarray | None = None
    mean_wrench: np.ndarray | None = None
    mean_power: np.ndarray | None = None
    controller: dict = field(default_factory=dict)

    @property
    def period(self) -> float:
        """Commanded cycle duration 2 pi / omega (s); inf when the wing is stopped."""
        return 2 * math.pi / self.omega if self.omega > 0 else math.inf


@dataclass
class FlightResult:
    """Time histories and per-cycle records of one flight (SI; angles in rad).

    Attributes
    ----------
    t : ndarray (n,)
        Times (s) of the recorded states.
    states : ndarray (n, 13)
        States, in the order of :class:`flapcli.dynamics.StateIndex`.
    wing_phi : ndarray (n, 2)
        Stroke angles (rad) of the right and left wings.
    wrench : ndarray (n, 6)
        Body-frame aerodynamic forces and moments (N, N m).
    cycles : list of CycleRecord
        One record per wing cycle, in the order they started.
    status : str
        ``ok``, ``diverged`` or ``interrupted``; ``degraded`` once assessed
        (:func:`flapcli.fly_mission.fly`): finished, but with ``warnings``.
    reason : str
        Why the flight stopped early (empty when it did not).
    simulated_time, wall_time : float
        Seconds flown, and seconds of wall time the loop took.
    settings : SimulationSettings
        Numerics of the flight.
    commanded : dict
        Commanded time histories at ``t`` (``X_cmd`` ... in m, ``roll_cmd_deg`` ...), filled by
        the controller; empty for open-loop flights.
    controller_summary : dict
        The controller's own summary (tracking errors ...), filled by :func:`flapcli.fly_mission.fly`.
    timings : dict
        Seconds spent on kernel compilation (or cache load) and in the loop.
    warnings : list of str
        Why an assessed flight is ``degraded`` (one line per cause).
    aero_energy : ndarray (2,) or None
        Energy (J) the flapping supplied to the air over the flight, and the energy the air
        received (drag work), integrated by the loop at its RK4 stages; None unless the flight
        flew the truth model (:func:`flapcli.power.flight_power` computes it after the fact).
    tracking : dict
        What the controller's history observer measured over every recorded row (position
        errors; see :meth:`flapcli.control.wingbeat.WingbeatController.history_observer`).
    rocking : float
        Largest within-wingbeat attitude rocking over every recorded row (rad, peak to peak;
        :class:`flapcli.control.health.RockingObserver`); nan when not measured.
    rows_recorded : int
        Rows the loop recorded; the history keeps all of them, or every ``keep_every``-th
        when they were streamed to a sink (:class:`Recorder`).
    environment : Environment or None
        The air the flight flew in (None: still air), and ``air`` its wind field.
    measured : dict
        What the controller read at ``t`` (held between readings), filled by a controller
        behind sensors (:class:`flapcli.control.sensors.SensedController`); else empty.
    extra_summary : dict
        Further summary entries (the sensors), filled by :func:`flapcli.fly_mission.fly`.
    mission : Mission or None
        The mission flown, set by :func:`flapcli.fly_mission.fly` (its name, waypoints and
        vehicle are what :func:`flapcli.plot.flight` draws with the flight).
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
    commanded: dict = field(default_factory=dict)
    controller_summary: dict = field(default_factory=dict)
    timings: dict = field(default_factory=dict)
    warnings: list = field(default_factory=list)
    aero_energy: np.ndarray | None = None
    tracking: dict = field(default_factory=dict)
    rows_recorded: int = 0
    rocking: float = math.nan
    environment: Environment | None = None
    air: AirField | None = None
    measured: dict = field(default_factory=dict)
    extra_summary: dict = field(default_factory=dict)
    mission: object | None = None

    @property
    def partial(self) -> bool:
        """True when the flight stopped before its end (diverged or interrupted)."""
        return self.status in ("diverged", "interrupted")

    @property
    def position(self) -> np.ndarray:
        """Inertial position (m), (n, 3)."""
        return self.states[:, StateIndex.position]

    @property
    def velocity_body(self) -> np.ndarray:
        """Body-frame velocity (m/s), (n, 3)."""
        return self.states[:, StateIndex.velocity]

    @property
    def quaternion(self) -> np.ndarray:
        """Attitude quaternion body -> inertial, scalar first, (n, 4)."""
        return self.states[:, StateIndex.quaternion]

    @property
    def rates(self) -> np.ndarray:
        """Body rates p, q, r (rad/s), (n, 3)."""
        return self.states[:, StateIndex.rates]

    @property
    def euler(self) -> np.ndarray:
        """Inertial Z-Y-X Euler angles (rad) [roll, pitch, yaw] of the recorded states."""
        return quat_to_euler(self.quaternion)

    def final_heading_tilt(self) -> np.ndarray:
        """Heading about inertial X and the tilts about body y (fore/aft) and body z (sideways)
        (rad, :func:`flapcli.dynamics.heading_tilt`) of the last complete wingbeat's mean
        attitude (the last sample's when no wingbeat was completed)."""
        means = [c.mean_state for c in self.wing_cycles(RIGHT) if c.mean_state is not None]
        q = np.asarray(means[-1][6:10] if means else self.quaternion[-1], float)
        return heading_tilt(q / np.linalg.norm(q))

    def velocity_inertial(self) -> np.ndarray:
        """Inertial velocity (m/s), (n, 3)."""
        R = quat_to_matrix(self.quaternion)
        return np.einsum("nij,nj->ni", R, self.velocity_body)

    def wing_cycles(self, side: int = RIGHT, complete: bool = True) -> list[CycleRecord]:
        """The cycles of one wing (only the complete ones by default)."""
        return [c for c in self.cycles if c.side == side and (c.complete or not complete)]

    def n_cycles(self, side: int = RIGHT) -> int:
        """Number of complete cycles of one wing."""
        return len(self.wing_cycles(side))

    def to_dict(self) -> dict:
        """The flight in numbers (SI; angles in deg where the key says so), the controller's
        summary included: what ``flapcli fly --json`` prints, less the flight's power (which
        needs the vehicle: :func:`flapcli.report.flight.flight_power_summary`)."""
        ht = self.final_heading_tilt()
        out = {
            "status": self.status,
            "reason": self.reason,
            "warnings": list(self.warnings),
            "partial": self.partial,
            "model": self.settings.model,
            "simulated_time_s": self.simulated_time,
            "wall_time_s": self.wall_time,
            "real_time_factor": self.simulated_time / self.wall_time if self.wall_time > 0 else None,
            "cycles": self.n_cycles(RIGHT),
            "cycles_left": self.n_cycles(LEFT),
            "final_position_m": self.position[-1],
            "final_attitude_deg": np.rad2deg(self.euler[-1]),
            "final_heading_deg": float(np.rad2deg(ht[0])),
            "final_tilt_deg": np.rad2deg(ht[1:]),
            "max_abs_bias_deg": max((abs(math.degrees(c.eta)) for c in self.cycles), default=0.0),
        }
        out.update(self.controller_summary)
        if self.environment is not None:
            out["environment"] = environment_summary(self.environment, self.air)
        out.update(self.extra_summary)
        # "cycles_left" reads as "cycles remaining": the same number under a name that says which wing
        out["cycles_right_wing"], out["cycles_left_wing"] = out["cycles"], out["cycles_left"]
        return jsonable(out)

    def summary(self) -> str:
        """A few lines: how the flight ended, where it ended and how well it tracked (mm, deg)."""
        head = f"{self.status} flight" + (f" ({self.reason})" if self.reason else "")
        lines = [
            f"{head}: {self.simulated_time:.4g} s on the {self.settings.model} model, "
            f"{self.n_cycles(RIGHT)} wingbeats, in {self.wall_time:.3g} s of wall time"
        ]
        if len(self.t):
            p = [round(float(x) * 1e3, 3) + 0.0 for x in self.position[-1]]  # + 0.0: no "-0.000"
            h, ty, tz = (round(float(x), 2) + 0.0 for x in np.rad2deg(self.final_heading_tilt()))
            lines.append(
                f"final position X, Y, Z = {p[0]:.3f}, {p[1]:.3f}, {p[2]:.3f} mm; heading {h:.2f} deg, "
                f"tilt {ty:.2f} deg about body y, {tz:.2f} deg about body z"
            )
        cs = self.controller_summary
        if "max_position_error_m" in cs:
            lines.append(
                f"tracking: position error rms {cs['rms_position_error_m'] * 1e3:.3g} mm, largest "
                f"{cs['max_position_error_m'] * 1e3:.3g} mm; attitude error up to "
                f"{cs['max_attitude_error_deg']:.3g} deg"
            )
        lines += [f"warning: {w}" for w in self.warnings]
        return "\n".join(lines)

    def __repr__(self) -> str:
        p = self.position[-1] if len(self.t) else np.full(3, math.nan)
        return short_repr(
            self,
            status=self.status,
            model=self.settings.model,
            simulated_time_s=self.simulated_time,
            cycles=self.n_cycles(RIGHT),
            final_position_mm=[round(float(x) * 1e3, 3) + 0.0 for x in p],
        )

    def history_columns(self) -> dict[str, np.ndarray]:
        """The time history as named columns (:func:`history_columns`), the commanded
        histories after them; what ``timeseries.csv`` holds."""
        return {
            **history_columns(self.t, self.states, self.wing_phi, self.wrench),
            **self.commanded,
            **self.measured,
        }

    def to_pandas(self):
        """Time history (:meth:`history_columns`) as a DataFrame."""
        import pandas as pd

        return pd.DataFrame(self.history_columns())

    def controls_to_pandas(self):
        """One row per wingbeat (:meth:`controls_records`) as a DataFrame."""
        import pandas as pd

        return pd.DataFrame(self.controls_records())

    def controls_records(self) -> list[dict]:
        """One row per wingbeat (pairs the i-th cycles of the two wings): start times (s),
        frequencies (rad/s and Hz), split cycles (rad/s), biases (deg), completeness, the mean
        aerodynamic power of both wings over the right wing's cycle (W; truth model), and what
        the controller reported; what ``controls.csv`` holds."""
        left = {c.index: c for c in self.cycles if c.side == LEFT}
        rows = []
        for c in (c for c in self.cycles if c.side == RIGHT):
            lc = left.get(c.index)
            row = {
                "cycle": c.index,
                "t_start": c.t_start,
                "omega_R": c.omega,
                "omega_L": lc.omega if lc else math.nan,
                "delta_R": c.delta,
                "delta_L": lc.delta if lc else math.nan,
                "eta_R": math.degrees(c.eta),
                "eta_L": math.degrees(lc.eta) if lc else math.nan,
                "t_start_L": lc.t_start if lc else math.nan,
                "frequency_R_hz": c.omega / (2 * math.pi),
                "frequency_L_hz": lc.omega / (2 * math.pi) if lc else math.nan,
                "complete": c.complete,
                "aero_power_W": float(c.mean_power[0]) if c.mean_power is not None else math.nan,
            }
            row.update(c.controller)
            rows.append(row)
        return rows


#: The columns of a time history, in order (SI; angles in deg where the name says so): time
#: (s); inertial position X, Y, Z (m); inertial and body velocities (m/s); Z-Y-X Euler angles;
#: body rates p, q, r (rad/s); stroke angles of the right and left wings; body-frame
#: aerodynamic forces (N) and moments (N m). Commanded histories follow in closed-loop flights.
#: Steps x blade elements the compiled loop takes before it comes back to Python (where a stop
#: request is honoured): about 0.1-0.3 s of a fine flight. A wingbeat of an ordinary one (48
#: steps x 12 elements) is far below it, so that the loop never pauses there.
PAUSE_STEP_ELEMENTS = 50_000

HISTORY_COLUMNS = (
    "time", "X", "Y", "Z", "VX", "VY", "VZ", "u", "v", "w", "roll_deg", "pitch_deg", "yaw_deg",
    "p", "q", "r", "phi_R_deg", "phi_L_deg", "Fx", "Fy", "Fz", "Mx", "My", "Mz",
)  # fmt: skip


def history_columns(t, states, wing_phi, wrench) -> dict[str, np.ndarray]:
    """Named columns (:data:`HISTORY_COLUMNS`) of recorded rows: times (n,) in s, states
    (n, 13), stroke angles (n, 2) in rad, wrenches (n, 6)."""
    e = np.rad2deg(quat_to_euler(states[:, 6:10]))
    vi = np.einsum("nij,nj->ni", quat_to_matrix(states[:, 6:10]), states[:, 3:6])
    phi = np.rad2deg(wing_phi)
    cols = (
        t, states[:, 0], states[:, 1], states[:, 2], vi[:, 0], vi[:, 1], vi[:, 2],
        states[:, 3], states[:, 4], states[:, 5], e[:, 0], e[:, 1], e[:, 2],
        states[:, 10], states[:, 11], states[:, 12], phi[:, 0], phi[:, 1],
        wrench[:, 0], wrench[:, 1], wrench[:, 2], wrench[:, 3], wrench[:, 4], wrench[:, 5],
    )  # fmt: skip
    return dict(zip(HISTORY_COLUMNS, cols, strict=True))


def environment_summary(env: Environment, air: AirField | None) -> dict:
    """The environment of a flight as plain SI data (the summary's ``environment``): the spec's
    keys, and the turbulence's correlation time and grid step."""
    out = {
        "wind": [float(x) for x in env.wind],
        "gusts": [
            {"start": g.start, "duration": g.duration, "velocity": list(g.velocity), "shape": g.shape}
            for g in env.gusts
        ],
    }
    tb = env.turbulence
    if tb is not None:
        out["turbulence"] = {
            "intensity": tb.intensity,
            "length_scale": tb.length_scale,
            "seed": tb.seed,
            "correlation_time_s": tb.correlation_time(env.wind_speed),
            "grid_step_s": air.dt if air is not None else 0.0,
        }
    return out


def rows_to_columns(rows: np.ndarray) -> dict[str, np.ndarray]:
    """:func:`history_columns` of rows as the flight loop records them (:class:`Recorder`)."""
    return history_columns(rows[:, 0], rows[:, 1:14], rows[:, 14:16], rows[:, 16:22])


# --------------------------------------------------------------------------- oscillators
class WingOscillator:
    """One wing's forcing function across cycles (realizable bias timing)."""

    def __init__(self, side: int, on_orbit: bool = False):
        self.side = side
        self.on_orbit = on_orbit  # the first cycle starts at its own bias offset (no transient)
        self.eta_last = 0.0
        self.command: WingCommand | None = None
        self.t_start = 0.0
        self.index = -1
        self.segment = 0
        # the cycle under way: whether the wing flaps, its bias offset and amplitude term (0 stopped)
        self.flapping = False
        self.offset = 0.0
        self.dA = 0.0
        self.bounds = np.array([0.0, math.inf])
        self._params = np.zeros((1, 6))

    @property
    def cycle(self) -> StrokeCycle | None:
        """The cycle under way (None when the wing is stopped)."""
        if not self.flapping:
            return None
        cmd = self.command
        return StrokeCycle(float(cmd.omega), float(cmd.delta), self.offset, self.dA)

    def begin(self, t: float, cmd: WingCommand) -> tuple[float, float, float, float]:
        """:meth:`start` without the segments: the next cycle's bias, offset eta_(i-1) and
        dA = eta_i - eta_(i-1) (on the orbit, the first cycle starts at its own bias, as if it had
        been flapping so). Returns what :func:`flapcli.dynamics.cycle_segments` takes besides the
        time: omega, delta, the offset (a stopped wing's: the stroke it holds) and dA."""
        offset = cmd.eta if (self.on_orbit and self.index < 0) else self.eta_last
        self.command = cmd
        self.t_start = t
        self.index += 1
        self.segment = 0
        # in Python floats (the same arithmetic as StrokeCycle's properties on the command's
        # numpy scalars, without their cost: this runs at every wing cycle of every flight)
        w, d = float(cmd.omega), float(cmd.delta)
        self.flapping = w > 0
        if self.flapping:
            offset = float(offset)
            self.offset, self.dA = offset, float(cmd.eta) - offset
            self.eta_last = cmd.eta
            return w, d, offset, self.dA
        self.offset = self.dA = 0.0  # wings stopped: hold position, no events
        return w, d, float(self.eta_last), 0.0

    def start(self, t: float, cmd: WingCommand) -> None:
        """Begin the next cycle at ``t`` (s) with ``cmd`` (:meth:`begin`), its segments'
        parameters and event times (:func:`flapcli.dynamics.cycle_segments`) in ``_params``
        and ``bounds``."""
        w, d, offset, dA = self.begin(t, cmd)
        params, bounds = np.empty((3, 6)), np.empty(4)
        cycle_segments(float(t), w, d, offset, dA, params, bounds)
        if self.flapping:
            self._params, self.bounds = params, bounds
        else:
            self._params, self.bounds = params[:1], bounds[:2]

    @property
    def next_event(self) -> float:
        """Time (s) of this wing's next stroke event."""
        return float(self.bounds[self.segment + 1])

    def advance(self) -> bool:
        """Pass the next event; True when the cycle has ended."""
        self.segment += 1
        return not self.flapping or self.segment >= 3

    def interval_params(self) -> np.ndarray:
        """[A, Omega, phase0, t_start, offset, stroke_sign] of the current segment."""
        return self._params[self.segment if self.flapping else 0]


# --------------------------------------------------------------------------- recorder
class Recorder:
    """The time history of a flight, filled by the compiled loop in chunks: rows of time, state
    (13), wing angles (2) and wrench (6). Each chunk goes to ``observer`` and to ``sink`` when
    they are given (the report layer streams the chunks to disk, so that a long flight's
    memory stays bounded); the recorder itself keeps every ``keep_every``-th row (1: all), and
    always the last."""

    WIDTH = 22
    CHUNK = 8192

    def __init__(
        self,
        sink: Callable[[np.ndarray], None] | None = None,
        keep_every: int = 1,
        observer: Callable[[np.ndarray], None] | None = None,
    ):
        self.sink = sink
        self.observer = observer
        self.keep_every = max(1, int(keep_every))
        self.buffer = np.empty((self.CHUNK, self.WIDTH))
        self.counter = np.zeros(2, dtype=np.int64)  # steps taken, rows filled
        self.kept: list[np.ndarray] = []
        self.rows_recorded = 0  # rows handed on so far (for the decimation of what is kept)
        self._last: np.ndarray | None = None  # the last row, if not kept

    def row(self, t: float, y: np.ndarray, phi: np.ndarray, wrench: np.ndarray) -> None:
        """Record one row now (the initial state)."""
        r = self.counter[1]
        self.buffer[r] = np.r_[t, y, phi, wrench]
        self.counter[1] += 1

    def flush(self) -> None:
        """Hand the filled rows to the sink and keep what is to be kept."""
        n = int(self.counter[1])
        if n == 0:
            return
        chunk = self.buffer[:n].copy()
        self.counter[1] = 0
        if self.observer is not None:
            self.observer(chunk)
        if self.sink is not None:
            self.sink(chunk)
        if self.keep_every > 1:
            idx = np.arange(self.rows_recorded, self.rows_recorded + n)
            keep = idx % self.keep_every == 0
            self.kept.append(chunk[keep])
            self._last = None if keep[-1] else chunk[-1:]
        else:
            self.kept.append(chunk)
        self.rows_recorded += n

    def histories(self):
        """(t, states, wing_phi, wrench) of the rows kept (the last row always among them)."""
        self.flush()
        kept = self.kept + ([self._last] if self._last is not None else [])
        rows = np.vstack(kept) if kept else np.empty((0, self.WIDTH))
        return rows[:, 0].copy(), rows[:, 1:14].copy(), rows[:, 14:16].copy(), rows[:, 16:22].copy()


# --------------------------------------------------------------------------- stop rules
def stop_reason(y: np.ndarray, t: float, settings: SimulationSettings) -> str | None:
    """Why the flight must stop at state ``y`` and time ``t`` (s), or None."""
    if not math.isfinite(y.sum()):
        return f"non-finite state at t = {t:.4f} s"
    # body x against inertial X: R00 = 1 - 2 (q2^2 + q3^2)
    tilt = math.acos(max(-1.0, min(1.0, 1.0 - 2.0 * (y[8] * y[8] + y[9] * y[9]))))
    if tilt > math.radians(settings.max_tilt_deg):
        return f"body tilted {math.degrees(tilt):.1f} deg from vertical at t = {t:.4f} s"
    if settings.ground_altitude is not None and y[0] < settings.ground_altitude:
        return f"ground contact at t = {t:.4f} s (X = {y[0]:.4f} m)"
    speed = math.sqrt(y[3] * y[3] + y[4] * y[4] + y[5] * y[5])
    if speed > settings.max_speed:
        return f"speed {speed:.2f} m/s beyond {settings.max_speed} m/s at t = {t:.4f} s"
    return None


# --------------------------------------------------------------------------- simulator
def _orbit_correction(vehicle: Vehicle, kargs: KernelArgs, cmds, y0: np.ndarray) -> tuple[np.ndarray, ...]:
    """Offsets of the initial body velocity, rates, position and attitude (body frame) that make
    their means over the first right-wing cycle equal the requested initial values, with the body
    held at its initial state to integrate the periodic accelerations: minus the cycle mean of
    their single and double integrals (a body that starts at attitude 0 at the start of a cycle
    rocks about a mean attitude that is not 0)."""
    zero = (np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3))
    if kargs.model == MODEL_AVERAGED:
        return zero
    osc = [WingOscillator(RIGHT, True), WingOscillator(LEFT, True)]
    for o, c in zip(osc, cmds, strict=True):
        o.start(0.0, c)
    if osc[0].cycle is None:
        return zero
    T = osc[0].cycle.period
    x, wq = gauss_legendre(24)
    nodes = list(zip(x.tolist(), wq.tolist(), strict=True))
    # the integrals per component in Python floats: the same IEEE operations as on 3-vectors,
    # without numpy's per-call cost (this runs at 24 nodes per interval for every flight)
    acc_int, ang_int, acc_int2, ang_int2 = [0.0] * 3, [0.0] * 3, [0.0] * 3, [0.0] * 3
    w = np.empty(6)
    yrest = y0.copy()
    yrest[3:6] = 0.0
    yrest[10:13] = 0.0
    g_body = (quat_to_matrix(y0[6:10]).T @ np.array([-vehicle.gravity, 0.0, 0.0])).tolist()
    inertia = vehicle.inertia_diag.tolist()
    mass = vehicle.mass
    fixed = np.zeros(6)
    # integrate over the union of both wings' segment bounds within [0, T]
    cuts = sorted({0.0, T, *[b for o in osc for b in o.bounds if 0 < b < T]})
    for a, b in zip(cuts[:-1], cuts[1:], strict=True):
        mid = 0.5 * (a + b)
        for o in osc:
            while o.cycle is not None and o.segment < 2 and o.next_event <= mid:
                o.advance()
        wings = np.stack([o.interval_params() for o in osc])
        for xi, wi in nodes:
            tau = a + (b - a) * (xi + 1) / 2
            wrench_at(tau, yrest, wings, kargs, fixed, w)
            weight = (b - a) / 2 * wi * (T - tau) / T
            half = 0.5 * (T - tau) * weight
            wl = w.tolist()
            for k in range(3):
                acc, alpha = wl[k] / mass + g_body[k], wl[3 + k] / inertia[k]
                acc_int[k] += weight * acc
                ang_int[k] += weight * alpha
                acc_int2[k] += half * acc
                ang_int2[k] += half * alpha
    dv, dw = -np.array(acc_int), -np.array(ang_int)
    return dv, dw, -0.5 * T * dv - np.array(acc_int2), -0.5 * T * dw - np.array(ang_int2)


class _Hold:
    """A controller that repeats each wing's first command (the trial wingbeat of an on-orbit
    start)."""

    def __init__(self, cmds):
        self.cmds = {RIGHT: cmds[0], LEFT: cmds[1]}

    def command(self, ctx: CycleContext) -> WingCommand:
        return self.cmds[ctx.side]

    def info(self, side: int) -> dict:
        return {}


def _shift_state(y: np.ndarray, dv, dw, dx, dth) -> None:
    """Add body-frame velocity, rate, position and small-rotation offsets to a state in place."""
    y[3:6] += dv
    y[10:13] += dw
    y[0:3] += quat_to_matrix(y[6:10]) @ dx
    q = quat_multiply(y[6:10], np.r_[1.0, 0.5 * np.asarray(dth)])
    y[6:10] = q / np.linalg.norm(q)


_HOVER_CONSTANTS: dict = {}


def _hover_constants(vehicle: Vehicle) -> tuple[QuasiSteadyConstants, float]:
    """The vehicle's quasi-steady constants and hover frequency (rad/s), computed once per
    vehicle (a controller's design flies dozens of short flights of one vehicle)."""
    out = _HOVER_CONSTANTS.get(vehicle)
    if out is None:
        if len(_HOVER_CONSTANTS) > 256:
            _HOVER_CONSTANTS.clear()
        k = QuasiSteadyConstants.from_vehicle(vehicle)
        out = _HOVER_CONSTANTS[vehicle] = (k, hover_frequency(vehicle, k))
    return out


class Flight:
    """The solver state of one flight: oscillators, running integrals, cycle records.

    :meth:`run` flies to the end (or a stop rule) and returns a :class:`FlightResult`.
    """

    def __init__(
        self,
        vehicle: Vehicle,
        controller: Controller,
        duration: float,
        initial: InitialConditions,
        settings: SimulationSettings,
        progress: Callable[[float], None] | None = None,
        should_stop: Callable[[], bool] | None = None,
        state0: np.ndarray | None = None,
        sink: Callable[[np.ndarray], None] | None = None,
        keep_every: int = 1,
        environment: Environment | None = None,
    ):
        self.vehicle = vehicle
        self.environment = environment
        make_observer = getattr(controller, "history_observer", None)
        self.observer = make_observer() if make_observer is not None else None
        self.state0 = state0
        self.should_stop = should_stop if should_stop is not None else stop_requested
        self.controller = controller
        self.duration = duration
        self.initial = initial
        self.settings = settings
        self.progress = progress
        self.kargs_still = kernel_args(vehicle, settings.model, settings.blade_elements)
        self.air = air_field(environment, duration)
        self.kargs = with_air(self.kargs_still, self.air)
        self.k, omega0 = _hover_constants(vehicle)
        self.h_nom = 2 * math.pi / omega0 / settings.steps_per_cycle
        q0 = quat_from_euler(*np.deg2rad(initial.attitude_deg))
        v_body = quat_to_matrix(q0).T @ np.asarray(initial.velocity, float)
        self.y = initial_state(initial.position, v_body, q0, initial.rates)
        self.t = 0.0
        self.osc = [WingOscillator(RIGHT, initial.on_orbit), WingOscillator(LEFT, initial.on_orbit)]
        self.cum = np.zeros(21)  # running integral of the state (13), wrench (6) and power (2)
        self.cycles: list[CycleRecord] = []
        self.open: dict[int, CycleRecord] = {}  # side -> the record of its cycle under way
        # each wing's cycle bookkeeping, kept by the compiled loop (dynamics.CY_*): the integrals
        # and time its cycle started from, the means of the cycle that ended, the start waiting
        self.cycle_state = np.zeros((2, CY_WIDTH))
        # each wing's row, and the same as a memoryview (Python floats in and out, without
        # numpy's indexing: read and written at every wing cycle)
        self._cycle_rows = (self.cycle_state[0], self.cycle_state[1])
        self._cycle_mv = (memoryview(self.cycle_state[0]), memoryview(self.cycle_state[1]))
        self.truth = self.kargs.model == MODEL_TRUTH
        self.averaged = self.kargs.model == MODEL_AVERAGED
        self.rocking = RockingObserver(self.h_nom * settings.steps_per_cycle)
        track = self.observer

        def observe(chunk: np.ndarray) -> None:
            if track is not None:
                track(chunk)
            self.rocking(chunk)

        self.recorder = Recorder(sink, keep_every, observe)
        self.seg_params = np.zeros((2, 3, 6))  # the compiled loop's copy of the wings' cycles
        self.bounds = np.full((2, 4), math.inf)
        self.seg = np.zeros(2, dtype=np.int64)
        self.fixed = np.zeros((2, 6))
        # the compiled loop comes back after this many steps (see fly_events' pause)
        budget = max(1, PAUSE_STEP_ELEMENTS // max(1, settings.blade_elements))
        self.pause = np.array([budget, 0.0, 0.0, 0.0, -1.0])

    # ------------------------------------------------------------------ steps
    def start_cycle(self, w: int) -> None:
        """Close wing ``w``'s (0 right, 1 left) previous cycle (its means, which the compiled loop
        took), ask the controller, and leave the next cycle for the compiled loop to start
        (:func:`start_cycles`)."""
        t, o, c, mv = self.t, self.osc[w], self._cycle_rows[w], self._cycle_mv[w]
        side = o.side
        mean_state = mean_wrench = None
        prev = self.open.get(side)
        if prev is not None:
            if mv[CY_HAVE_MEAN]:
                m = c[CY_MEAN : CY_MEAN + 21].copy()  # a fresh array: its parts need no copies
                mean_state = prev.mean_state = m[:13]
                mean_wrench = prev.mean_wrench = m[13:19]
                if self.truth:
                    prev.mean_power = m[19:21]
            prev.complete = True
        cmd = self.controller.command(
            CycleContext.of(t, side, o.index + 1, self.y.copy(), mean_state, mean_wrench)
        )
        omega, delta, eta = cmd.omega, cmd.delta, cmd.eta
        if not (math.isfinite(omega) and math.isfinite(delta) and math.isfinite(eta)):
            raise FloatingPointError(f"controller returned a non-finite command {cmd}")
        if omega > 0 and not abs(delta) < 0.5 * omega:
            raise FloatingPointError(f"|delta| = {abs(delta):.4g} rad/s reaches omega/2")
        mv[CY_CMD + 1], mv[CY_CMD + 2], mv[CY_CMD + 3], mv[CY_CMD + 4] = o.begin(t, cmd)
        mv[CY_CMD] = t
        mv[CY_START] = 1.0
        if self.averaged:  # (fixed stays zero on the other models)
            self.fixed[w] = cycle_average_closed(self.k, side, o.cycle) if o.flapping else 0.0
        # plain floats in the record: a numpy scalar costs 32 bytes and a wingbeat a dozen of them
        info = self.controller.info(side)
        if type(info) is not PlainInfo:
            info = _plain_dict(info)
        rec = CycleRecord(side, o.index, t, omega, delta, eta, o.offset, o.dA, False, None, None, None, info)
        self.cycles.append(rec)
        self.open[side] = rec

    def _record_now(self) -> None:
        """Record the current state as a row (the wrench computed for it)."""
        wings = np.stack([self.seg_params[w, self.seg[w]] for w in range(2)])
        wr = np.empty(6)
        wrench_at(self.t, self.y, wings, self.kargs, self.fixed[0] + self.fixed[1], wr)
        phi = wings[:, 0] * np.cos(wings[:, 1] * (self.t - wings[:, 3]) + wings[:, 2]) + wings[:, 4]
        self.recorder.row(self.t, self.y, phi, wr)

    def _loop(self) -> tuple[str, str]:
        """The compiled event loop, and what happens at its stops: wing cycles (the controller),
        full buffers, stop rules, stop requests. Returns (status, reason)."""
        s = self.settings
        limits = np.array(
            [
                math.radians(s.max_tilt_deg),
                math.nan if s.ground_altitude is None else s.ground_altitude,
                s.max_speed,
            ]
        )
        rec, n_cycles = self.recorder, 0
        kernel, progress, should_stop, start = fly_events, self.progress, self.should_stop, self.start_cycle
        # the compiled loop's arguments besides the time: arrays it updates in place, and constants
        y, seg, end = self.y, self.seg, self.duration - 1e-12
        ended = memoryview(seg)  # each wing's segment: 3 when its cycle has ended
        args = (self.duration, self.h_nom, self.seg_params, self.bounds, seg, self.fixed, self.kargs, limits)
        more = (s.record_every, rec.counter, rec.buffer, self.cum, self.pause, self.cycle_state)
        t = self.t
        while t < end:
            t, code = kernel(t, y, *args, *more)
            self.t = t
            if code == EV_CYCLE:
                if ended[0] >= 3:
                    start(0)
                if ended[1] >= 3:
                    start(1)
                if should_stop():
                    return "interrupted", f"interrupted at t = {t:.4f} s"
                n_cycles += 1
                if progress is not None and n_cycles % 32 == 0:
                    progress(t)
            elif code == EV_FULL:
                rec.flush()
            elif code == EV_PAUSE:
                if should_stop():
                    return "interrupted", f"interrupted at t = {t:.4f} s"
            elif code == EV_DONE:
                break
            else:
                return "diverged", stop_reason(y, t, s) or f"non-finite state at t = {t:.4f} s"
        return "ok", ""

    def _start_on_orbit(self) -> None:
        """Shift the initial state so that its means over the first wingbeat are the requested
        ones: the body-held correction, then one trial wingbeat to measure what is left (a body
        that rocks strongly, +-8 deg in pitch at 41 Hz, and feels its own motion on the truth
        model is off by a few percent of that)."""
        y_req = self.y.copy()
        cmds = [o.command for o in self.osc]
        _shift_state(self.y, *_orbit_correction(self.vehicle, self.kargs_still, cmds, self.y))
        if self.kargs.model == MODEL_AVERAGED or not cmds[0].omega > 0:
            return
        trial = Flight(
            self.vehicle,
            _Hold(cmds),
            1.05 * 2 * math.pi / cmds[0].omega,
            self.initial,
            self.settings,
            should_stop=self.should_stop,
            state0=self.y.copy(),
        ).run()
        if trial.status == "interrupted":
            raise KeyboardInterrupt
        first = next((c for c in trial.wing_cycles(RIGHT) if c.mean_state is not None), None)
        if first is None or trial.status != "ok":
            return
        ms = first.mean_state
        qm = ms[6:10] / np.linalg.norm(ms[6:10])
        R = quat_to_matrix(self.y[6:10])
        _shift_state(
            self.y,
            y_req[3:6] - ms[3:6],
            y_req[10:13] - ms[10:13],
            R.T @ (y_req[0:3] - ms[0:3]),
            -attitude_error(qm, y_req[6:10]),
        )

    def _start_on_orbit_in_air(self) -> None:
        """:meth:`_start_on_orbit` in the air's frame: the orbit is found in still air for the
        velocity relative to the wind at t = 0, and the wind then added back (a vehicle that
        moves with a steady wind starts exactly as it would in still air at rest: Galilean)."""
        if self.air is None:
            self._start_on_orbit()
            return
        w0 = self.air.velocity(0.0)
        self.y[3:6] -= quat_to_matrix(self.y[6:10]).T @ w0
        self._start_on_orbit()
        self.y[3:6] += quat_to_matrix(self.y[6:10]).T @ w0

    def run(self) -> FlightResult:
        """Fly to the end or to a stop rule; Ctrl-C ends the flight as ``interrupted``."""
        compile_time = warm_up()
        status, reason = "ok", ""
        # the loop allocates a few small objects per wingbeat and frees them at once: the
        # cyclic collector only costs time here (8 % of the paper mission's loop)
        collect = gc.isenabled()
        gc.disable()
        wall0 = time.perf_counter()
        try:
            for w in range(2):
                self.start_cycle(w)
            start_cycles(self.cycle_state, self.seg_params, self.bounds, self.seg)
            if self.state0 is not None:
                self.y[:] = self.state0
            elif self.initial.on_orbit:
                self._start_on_orbit_in_air()
            self._record_now()
            status, reason = self._loop()
        except KeyboardInterrupt:
            status, reason = "interrupted", f"interrupted at t = {self.t:.4f} s"
            if self.recorder.rows_recorded == 0 and self.recorder.counter[1] == 0:
                self._record_now()  # stopped on its way to the orbit: its state is the history
        except FloatingPointError as exc:
            status, reason = "diverged", f"{exc} at t = {self.t:.4f} s"
        finally:
            if collect:
                gc.enable()
        wall = time.perf_counter() - wall0
        if status == "ok":  # cycles that end with the flight are complete, with their means
            for rec in self.open.values():
                if rec.t_start + rec.period <= self.t + 1e-9:
                    rec.complete = True
                    c = self.cycle_state[0 if rec.side == RIGHT else 1]
                    t0, cum0 = float(c[CY_T0]), c[CY_CUM0 : CY_CUM0 + 21]
                    if self.t > t0:
                        m = (self.cum - cum0) / (self.t - t0)
                        rec.mean_state, rec.mean_wrench = m[:13].copy(), m[13:19].copy()
                        if self.kargs.model == MODEL_TRUTH:
                            rec.mean_power = m[19:21].copy()
        t, states, wing_phi, wrench = self.recorder.histories()
        if self.progress is not None:
            self.progress(self.t)
        return FlightResult(
            t=t,
            states=states,
            wing_phi=wing_phi,
            wrench=wrench,
            cycles=self.cycles,
            status=status,
            reason=reason,
            simulated_time=self.t,
            wall_time=wall,
            settings=self.settings,
            timings={"compile_s": compile_time, "loop_s": wall},
            aero_energy=self.cum[19:21].copy() if self.kargs.model == MODEL_TRUTH else None,
            tracking=self.observer.result() if self.observer is not None else {},
            rows_recorded=self.recorder.rows_recorded,
            rocking=self.rocking.max,
            environment=self.environment,
            air=self.air,
        )


_COMPILE_TIME: list[float] = []


def warm_up() -> float:
    """Compile (or load from cache) the numba kernels once; returns the seconds it took."""
    if _COMPILE_TIME:
        return 0.0
    t0 = time.perf_counter()
    from .vehicle import paper_vehicle

    v = paper_vehicle()
    y = initial_state((0, 0, 0), (0, 0, 0), (1, 0, 0, 0), (0, 0, 0))
    params = np.array([[[1.0, 700.0, 0.0, 0.0, 0.0, -1.0]] * 3] * 2)
    bounds = np.array([[0.0, 1e-3, 2e-3, 3e-3]] * 2)
    limits = np.array([math.pi, math.nan, 100.0])
    for model in AERO_MODELS:
        k = kernel_args(v, model, 4)
        fly_events(
            0.0, y.copy(), 2e-5, 1e-5, params, bounds, np.zeros(2, dtype=np.int64), np.zeros((2, 6)), k,
            limits, 1, np.zeros(2, dtype=np.int64), np.empty((64, 22)), np.zeros(21),
            np.array([0.0, 0.0, 0.0, 0.0, -1.0]), np.zeros((2, CY_WIDTH)),
        )  # fmt: skip
        wrench_at(0.0, y, params[:, 0], k, np.zeros(6), np.empty(6))
    start_cycles(np.zeros((2, CY_WIDTH)), params, bounds, np.zeros(2, dtype=np.int64))
    cycle_segments(0.0, 700.0, 0.0, 0.0, 0.0, np.empty((3, 6)), np.empty(4))
    # the observers of the recorded rows (RockingObserver, TrackingObserver)
    from .control.healthkernel import rocking_windows
    from .control.refkernel import position_errors

    rows = np.zeros((8, 22))
    rows[:, 0], rows[:, 7] = np.arange(8) * 1e-3, 1.0
    rocking_windows(np.ascontiguousarray(rows[:, [0, 7, 8, 9, 10]]), 3e-3, np.empty(8), np.empty(8, np.int64))
    position_errors(rows, np.zeros(1), np.zeros((1, 3)), np.empty(8))
    dt = time.perf_counter() - t0
    _COMPILE_TIME.append(dt)
    return dt


def _check_flight_arguments(
    vehicle, controller, duration, initial, settings, progress, should_stop, sink, keep_every
):
    """The arguments of :func:`simulate` (and :func:`flapcli.fly`): TypeError or ValueError
    naming the one that is wrong."""
    from . import checks
    from .mission import MAX_MISSION_DURATION

    checks.spec_argument(vehicle, Vehicle, "vehicle", checks.VEHICLE_HINT)
    if controller is None or not callable(getattr(controller, "command", None)):
        raise TypeError(
            "controller: expected a controller (flapcli.build_controller(mission)), "
            f"got {type(controller).__name__}"
        )
    checks.real(duration, "duration", gt=0, le=MAX_MISSION_DURATION)
    checks.optional_spec(initial, InitialConditions, "initial")
    checks.optional_spec(settings, SimulationSettings, "settings")
    for name, fn in (("progress", progress), ("should_stop", should_stop), ("sink", sink)):
        checks.callable_or_none(fn, name)
    checks.integer(keep_every, "keep_every", ge=1)


def simulate(
    vehicle: Vehicle,
    controller: Controller,
    duration: float,
    initial: InitialConditions | None = None,
    settings: SimulationSettings | None = None,
    progress: Callable[[float], None] | None = None,
    should_stop: Callable[[], bool] | None = None,
    sink: Callable[[np.ndarray], None] | None = None,
    keep_every: int = 1,
    environment: Environment | None = None,
) -> FlightResult:
    """Fly ``vehicle`` for ``duration`` (s) under ``controller`` (see :class:`Flight`).

    Every stroke event of both wings (upstroke end, mid-downstroke, cycle end) is a step
    boundary; between events ``ceil(dt / h)`` equal RK4 steps, h = (2 pi / omega0) /
    steps_per_cycle. Each wing asks the controller for its command at the start of each of
    its cycles and holds it for the cycle.

    Parameters
    ----------
    vehicle : Vehicle
    controller : Controller
        Built from a mission by :func:`flapcli.fly_mission.build_controller`, or any object with the
        :class:`flapcli.control.base.Controller` protocol.
    duration : float
        Seconds to fly.
    initial : InitialConditions, optional
        Default: at rest at the origin, level, on the periodic orbit.
    settings : SimulationSettings, optional
        Default: truth model, 12 blade elements, 48 steps per wingbeat.
    progress : callable, optional
        Called with the simulated time (s) every 64 intervals.
    should_stop : callable, optional
        Polled after every stroke-event interval; when it returns true the flight ends as
        ``interrupted`` (what Ctrl-C does in the command line).
    sink : callable, optional
        Receives the recorded rows in chunks as the flight goes (:class:`Recorder`).
    keep_every : int
        With a sink, the result keeps every n-th recorded row (and the last).
    environment : Environment, optional
        The air (:mod:`flapcli.environment`); default still air.

    Returns
    -------
    FlightResult

    Raises
    ------
    TypeError, ValueError
        Naming the argument that is not what a flight takes (a NaN or negative duration, a
        position of one value, a float number of blade elements, a vehicle of negative mass).
    """
    _check_flight_arguments(
        vehicle, controller, duration, initial, settings, progress, should_stop, sink, keep_every
    )
    if environment is not None and not isinstance(environment, Environment):
        raise TypeError(f"environment: expected an Environment or None, got {type(environment).__name__}")
    initial = initial or InitialConditions()
    settings = settings or SimulationSettings()
    return Flight(
        vehicle,
        controller,
        duration,
        initial,
        settings,
        progress,
        should_stop,
        sink=sink,
        keep_every=keep_every,
        environment=environment,
    ).run()
