"""Vehicle parameters as frozen SI dataclasses (the bottom floor: no I/O, no units parsing).

Frames (docs/theory/model.md, Sec. 2): body x up at hover (lift along +x), y toward the right wing, z fore/aft
(the direction the wings sweep). The body frame's origin is the centre of mass (CG).

The right wing root is at ``wing_root`` from the body box's centre; the left root is its mirror
image in y unless ``wing_root_left`` gives it. The left wing is the right one unless
``wing_left`` overrides some of its keys. ``cg`` offsets the centre of mass from the box's
centre, so that the roots, from the CG, move by ``-cg``. Without those three keys the vehicle
is mirror-symmetric, as it always was.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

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
        Span b (m) where the chord starts tapering linearly to zero at the tip (equal to
        ``length``: a rectangular wing).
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
        if np.isfinite(self.length) and self.taper_start >= 0 and not self.taper_start <= self.length:
            out.append(
                (
                    "taper_start",
                    f"taper_start must be at most length ({self.taper_start:g} m > {self.length:g} m; "
                    "equal: a rectangular wing)",
                )
            )
        if not 0 < self.alpha < np.pi / 2:
            out.append(("alpha", f"alpha must lie in (0, 90) deg, got {np.rad2deg(self.alpha):g} deg"))
        return out


@dataclass(frozen=True)
class WingOverride:
    """The keys of the left wing that differ from the right one (``wing_left``); a key left out
    (nan) is the right wing's."""

    chord: float = quantity("length", math.nan, doc="left chord c (default: the right wing's)", gt=0)
    taper_start: float = quantity(
        "length", math.nan, doc="left taper start b (default: the right wing's)", ge=0
    )
    length: float = quantity("length", math.nan, doc="left span R (default: the right wing's)", gt=0)
    alpha: float = quantity(
        "angle", math.nan, doc="left hinge angle, in (0, 90) deg (default: the right wing's)"
    )

    def over(self, wing: Wing) -> Wing:
        """``wing`` with the keys given here replaced."""
        given = {f.name: getattr(self, f.name) for f in fields(self) if not math.isnan(getattr(self, f.name))}
        return replace(wing, **given) if given else wing


