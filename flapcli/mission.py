"""A mission's inputs as typed specs: waypoints, initial state, simulation settings, the mission.

These are plain frozen dataclasses (SI; any other unit spelled in the name, such as
``attitude_deg``); the file reader (:mod:`flapcli.config`) builds them and the flight
(:mod:`flapcli.sim`, :mod:`flapcli.fly_mission`) uses them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from .aero.models import AERO_MODELS
from .control.sensors import Sensors
from .environment import Environment
from .spec import boolean, choice, custom, integer, nested, quantity, spec_list, text, vector
from .vehicle import Vehicle

MAX_MISSION_DURATION = 600.0  # s: a sane bound for a wingbeat-resolved flight
#: RK4 steps a flight may take (duration x hover frequency x steps per wingbeat): a 600 s flight
#: at 600 Hz with the default 48 steps per wingbeat; beyond it the flight is refused at load.
MAX_FLIGHT_STEPS = 20_000_000


def flight_steps(mission: Mission) -> float:
    """RK4 steps a mission's flight takes at the hover frequency (events add a few per cycle)."""
    from .aero.quasi_steady import hover_frequency

    f0 = hover_frequency(mission.vehicle) / (2 * math.pi)
    return mission.duration * f0 * (mission.settings.steps_per_cycle + 3)


@dataclass(frozen=True)
class Waypoint:
    """Inertial position (m) to reach at ``time`` (s); optional heading (rad).

    The heading is the rotation about the vertical X (right-handed, positive from +Z toward
    -Y) that points body z, the fore/aft axis, along the leg; zero faces +Z. Without it the
    vehicle faces along each leg (``atan2(-dY, dZ)``).
    """

    time: float = quantity("time", doc="time at which to be there", ge=0)
    position: tuple[float, float, float] = vector("length", doc="inertial position X (up), Y, Z")
    heading: float | None = quantity("angle", None, doc="heading about X (0 faces +Z; +90 deg faces -Y)")


@dataclass(frozen=True)
class InitialConditions:
    """Initial state: inertial position (m), Z-Y-X Euler attitude (deg), inertial velocity
    (m/s), body rates (rad/s). ``on_orbit`` adds minus the cycle mean of the integrated
    periodic accelerations of the first wingbeat to velocity and rates, so that a trimmed
    hover starts on its periodic orbit instead of drifting."""

    position: tuple[float, float, float] = vector("length", (0.0, 0.0, 0.0), doc="inertial position (X up)")
    attitude_deg: tuple[float, float, float] = vector(
        "angle", (0.0, 0.0, 0.0), unit="deg", doc="Z-Y-X Euler angles: roll (about body x), pitch, yaw"
    )
    velocity: tuple[float, float, float] = vector("velocity", (0.0, 0.0, 0.0), doc="inertial velocity")
    rates: tuple[float, float, float] = vector("angular_rate", (0.0, 0.0, 0.0), doc="body rates p, q, r")
    on_orbit: bool = boolean(True, doc="start a hover on its periodic orbit (no spurious drift)")


@dataclass(frozen=True)
class SimulationSettings:
    """Numerics and stop rules of a flight.

    Attributes
    ----------
    model : str
        Aerodynamic model flown (:data:`flapcli.aero.models.AERO_MODELS`).
    blade_elements : int
        Gauss points per wing, split over the planform's two straight pieces.
    steps_per_cycle : int
        RK4 steps per hover wingbeat; steps are aligned with every stroke event of both wings.
    max_tilt_deg : float
        A flight whose body x tilts further from vertical than this has diverged (deg).
    ground_altitude : float or None
        Inertial X (m) below which the flight stops on ground contact.
    max_speed : float
        Speed (m/s) beyond which the flight has diverged.
    record_every : int
        Keep every n-th RK4 step in the time history.
    """

    model: str = choice("truth", options=tuple(AERO_MODELS), doc="aerodynamic model flown")
    blade_elements: int = integer(12, doc="Gauss points per wing (truth model)", ge=2, le=400)
    steps_per_cycle: int = integer(48, doc="RK4 steps per hover wingbeat", ge=8, le=4000)
    max_tilt_deg: float = quantity(
        "angle",
        90.0,
        unit="deg",
        doc="tilt of body x from vertical that ends the flight as diverged",
        gt=0,
        le=180,
    )
    ground_altitude: float | None = quantity("length", None, doc="inertial X below which the flight stops")
    max_speed: float = quantity("velocity", 20.0, doc="speed that ends the flight as diverged", gt=0)
    record_every: int = integer(3, doc="keep every n-th RK4 step in the time history", ge=1, le=1000)


