"""Vehicle parameters as frozen SI dataclasses (the bottom floor: no I/O, no units parsing).

Frames (MODEL.md): body x up at hover (lift along +x), y toward the right wing, z fore/aft
(the direction the wings sweep). The right wing root is at ``wing_root``; the left root is
its mirror image in y.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

AIR_DENSITY_SEA_LEVEL = 1.225  # kg/m^3
STANDARD_GRAVITY = 9.81  # m/s^2 (the paper's value)
AIR_VISCOSITY = 1.81e-5  # Pa s, dynamic viscosity of air near 15-20 C


@dataclass(frozen=True)
class Wing:
    """Planform and hinge of one wing (both wings are mirror images).

    Parameters
    ----------
    chord : float
        Chord c (m), constant from the root out to ``taper_start``.
    taper_start : float
        Span b (m) where the chord starts tapering linearly to zero at the tip.
    length : float
        Span R (m) from the root to the tip.
    alpha : float
        Angle between the chord and the stroke plane (rad), set by the passive hinge.
    """

    chord: float
    taper_start: float
    length: float
    alpha: float


@dataclass(frozen=True)
class Body:
    """Fuselage box extents (m) along body x (height), y (width), z (depth); CG at its centre."""

    height: float
    width: float
    depth: float


@dataclass(frozen=True)
class Limits:
    """Actuator limits used by allocation, attainable sets and controllers.

    Parameters
    ----------
    delta_max_fraction : float
        Largest |delta| as a fraction of omega (dimensionless); sigma is singular at 0.5.
    omega_min, omega_max : float
        Wingbeat frequency bounds (rad/s). ``nan`` means "relative to hover", see
        ``omega_range_fraction``.
    omega_range_fraction : float
        Used when omega_min/omega_max are not given: omega0 * (1 -/+ fraction).
    eta_max : float
        Largest |bias| (rad).
    """

    delta_max_fraction: float = 0.15
    omega_min: float = float("nan")
    omega_max: float = float("nan")
    omega_range_fraction: float = 0.3
    eta_max: float = float(np.deg2rad(10.0))

    def omega_bounds(self, omega0: float) -> tuple[float, float]:
        """Frequency bounds (rad/s) given the hover frequency omega0 (rad/s)."""
        lo = self.omega_min if np.isfinite(self.omega_min) else omega0 * (1 - self.omega_range_fraction)
        hi = self.omega_max if np.isfinite(self.omega_max) else omega0 * (1 + self.omega_range_fraction)
        return float(lo), float(hi)


@dataclass(frozen=True)
class Scaling:
    """Scales for conditioning and attainable-set reports; ``nan`` means the default.

    Parameters
    ----------
    force : float
        Force scale (N); default the weight m g.
    moment : float
        Moment scale (N m); default the weight times the body height.
    bobweight_travel : float
        Largest CG shift (m) of the bobweight scheme along body z.
    """

    force: float = float("nan")
    moment: float = float("nan")
    bobweight_travel: float = 0.5e-3


@dataclass(frozen=True)
class Vehicle:
    """A flapping-wing vehicle, SI units.

    Parameters
    ----------
    name : str
        Label used in reports.
    mass : float
        Mass (kg); wing mass neglected.
    body : Body
        Box extents (m), used for the default inertia and output scaling.
    wing : Wing
        Planform and hinge angle.
    wing_root : tuple of float
        Right wing root (m) from the CG, body frame ``(dx, w/2, dz)``.
    air_density : float
        Air density (kg/m^3).
    gravity : float
        Gravitational acceleration (m/s^2).
    inertia : tuple of float or None
        Principal moments of inertia ``(Ixx, Iyy, Izz)`` (kg m^2); a uniform box by default.
    limits : Limits
        Actuator limits.
    scaling : Scaling
        Output scales of the rank reports and the bobweight travel.
    air_viscosity : float
        Dynamic viscosity of the air (Pa s), for Reynolds numbers.
    """

    name: str
    mass: float
    body: Body
    wing: Wing
    wing_root: tuple[float, float, float]
    air_density: float = AIR_DENSITY_SEA_LEVEL
    gravity: float = STANDARD_GRAVITY
    inertia: tuple[float, float, float] | None = None
    limits: Limits = field(default_factory=Limits)
    scaling: Scaling = field(default_factory=Scaling)
    air_viscosity: float = AIR_VISCOSITY

    @property
    def scaling_force(self) -> float:
        """Force scale (N): ``scaling.force`` or the weight."""
        return self.scaling.force if np.isfinite(self.scaling.force) else self.weight

    @property
    def scaling_moment(self) -> float:
        """Moment scale (N m): ``scaling.moment`` or weight x body height."""
        if np.isfinite(self.scaling.moment):
            return self.scaling.moment
        return self.weight * self.body.height

    @property
    def scaling_bobweight_travel(self) -> float:
        """Bobweight CG travel (m)."""
        return self.scaling.bobweight_travel

    @property
    def weight(self) -> float:
        """Weight m*g (N)."""
        return self.mass * self.gravity

    @property
    def inertia_diag(self) -> np.ndarray:
        """Principal moments of inertia (kg m^2): given, else a uniform box about its centre."""
        if self.inertia is not None:
            return np.asarray(self.inertia, dtype=float)
        h, w, d = self.body.height, self.body.width, self.body.depth
        m = self.mass
        return np.array([m * (w**2 + d**2), m * (h**2 + d**2), m * (h**2 + w**2)]) / 12.0

    def root(self, side: int) -> np.ndarray:
        """Wing root position (m) from the CG; ``side`` +1 right, -1 left."""
        dx, hw, dz = self.wing_root
        return np.array([dx, side * hw, dz], dtype=float)

    def replace(self, **changes) -> Vehicle:
        """A copy with some fields changed (dataclasses.replace)."""
        return replace(self, **changes)


def paper_vehicle() -> Vehicle:
    """The vehicle of the paper's Table 2 (Oppenheimer, Doman, Sigthorsson 2011)."""
    return Vehicle(
        name="paper-2011",
        mass=90e-6,
        body=Body(height=14e-3, width=8e-3, depth=3e-3),
        wing=Wing(chord=4e-3, taper_start=3e-3, length=15e-3, alpha=float(np.deg2rad(45.0))),
        wing_root=(2e-3, 4e-3, 0.0),
    )