@dataclass(frozen=True)
class Body:
    """Fuselage box extents (m) along body x (height), y (width), z (depth); the CG at its
    centre unless the vehicle's ``cg`` offsets it."""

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
class Aero:
    """Factors of the aerodynamic model that are not geometry.

    Parameters
    ----------
    induced_power_factor : float
        k in the induced power ``k T sqrt(T / (2 rho A))`` (dimensionless): 1 is the ideal
        actuator disk; flapping wings shed a non-uniform, unsteady wake and cost more. The
        default 1.2 is Ellington's estimate for hovering insects.
    """

    induced_power_factor: float = quantity(
        "number",
        1.2,
        doc="induced-power factor k (1: ideal actuator disk; 1.2: Ellington's hovering insects)",
        gt=0,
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
        Planform and hinge angle of the right wing (and of the left, unless ``wing_left``).
    wing_root : tuple of float
        Right wing root (m) from the box centre, body frame ``(dx, w/2, dz)``.
    wing_left : WingOverride or None
        The left wing's keys that differ from ``wing``; None: the mirror of the right wing.
    wing_root_left : tuple of float or None
        Left wing root (m) from the box centre, its own coordinates (y negative); None: the
        mirror of ``wing_root`` in y.
    cg : tuple of float or None
        Centre of mass (m) from the box centre; None: at the centre. The body frame's origin is
        the CG, so the roots from the CG are ``wing_root - cg`` (and the left's).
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
    aero : Aero
        Factors of the aerodynamic model (the induced-power factor).
    inertia_scale : float
        Factor on the principal moments of inertia (1: as given or the box's).
    """

    name: str = text(doc="label used in reports (default: the file name)")
    mass: float = quantity("mass", doc="mass; wing mass neglected", gt=0)
    body: Body = nested(Body, doc="fuselage box, CG at its centre", required=True)
    wing: Wing = nested(
        Wing,
        doc="planform and hinge of the right wing (the left is its mirror unless wing_left)",
        required=True,
    )
    wing_root: tuple[float, float, float] = vector(
        "length",
        doc="right wing root from the box centre (the CG unless cg), body axes; the left is mirrored in y",
        keys=("x", "y", "z"),
    )
    wing_left: WingOverride | None = nested(
        WingOverride,
        doc="left-wing keys that differ from wing (any of chord, taper_start, length, alpha)",
        optional=True,
    )
    wing_root_left: tuple[float, float, float] | None = vector(
        "length",
        None,
        doc="left wing root from the box centre in its own coordinates, y < 0 (default: wing_root mirrored)",
        keys=("x", "y", "z"),
    )
    cg: tuple[float, float, float] | None = vector(
        "length",
        None,
        doc="centre of mass from the box centre, inside the box (default: at the centre)",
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
    inertia_scale: float = quantity(
        "number",
        1.0,
        doc="factor on the principal moments of inertia, given or the box's (an inertia error of a "
        "tolerance study: sweep it)",
        gt=0,
        le=100,
    )
    description: str = text("", doc="free text, kept in the manifest")
    aero: Aero = nested(Aero, doc="aerodynamic model factors (induced power)")

    def check(self) -> list[tuple[str, str]]:
        out = []
        if np.isfinite(self.wing_root[1]) and not self.wing_root[1] > 0:
            out.append(("wing_root.y", "the right wing root must lie at positive y (half the body width)"))
        if self.wing_root_left is not None and np.isfinite(self.wing_root_left[1]):
            if not self.wing_root_left[1] < 0:
                out.append(
                    (
                        "wing_root_left.y",
                        "is the left root's own coordinate and must be negative (the mirror of "
                        f"wing_root.y = {self.wing_root[1] * 1e3:g} mm is {-self.wing_root[1] * 1e3:g} mm); "
                        f"got {self.wing_root_left[1] * 1e3:g} mm",
                    )
                )
        if self.wing_left is not None:
            right = self.wing.check()
            out += [(f"wing_left.{k}", m) for k, m in self.wing_of(-1).check() if (k, m) not in right]
        if self.cg is not None:
            box = (self.body.height, self.body.width, self.body.depth)
            for axis, c, size, name in zip("xyz", self.cg, box, ("height", "width", "depth"), strict=True):
                if np.isfinite(c) and np.isfinite(size) and not abs(c) < size / 2:
                    out.append(
                        (
                            f"cg.{axis}",
                            f"the centre of mass must lie inside the body box (|cg.{axis}| below half "
                            f"the body {name}, {size * 1e3 / 2:g} mm); got {c * 1e3:g} mm",
                        )
                    )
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
        """Principal moments of inertia (kg m^2): given, else a uniform box about its centre;
        times ``inertia_scale``."""
        if self.inertia is not None:
            out = np.asarray(self.inertia, dtype=float)
        else:
            h, w, d = self.body.height, self.body.width, self.body.depth
            m = self.mass
            out = np.array([m * (w**2 + d**2), m * (h**2 + d**2), m * (h**2 + w**2)]) / 12.0
        return out * self.inertia_scale if self.inertia_scale != 1.0 else out

    def wing_of(self, side: int) -> Wing:
        """The right (+1) or left (-1) wing: ``wing``, with the left's ``wing_left`` keys."""
        if side == 1 or self.wing_left is None:
            return self.wing
        return self.wing_left.over(self.wing)

    def root(self, side: int) -> np.ndarray:
        """Wing root position (m) from the CG, body frame; ``side`` +1 right, -1 left."""
        dx, hw, dz = self.wing_root
        if side == 1:
            r = np.array([dx, hw, dz], dtype=float)
        elif self.wing_root_left is not None:
            r = np.array(self.wing_root_left, dtype=float)
        else:
            r = np.array([dx, -hw, dz], dtype=float)
        return r - np.asarray(self.cg, dtype=float) if self.cg is not None else r

    def root_mirrored(self, side: int) -> tuple[float, float, float]:
        """The root from the CG in the mirrored form ``(dx, hw, dz)`` that the wing formulas use:
        the root is at ``(dx, side * hw, dz)``."""
        r = self.root(side)
        return float(r[0]), float(side * r[1]), float(r[2])

    @property
    def symmetric(self) -> bool:
        """Whether the left wing is the mirror image of the right one about the CG."""
        return self.wing_of(-1) == self.wing and self.root_mirrored(-1) == self.root_mirrored(1)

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
