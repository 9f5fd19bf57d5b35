"""Vehicle parameters as frozen SI dataclasses (the bottom floor: no I/O, no units parsing).

Frames (docs/theory/model.md, Sec. 2): body x up at hover (lift along +x), y toward the right wing, z fore/aft
(the direction the wings sweep). The right wing root is at ``wing_root``; the left root is
its mirror image in y.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .spec import field_problems, nested, quantity, text, vector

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

    chord: float = quantity("length", doc="chord c, constant from the root out to taper_start", gt=0)
    taper_start: float = quantity(
        "length", doc="span b where the chord starts tapering linearly to zero at the tip", ge=0
    )
    length: float = quantity("length", doc="span R from the root to the tip", gt=0)
    alpha: float = quantity(
        "angle", doc="angle between the chord and the stroke plane (passive hinge), in (0, 90) deg"
    )

    def check(self) -> list[tuple[str, str]]:
        out = []
        if np.isfinite(self.length) and self.taper_start >= 0 and not self.taper_start < self.length:
            out.append(
                (
                    "taper_start",
                    f"taper_start must be below length ({self.taper_start:g} m >= {self.length:g} m)",
                )
            )
        if not 0 < self.alpha < np.pi / 2:
            out.append(("alpha", f"alpha must lie in (0, 90) deg, got {np.rad2deg(self.alpha):g} deg"))
        return out


@dataclass(frozen=True)
class Body:
    """Fuselage box extents (m) along body x (height), y (width), z (depth); CG at its centre."""

    height: float = quantity("length", doc="box extent along body x (up at hover)", gt=0)
    width: float = quantity("length", doc="box extent along body y (toward the right wing)", gt=0)
    depth: float = quantity("length", doc="box extent along body z (fore/aft)", gt=0)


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

    delta_max_fraction: float = quantity(
        "number", 0.15, doc="largest |delta| as a fraction of omega (sigma is singular at 0.5)", gt=0
    )
    omega_min: float = quantity(
        "frequency", float("nan"), doc="lowest wingbeat frequency (default: from omega_range_fraction)", gt=0
    )
    omega_max: float = quantity(
        "frequency", float("nan"), doc="highest wingbeat frequency (default: from omega_range_fraction)", gt=0
    )
    omega_range_fraction: float = quantity(
        "number", 0.3, doc="without omega_min/omega_max: omega within omega0 (1 -/+ fraction)", gt=0, lt=1
    )
    eta_max: float = quantity("angle", float(np.deg2rad(10.0)), doc="largest |bias| eta", gt=0)

    def check(self) -> list[tuple[str, str]]:
        out = []
        if not self.delta_max_fraction < 0.5:
            out.append(("delta_max_fraction", "must be below 0.5 (sigma is singular at |delta| = omega/2)"))
        if (
            np.isfinite(self.omega_min)
            and np.isfinite(self.omega_max)
            and not self.omega_min < self.omega_max
        ):
            out.append(("", "need 0 < omega_min < omega_max"))
        if not self.eta_max < np.pi / 2:
            out.append(("eta_max", f"must be below 90 deg, got {np.rad2deg(self.eta_max):g} deg"))
        return out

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

    force: float = quantity("force", float("nan"), doc="force scale of rank reports (default: weight)", gt=0)
    moment: float = quantity(
        "moment", float("nan"), doc="moment scale of rank reports (default: weight x body height)", gt=0
    )
    bobweight_travel: float = quantity(
        "length", 0.5e-3, doc="largest CG shift along body z of the bobweight scheme", gt=0
    )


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

    name: str = text(doc="label used in reports (default: the file name)")
    mass: float = quantity("mass", doc="mass; wing mass neglected", gt=0)
    body: Body = nested(Body, doc="fuselage box, CG at its centre", required=True)
    wing: Wing = nested(
        Wing, doc="planform and hinge of the right wing (the left is its mirror)", required=True
    )
    wing_root: tuple[float, float, float] = vector(
        "length",
        doc="right wing root from the CG, body axes (the left is mirrored in y)",
        keys=("x", "y", "z"),
    )
    air_density: float = quantity("density", AIR_DENSITY_SEA_LEVEL, doc="air density", gt=0)
    gravity: float = quantity("acceleration", STANDARD_GRAVITY, doc="gravitational acceleration", gt=0)
    inertia: tuple[float, float, float] | None = vector(
        "inertia", None, doc="principal moments of inertia Ixx, Iyy, Izz (default: a uniform box)", gt=0
    )
    limits: Limits = nested(Limits, doc="actuator limits")
    scaling: Scaling = nested(Scaling, doc="scales of the rank reports")
    air_viscosity: float = quantity("viscosity", AIR_VISCOSITY, doc="dynamic viscosity of the air", gt=0)
    description: str = text("", doc="free text, kept in the manifest")

    def check(self) -> list[tuple[str, str]]:
        out = []
        if np.isfinite(self.wing_root[1]) and not self.wing_root[1] > 0:
            out.append(("wing_root.y", "the right wing root must lie at positive y (half the body width)"))
        if self.inertia is not None and all(np.isfinite(self.inertia)) and min(self.inertia) > 0:
            i = sorted(self.inertia)
            if i[2] > (i[0] + i[1]) * (1 + 1e-9):
                out.append(
                    (
                        "inertia",
                        "principal moments must satisfy the triangle inequality "
                        f"(largest {i[2]:.4g} > sum of the others {i[0] + i[1]:.4g} kg m^2)",
                    )
                )
        return out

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
    """Physical admissibility of a vehicle: (dotted field, message) for every violation (the
    bounds and checks declared in the specs above)."""
    return field_problems(v)