def vehicle_problems(v: Vehicle) -> list[tuple[str, str]]:
    """Physical admissibility of a vehicle: (dotted field, message) for every violation."""
    out = []

    def finite_pos(path, x):
        if not (np.isfinite(x) and x > 0):
            out.append((path, f"must be positive and finite, got {x!r}"))

    finite_pos("mass", v.mass)
    for k in ("height", "width", "depth"):
        finite_pos(f"body.{k}", getattr(v.body, k))
    finite_pos("wing.chord", v.wing.chord)
    finite_pos("wing.length", v.wing.length)
    if not (np.isfinite(v.wing.taper_start) and v.wing.taper_start >= 0):
        out.append(("wing.taper_start", f"must not be negative, got {v.wing.taper_start!r}"))
    elif np.isfinite(v.wing.length) and not v.wing.taper_start < v.wing.length:
        out.append(
            (
                "wing.taper_start",
                f"taper_start must be below length ({v.wing.taper_start:g} m >= {v.wing.length:g} m)",
            )
        )
    if not (0 < v.wing.alpha < np.pi / 2):
        out.append(("wing.alpha", f"alpha must lie in (0, 90) deg, got {np.rad2deg(v.wing.alpha):g} deg"))
    if not (np.isfinite(v.wing_root[1]) and v.wing_root[1] > 0):
        out.append(("wing_root.y", "the right wing root must lie at positive y"))
    finite_pos("air_density", v.air_density)
    finite_pos("gravity", v.gravity)
    if not 0 < v.limits.delta_max_fraction < 0.5:
        out.append(("limits.delta_max_fraction", "must lie in (0, 0.5)"))
    return out