@dataclass(frozen=True)
class Mission:
    """A flight: vehicle, duration (s), initial conditions, waypoints, controller, numerics."""

    name: str = text(doc="label used in reports (default: the file name)")
    vehicle: Vehicle = custom(
        doc="vehicle file (relative to this file) or an inline vehicle", example="path or mapping"
    )
    duration: float = quantity("time", doc="flight time", gt=0, le=MAX_MISSION_DURATION)
    initial: InitialConditions = nested(InitialConditions, doc="initial state")
    waypoints: tuple[Waypoint, ...] = spec_list(Waypoint, doc="positions to reach, in order (inertial, X up)")
    controller: Any = custom(
        None,
        doc="controller, chosen by type: open_loop (default without waypoints) or wingbeat",
        example="mapping with type",
    )
    settings: SimulationSettings = nested(SimulationSettings, doc="numerics and stop rules", key="simulation")
    environment: Environment | None = nested(
        Environment, doc="air that moves: steady wind, gusts, turbulence (default still air)", optional=True
    )
    sensors: Sensors | None = nested(
        Sensors, doc="what the controller reads: noise and delay (default the true state)", optional=True
    )
    description: str = text("", doc="free text, kept in the manifest")
    vehicle_source: str = "inline"
    vehicle_path_escapes: bool = False

    def check(self) -> list[tuple[str, str]]:
        out = []
        last = -math.inf
        for i, w in enumerate(self.waypoints):
            if not w.time > last:
                out.append((f"waypoints[{i}].time", "waypoint times must increase"))
            if w.time > self.duration:
                out.append(
                    (
                        f"waypoints[{i}].time",
                        f"waypoint time {w.time:g} s is after the end of the mission ({self.duration:g} s)",
                    )
                )
            last = w.time
        steps = flight_steps(self)
        if not steps <= MAX_FLIGHT_STEPS:
            msg = (
                f"this flight needs {steps:.3g} RK4 steps (duration x hover frequency x steps per "
                f"wingbeat); the bound is {MAX_FLIGHT_STEPS:.0e}: shorten it or lower "
                "simulation.steps_per_cycle"
            )
            out.append(("duration", msg))
        g = self.settings.ground_altitude
        x0 = self.initial.position[0]
        if g is not None and not x0 > g:
            out.append(("initial.position", f"starts at X = {x0:g} m, at or below the ground ({g:g} m)"))
        out.extend(_initial_within_stop_rules(self.initial, self.settings))
        ctype = getattr(self.controller, "type", None)
        if getattr(self.controller, "needs_waypoints", False) and not self.waypoints:
            out.append(("waypoints", f"a {ctype} controller needs waypoints"))
        if getattr(self.controller, "fixed_commands", False):
            out.extend(_open_loop_within_limits(self.controller, self.vehicle))
        return out


def _initial_within_stop_rules(
    initial: InitialConditions, settings: SimulationSettings
) -> list[tuple[str, str]]:
    """An initial state the stop rules end at once (tilted beyond ``max_tilt_deg``, faster
    than ``max_speed``) is refused: the flight would be reported diverged at t = 0."""
    out = []
    att = initial.attitude_deg
    if all(math.isfinite(a) for a in att):
        # the stop rule's tilt, body x from up (inertial X): R[0, 0] of R = Rz(yaw) Ry(pitch)
        # Rx(roll) is cos(pitch) cos(yaw) (closed form: validate loads missions without numba)
        cos_tilt = math.cos(math.radians(att[1])) * math.cos(math.radians(att[2]))
        tilt = math.degrees(math.acos(max(-1.0, min(1.0, float(cos_tilt)))))
        if tilt > settings.max_tilt_deg:
            out.append(
                (
                    "initial.attitude_deg",
                    f"starts {tilt:.4g} deg from vertical, beyond simulation.max_tilt_deg = "
                    f"{settings.max_tilt_deg:g} deg (the flight would stop at once)",
                )
            )
    speed = math.sqrt(sum(v * v for v in initial.velocity))
    if math.isfinite(speed) and speed > settings.max_speed:
        out.append(
            (
                "initial.velocity",
                f"starts at {speed:.4g} m/s, beyond simulation.max_speed = {settings.max_speed:g} m/s "
                "(the flight would stop at once)",
            )
        )
    return out


def _open_loop_within_limits(spec, vehicle: Vehicle) -> list[tuple[str, str]]:
    """Open-loop commands against the vehicle's limits, on every element of every list."""
    from .aero.quasi_steady import hover_frequency

    out = []
    lim = vehicle.limits
    w0 = hover_frequency(vehicle)
    lo, hi = lim.omega_bounds(w0)
    for side in ("R", "L"):
        for name in ("omega", "delta", "eta"):
            seq = spec.per_wing(name, side)
            if not seq:
                continue
            key = (
                f"controller.{name}_{side}"
                if getattr(spec, f"{name}_{side}") is not None
                else f"controller.{name}"
            )
            for i, x in enumerate(seq):
                if name == "omega" and x > 0 and not lo <= x <= hi:
                    out.append(
                        (
                            key,
                            f"cycle {i}: {x / (2 * math.pi):g} Hz is outside the vehicle's limits "
                            f"[{lo / (2 * math.pi):.4g}, {hi / (2 * math.pi):.4g}] Hz",
                        )
                    )
                    break
                if name == "eta" and abs(x) > lim.eta_max:
                    out.append(
                        (
                            key,
                            f"cycle {i}: |eta| = {math.degrees(abs(x)):g} deg is beyond limits.eta_max = "
                            f"{math.degrees(lim.eta_max):g} deg",
                        )
                    )
                    break
                if name == "delta":
                    om = spec.per_wing("omega", side)
                    o = om[min(i, len(om) - 1)] if om else w0
                    if abs(x) > lim.delta_max_fraction * o * (1 + 1e-12):
                        out.append(
                            (
                                key,
                                f"cycle {i}: |delta| = {abs(x):g} rad/s is beyond limits.delta_max_fraction "
                                f"x omega = {lim.delta_max_fraction * o:g} rad/s",
                            )
                        )
                        break
    # keys above are dotted from the mission; check() reports them as they are
    return [(k, m) for k, m in out]
