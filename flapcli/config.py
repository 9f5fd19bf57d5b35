"""Configuration files: safe YAML with line numbers, units, schemas (files become dataclasses).

Every physical quantity in a file is a bare number in SI or a string with a unit ("90 mg",
"4 mm", "45 deg", "120 Hz"); it is converted to SI once, here. Unknown keys are errors. All
problems of a file are collected, each with the file, the key path and, where YAML gives it,
the line, before anything runs.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from .vehicle import AIR_DENSITY_SEA_LEVEL, STANDARD_GRAVITY, Body, Limits, Vehicle, Wing

MAX_FILE_BYTES = 1_000_000  # a config is a few kB; anything larger is refused unread
MAX_EXPANDED_NODES = 200_000  # alias expansion budget ("billion laughs" fails fast)
ALLOWED_TAGS = {"tag:yaml.org,2002:" + t for t in ("str", "int", "float", "bool", "null", "map", "seq")}


# --------------------------------------------------------------------------- problems
@dataclass(frozen=True)
class Problem:
    """One problem in one file: ``file:line: key.path: message``."""

    file: str
    path: str
    message: str
    line: int | None = None

    def __str__(self) -> str:
        loc = f"{self.file}:{self.line}" if self.line else self.file
        key = f" {self.path}:" if self.path else ""
        return f"{loc}:{key} {self.message}"


class ConfigError(Exception):
    """Raised with every problem found in one or more files."""

    def __init__(self, problems: list[Problem]):
        self.problems = list(problems)
        super().__init__("\n".join(str(p) for p in self.problems))


def _path_str(path: tuple) -> str:
    out = ""
    for p in path:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else str(p))
    return out


# --------------------------------------------------------------------------- YAML
@dataclass
class Document:
    """A parsed YAML document: plain data plus the line of every key path."""

    file: str
    data: Any
    lines: dict = field(default_factory=dict)
    path: Path | None = None


def _convert(node, loader, path, lines, budget, file) -> Any:
    budget[0] += 1
    if budget[0] > MAX_EXPANDED_NODES:
        raise ConfigError(
            [
                Problem(
                    file,
                    "",
                    f"document expands to more than {MAX_EXPANDED_NODES} nodes (alias bomb?)",
                    node.start_mark.line + 1,
                )
            ]
        )
    lines.setdefault(path, node.start_mark.line + 1)
    if node.tag not in ALLOWED_TAGS:
        raise ConfigError(
            [
                Problem(
                    file,
                    _path_str(path),
                    f"YAML tag {node.tag!r} is not allowed (plain data only)",
                    node.start_mark.line + 1,
                )
            ]
        )
    if isinstance(node, yaml.MappingNode):
        out = {}
        for key_node, value_node in node.value:
            if not isinstance(key_node, yaml.ScalarNode):
                raise ConfigError(
                    [
                        Problem(
                            file,
                            _path_str(path),
                            "mapping keys must be plain scalars",
                            key_node.start_mark.line + 1,
                        )
                    ]
                )
            key = loader.construct_object(key_node)
            if key == "<<":
                raise ConfigError(
                    [
                        Problem(
                            file,
                            _path_str(path),
                            "merge keys '<<' are not supported",
                            key_node.start_mark.line + 1,
                        )
                    ]
                )
            key = str(key)
            if key in out:
                raise ConfigError(
                    [
                        Problem(
                            file,
                            _path_str(path + (key,)),
                            "duplicate key",
                            key_node.start_mark.line + 1,
                        )
                    ]
                )
            lines[path + (key,)] = key_node.start_mark.line + 1
            out[key] = _convert(value_node, loader, path + (key,), lines, budget, file)
        return out
    if isinstance(node, yaml.SequenceNode):
        return [_convert(n, loader, path + (i,), lines, budget, file) for i, n in enumerate(node.value)]
    return loader.construct_object(node)


def load_yaml(path: str | os.PathLike) -> Document:
    """Read a YAML file safely: plain data, no tags, no duplicate keys, bounded size.

    Raises
    ------
    ConfigError
        With one problem naming the file (and line) when the file cannot be used.
    """
    p = Path(path)
    file = str(path)
    if not p.exists():
        raise ConfigError([Problem(file, "", "file not found")])
    if not p.is_file():
        raise ConfigError([Problem(file, "", "not a regular file")])
    size = p.stat().st_size
    if size > MAX_FILE_BYTES:
        raise ConfigError(
            [Problem(file, "", f"file is {size} bytes; configs are limited to {MAX_FILE_BYTES} bytes")]
        )
    try:
        text = p.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError([Problem(file, "", f"not UTF-8 text ({exc.reason})")]) from None
    if not text.strip():
        raise ConfigError([Problem(file, "", "file is empty")])
    loader = yaml.SafeLoader(text)
    try:
        node = loader.get_single_node()
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark
        msg = f"invalid YAML: {exc.problem}" + (f" ({exc.context})" if exc.context else "")
        raise ConfigError([Problem(file, "", msg, mark.line + 1 if mark else None)]) from None
    except yaml.YAMLError as exc:
        raise ConfigError([Problem(file, "", f"invalid YAML: {exc}")]) from None
    finally:
        loader.dispose()
    if node is None:
        raise ConfigError([Problem(file, "", "file holds no YAML document")])
    lines: dict = {}
    data = _convert(node, yaml.SafeLoader(""), (), lines, [0], file)
    return Document(file=file, data=data, lines=lines, path=p)


# --------------------------------------------------------------------------- units
_UREG = None

#: kind -> (SI unit, pint dimensionality, example)
QUANTITY_KINDS = {
    "length": ("m", "[length]", "4 mm"),
    "mass": ("kg", "[mass]", "90 mg"),
    "angle": ("rad", "", "45 deg"),
    "time": ("s", "[time]", "2 s"),
    "density": ("kg/m^3", "[mass] / [length] ** 3", "1.225 kg/m^3"),
    "acceleration": ("m/s^2", "[length] / [time] ** 2", "9.81 m/s^2"),
    "velocity": ("m/s", "[length] / [time]", "0.1 m/s"),
    "angular_rate": ("rad/s", "1 / [time]", "10 deg/s"),
    "frequency": ("rad/s", "1 / [time]", "120 Hz"),
    "inertia": ("kg*m^2", "[mass] * [length] ** 2", "1.6e-9 kg*m^2"),
    "force": ("N", "[length] * [mass] / [time] ** 2", "0.9 mN"),
    "moment": ("N*m", "[length] ** 2 * [mass] / [time] ** 2", "12 uN*m"),
    "dimensionless": ("", "", "0.1"),
}


def units():
    """The shared pint registry (created on first use: units are parsed only at load)."""
    global _UREG
    if _UREG is None:
        import pint

        _UREG = pint.UnitRegistry()
    return _UREG


def _article(word: str) -> str:
    return "an" if word[:1] in "aeiou" else "a"


def parse_quantity(value: Any, kind: str) -> float:
    """Convert a bare SI number or a unit string to an SI float.

    Frequencies in Hz (cycles per second) become rad/s (times 2 pi); rad/s stays.

    Raises
    ------
    ValueError
        With a one-line reason (wrong type, unknown unit, wrong dimension, not finite).
    """
    si_unit, dim, example = QUANTITY_KINDS[kind]
    if isinstance(value, bool):
        raise ValueError(f"expected a {kind.replace('_', ' ')} (e.g. {example!r}), got {value!r}")
    if isinstance(value, (int, float)):
        out = float(value)
    elif isinstance(value, str):
        ureg = units()
        try:
            q = ureg.Quantity(value.strip())
        except Exception:
            raise ValueError(f"cannot read {value!r} as a quantity (e.g. {example!r})") from None
        if not isinstance(q, ureg.Quantity):
            out = float(q)
        else:
            qdim = str(q.dimensionality)
            # compare dimensionalities, not their strings (pint orders the factors its own way:
            # '[mass] * [length] ** 2 / [time] ** 2' for a moment)
            want = ureg.Quantity(1, si_unit).dimensionality if si_unit else ureg.dimensionless.dimensionality
            if q.dimensionality != want:
                raise ValueError(
                    f"{value!r} is not {_article(kind)} {kind.replace('_', ' ')} "
                    f"(its dimension is {qdim}; e.g. {example!r})"
                )
            if kind != "dimensionless" and q.unitless and not isinstance(value, (int, float)):
                if kind not in ("angle",):
                    raise ValueError(f"{value!r} has no unit (e.g. {example!r})")
            if kind == "frequency" and "hertz" in str(q.units):
                out = float(q.to("Hz").magnitude) * 2 * math.pi
            elif kind in ("frequency", "angular_rate"):
                out = float(q.to("rad/s").magnitude)
            elif si_unit:
                out = float(q.to(si_unit).magnitude)
            else:
                out = float(q.to("dimensionless").magnitude)
    else:
        raise ValueError(
            f"expected a {kind.replace('_', ' ')} (e.g. {example!r}), got {type(value).__name__}"
        )
    if not math.isfinite(out):
        raise ValueError(f"{value!r} is not finite")
    return out


# --------------------------------------------------------------------------- reader
class Reader:
    """Walks a document, converting fields and collecting problems instead of stopping."""

    def __init__(self, doc: Document):
        self.doc = doc
        self.problems: list[Problem] = []

    def error(self, path: tuple, message: str) -> None:
        """Record a problem (once: the same key and message are not repeated)."""
        line = None
        for k in range(len(path), -1, -1):
            line = self.doc.lines.get(tuple(path[:k]))
            if line:
                break
        p = Problem(self.doc.file, _path_str(path), message, line)
        if p not in self.problems:
            self.problems.append(p)

    def mapping(self, obj, path: tuple, allowed: set, required: set = frozenset()) -> dict:
        """Check ``obj`` is a mapping with only ``allowed`` keys and all ``required`` ones."""
        if not isinstance(obj, dict):
            self.error(path, f"expected a mapping, got {type(obj).__name__}")
            return {}
        for key in obj:
            if key not in allowed:
                hint = _closest(key, allowed)
                self.error(path + (key,), "unknown key" + (f" (did you mean {hint!r}?)" if hint else ""))
        for key in sorted(required):
            if key not in obj:
                self.error(path + (key,), "missing required key")
        return obj

    def quantity(
        self,
        obj: dict,
        path: tuple,
        key: str,
        kind: str,
        default=None,
        positive: bool = False,
        nonnegative: bool = False,
        required: bool = True,
    ):
        """Read ``obj[key]`` as an SI float; returns ``default`` (or nan) on problems."""
        if key not in obj:
            if default is None and required:
                self.error(path + (key,), "missing required key")
                return math.nan
            return default
        try:
            value = parse_quantity(obj[key], kind)
        except ValueError as exc:
            self.error(path + (key,), str(exc))
            return math.nan
        if positive and not value > 0:
            self.error(path + (key,), f"must be positive, got {obj[key]!r}")
        elif nonnegative and value < 0:
            self.error(path + (key,), f"must not be negative, got {obj[key]!r}")
        return value

    def vector(self, obj: dict, path: tuple, key: str, kind: str, n: int = 3, default=None):
        if key not in obj:
            if default is None:
                self.error(path + (key,), "missing required key")
                return (math.nan,) * n
            return tuple(default)
        seq = obj[key]
        if not isinstance(seq, list) or len(seq) != n:
            self.error(path + (key,), f"expected a list of {n} values")
            return (math.nan,) * n
        out = []
        for i, v in enumerate(seq):
            try:
                out.append(parse_quantity(v, kind))
            except ValueError as exc:
                self.error(path + (key, i), str(exc))
                out.append(math.nan)
        return tuple(out)

    def choice(self, obj: dict, path: tuple, key: str, options: tuple, default: str):
        value = obj.get(key, default)
        if value not in options:
            self.error(path + (key,), f"must be one of {', '.join(options)}; got {value!r}")
            return default
        return value

    def integer(self, obj: dict, path: tuple, key: str, default: int, lo: int = 1, hi: int = 10**9):
        value = obj.get(key, default)
        if isinstance(value, bool) or not isinstance(value, int):
            self.error(path + (key,), f"expected a whole number, got {value!r}")
            return default
        if not lo <= value <= hi:
            self.error(path + (key,), f"must be between {lo} and {hi}, got {value}")
            return default
        return value

    def raise_if_problems(self) -> None:
        if self.problems:
            raise ConfigError(self.problems)


def _closest(key: str, allowed) -> str | None:
    import difflib

    m = difflib.get_close_matches(str(key), [str(a) for a in allowed], n=1, cutoff=0.6)
    return m[0] if m else None


# --------------------------------------------------------------------------- vehicle
VEHICLE_KEYS = {
    "name",
    "mass",
    "body",
    "wing",
    "wing_root",
    "air_density",
    "gravity",
    "inertia",
    "limits",
    "description",
}
LIMIT_KEYS = {"delta_max_fraction", "omega_min", "omega_max", "omega_range_fraction", "eta_max"}


def read_vehicle(r: Reader, data, path: tuple = (), default_name: str = "vehicle") -> Vehicle | None:
    """Build a :class:`Vehicle` from a mapping, recording every problem in ``r``."""
    n0 = len(r.problems)
    obj = r.mapping(data, path, VEHICLE_KEYS, {"mass", "body", "wing", "wing_root"})
    if not obj:
        return None
    name = obj.get("name", default_name)
    if not isinstance(name, str) or not name.strip():
        r.error(path + ("name",), "must be a non-empty string")
        name = default_name
    mass = r.quantity(obj, path, "mass", "mass", positive=True)
    body_obj = (
        r.mapping(
            obj.get("body", {}),
            path + ("body",),
            {"height", "width", "depth"},
            {"height", "width", "depth"},
        )
        if "body" in obj
        else {}
    )
    bp = path + ("body",)
    body = (
        Body(*(r.quantity(body_obj, bp, k, "length", positive=True) for k in ("height", "width", "depth")))
        if body_obj
        else None
    )
    wp = path + ("wing",)
    wing_obj = (
        r.mapping(
            obj.get("wing", {}),
            wp,
            {"chord", "taper_start", "length", "alpha"},
            {"chord", "taper_start", "length", "alpha"},
        )
        if "wing" in obj
        else {}
    )
    wing = None
    if wing_obj:
        chord = r.quantity(wing_obj, wp, "chord", "length", positive=True)
        b = r.quantity(wing_obj, wp, "taper_start", "length", nonnegative=True)
        R = r.quantity(wing_obj, wp, "length", "length", positive=True)
        alpha = r.quantity(wing_obj, wp, "alpha", "angle")
        if math.isfinite(b) and math.isfinite(R) and R > 0 and not b < R:
            r.error(wp + ("taper_start",), f"taper_start must be below length ({b:g} m >= {R:g} m)")
        if math.isfinite(alpha) and not 0 < alpha < math.pi / 2:
            r.error(wp + ("alpha",), f"alpha must lie in (0, 90) deg, got {math.degrees(alpha):g} deg")
        wing = Wing(chord=chord, taper_start=b, length=R, alpha=alpha)
    rp = path + ("wing_root",)
    root_obj = (
        r.mapping(obj.get("wing_root", {}), rp, {"x", "y", "z"}, {"x", "y", "z"})
        if "wing_root" in obj
        else {}
    )
    root = tuple(r.quantity(root_obj, rp, k, "length") for k in ("x", "y", "z")) if root_obj else None
    if root and math.isfinite(root[1]) and not root[1] > 0:
        r.error(rp + ("y",), "the right wing root must lie at positive y (half the body width)")
    rho = r.quantity(obj, path, "air_density", "density", default=AIR_DENSITY_SEA_LEVEL, positive=True)
    g = r.quantity(obj, path, "gravity", "acceleration", default=STANDARD_GRAVITY, positive=True)
    inertia = None
    if "inertia" in obj:
        inertia = r.vector(obj, path, "inertia", "inertia")
        if any(math.isfinite(v) and v <= 0 for v in inertia):
            r.error(path + ("inertia",), "principal moments of inertia must be positive")
    limits = Limits()
    if "limits" in obj:
        lp = path + ("limits",)
        lo = r.mapping(obj["limits"], lp, LIMIT_KEYS)
        if lo:
            d = Limits()
            frac = r.quantity(
                lo,
                lp,
                "delta_max_fraction",
                "dimensionless",
                default=d.delta_max_fraction,
                positive=True,
            )
            if math.isfinite(frac) and not frac < 0.5:
                r.error(
                    lp + ("delta_max_fraction",),
                    "must be below 0.5 (sigma is singular at |delta| = omega/2)",
                )
            limits = Limits(
                delta_max_fraction=frac,
                omega_min=r.quantity(lo, lp, "omega_min", "frequency", default=math.nan, required=False),
                omega_max=r.quantity(lo, lp, "omega_max", "frequency", default=math.nan, required=False),
                omega_range_fraction=r.quantity(
                    lo,
                    lp,
                    "omega_range_fraction",
                    "dimensionless",
                    default=d.omega_range_fraction,
                    positive=True,
                ),
                eta_max=r.quantity(lo, lp, "eta_max", "angle", default=d.eta_max, positive=True),
            )
            if (
                math.isfinite(limits.omega_min)
                and math.isfinite(limits.omega_max)
                and not 0 < limits.omega_min < limits.omega_max
            ):
                r.error(lp, "need 0 < omega_min < omega_max")
    if len(r.problems) > n0 or body is None or wing is None or root is None:
        return None
    return Vehicle(
        name=name,
        mass=mass,
        body=body,
        wing=wing,
        wing_root=root,
        air_density=rho,
        gravity=g,
        inertia=inertia,
        limits=limits,
    )


def load_vehicle(path: str | os.PathLike) -> Vehicle:
    """Load and validate a vehicle file. Raises :class:`ConfigError` with every problem."""
    doc = load_yaml(path)
    r = Reader(doc)
    vehicle = read_vehicle(r, doc.data, default_name=Path(path).stem)
    r.raise_if_problems()
    return vehicle


def vehicle_to_dict(vehicle: Vehicle) -> dict:
    """The resolved vehicle in SI, as plain data (for manifests and sweeps)."""
    from dataclasses import asdict

    d = asdict(vehicle)
    d["wing_root"] = dict(zip(("x", "y", "z"), vehicle.wing_root, strict=True))
    d["units"] = "SI (m, kg, s, rad)"
    return d


def resolve_relative(base_file: Path, ref: str) -> Path:
    """A path named in a file, relative to that file's folder."""
    p = Path(ref)
    return p if p.is_absolute() else (base_file.parent / p)


def path_escapes(base_file: Path, target: Path) -> bool:
    """True when ``target`` resolves outside the folder of ``base_file`` (via '..' or symlinks)."""
    try:
        target.resolve().relative_to(base_file.resolve().parent)
        return False
    except ValueError:
        return True


# --------------------------------------------------------------------------- mission
MAX_MISSION_DURATION = 600.0  # s: a sane bound for a wingbeat-resolved flight
MISSION_KEYS = {
    "name",
    "description",
    "vehicle",
    "duration",
    "initial",
    "controller",
    "simulation",
    "waypoints",
}
INITIAL_KEYS = {"position", "attitude_deg", "velocity", "rates", "on_orbit"}
SIM_KEYS = {
    "model",
    "blade_elements",
    "steps_per_cycle",
    "max_tilt_deg",
    "ground_altitude",
    "max_speed",
    "record_every",
}
OPEN_LOOP_KEYS = {
    "type",
    "omega",
    "omega_R",
    "omega_L",
    "delta",
    "delta_R",
    "delta_L",
    "eta",
    "eta_R",
    "eta_L",
}
WINGBEAT_KEYS = {
    "type",
    "allocation",
    "position_bandwidth",
    "attitude_bandwidth",
    "heading",
    "weights",
    "lqr",
    "integral",
    "feedback",
    "design_model",
    "tolerance",
    "phase_yaw",
}
DESIGN_MODELS = ("flown", "quasi_steady", "averaged")
TOLERANCE_KEYS = {"position", "attitude"}
WAYPOINT_KEYS = {"time", "position", "heading"}


@dataclass(frozen=True)
class Waypoint:
    """Inertial position (m) to reach at ``time`` (s); optional heading (rad)."""

    time: float
    position: tuple[float, float, float]
    heading: float | None = None


@dataclass(frozen=True)
class Mission:
    """A flight: vehicle, duration (s), initial conditions, controller spec, numerics."""

    name: str
    vehicle: Vehicle
    duration: float
    initial: Any
    settings: Any
    controller: dict
    waypoints: tuple[Waypoint, ...] = ()
    vehicle_source: str = "inline"
    vehicle_path_escapes: bool = False


def _read_vehicle_ref(r: Reader, doc: Document, ref, path: tuple):
    """A vehicle given as a path (relative to the mission file) or inline."""
    if isinstance(ref, dict):
        return read_vehicle(r, ref, path), "inline", False
    if not isinstance(ref, str) or not ref.strip():
        r.error(path, "expected a vehicle file path or an inline vehicle mapping")
        return None, "", False
    target = resolve_relative(doc.path, ref)
    escapes = path_escapes(doc.path, target)
    try:
        vdoc = load_yaml(target)
    except ConfigError as exc:
        for p in exc.problems:
            r.problems.append(
                Problem(p.file, p.path, p.message + f" (referenced by {doc.file}: {_path_str(path)})", p.line)
            )
        return None, str(target), escapes
    vr = Reader(vdoc)
    veh = read_vehicle(vr, vdoc.data, default_name=Path(target).stem)
    r.problems.extend(vr.problems)
    return veh, str(target), escapes


def _sequence(r: Reader, obj: dict, path: tuple, key: str, kind: str, default):
    """A quantity or a list of them (applied cycle by cycle, the last one held)."""
    if key not in obj:
        return default
    val = obj[key]
    items = val if isinstance(val, list) else [val]
    if not items:
        r.error(path + (key,), "empty list")
        return default
    out = []
    for i, v in enumerate(items):
        try:
            out.append(parse_quantity(v, kind))
        except ValueError as exc:
            r.error(path + ((key, i) if isinstance(val, list) else (key,)), str(exc))
            out.append(math.nan)
    return tuple(out)


def read_mission(r: Reader, doc: Document, data=None, path: tuple = ()) -> Mission | None:
    """Build a :class:`Mission`, recording every problem in ``r``."""
    from .sim import InitialConditions, SimulationSettings

    data = doc.data if data is None else data
    obj = r.mapping(data, path, MISSION_KEYS, {"vehicle", "duration"})
    if not obj:
        return None
    n0 = len(r.problems)
    vehicle, vsrc, escapes = (None, "", False)
    if "vehicle" in obj:
        vehicle, vsrc, escapes = _read_vehicle_ref(r, doc, obj["vehicle"], path + ("vehicle",))
    duration = r.quantity(obj, path, "duration", "time", positive=True)
    if math.isfinite(duration) and duration > MAX_MISSION_DURATION:
        r.error(
            path + ("duration",), f"{duration:g} s is beyond the sane bound of {MAX_MISSION_DURATION:g} s"
        )
    ip = path + ("initial",)
    io = r.mapping(obj.get("initial", {}), ip, INITIAL_KEYS)
    on_orbit = io.get("on_orbit", True)
    if not isinstance(on_orbit, bool):
        r.error(ip + ("on_orbit",), "expected true or false")
        on_orbit = True
    att = io.get("attitude_deg", [0, 0, 0])
    if not (
        isinstance(att, list)
        and len(att) == 3
        and all(isinstance(a, (int, float)) and not isinstance(a, bool) and math.isfinite(a) for a in att)
    ):
        r.error(ip + ("attitude_deg",), "expected three finite numbers (roll, pitch, yaw in deg)")
        att = [0, 0, 0]
    initial = InitialConditions(
        position=r.vector(io, ip, "position", "length", default=(0.0, 0.0, 0.0)),
        attitude_deg=tuple(float(a) for a in att),
        velocity=r.vector(io, ip, "velocity", "velocity", default=(0.0, 0.0, 0.0)),
        rates=r.vector(io, ip, "rates", "angular_rate", default=(0.0, 0.0, 0.0)),
        on_orbit=on_orbit,
    )
    sp = path + ("simulation",)
    so = r.mapping(obj.get("simulation", {}), sp, SIM_KEYS)
    d = SimulationSettings()
    ground = None
    if "ground_altitude" in so:
        ground = r.quantity(so, sp, "ground_altitude", "length")
    settings = SimulationSettings(
        model=r.choice(so, sp, "model", ("truth", "quasi_steady", "averaged"), d.model),
        blade_elements=r.integer(so, sp, "blade_elements", d.blade_elements, lo=2, hi=400),
        steps_per_cycle=r.integer(so, sp, "steps_per_cycle", d.steps_per_cycle, lo=8, hi=4000),
        max_tilt_deg=r.quantity(
            so, sp, "max_tilt_deg", "dimensionless", default=d.max_tilt_deg, positive=True
        ),
        ground_altitude=ground,
        max_speed=r.quantity(so, sp, "max_speed", "velocity", default=d.max_speed, positive=True),
        record_every=r.integer(so, sp, "record_every", d.record_every, lo=1, hi=1000),
    )
    waypoints = []
    if "waypoints" in obj:
        wl = obj["waypoints"]
        wp_path = path + ("waypoints",)
        if not isinstance(wl, list) or not wl:
            r.error(wp_path, "expected a non-empty list of waypoints")
        else:
            last = -math.inf
            for i, w in enumerate(wl):
                pp = wp_path + (i,)
                wo = r.mapping(w, pp, WAYPOINT_KEYS, {"time", "position"})
                if not wo:
                    continue
                tw = r.quantity(wo, pp, "time", "time", nonnegative=True)
                if math.isfinite(tw):
                    if not tw > last:
                        r.error(pp + ("time",), "waypoint times must increase")
                    if math.isfinite(duration) and tw > duration:
                        r.error(
                            pp + ("time",),
                            f"waypoint time {tw:g} s is after the end of the mission ({duration:g} s)",
                        )
                    last = tw
                pos = r.vector(wo, pp, "position", "length")
                hd = r.quantity(wo, pp, "heading", "angle", required=False) if "heading" in wo else None
                waypoints.append(Waypoint(tw, pos, hd))
    ctl_default = "wingbeat" if waypoints else "open_loop"
    cp = path + ("controller",)
    co = obj.get("controller", {"type": ctl_default})
    if not isinstance(co, dict):
        r.error(cp, "expected a mapping")
        co = {"type": ctl_default}
    ctype = co.get("type", ctl_default)
    controller: dict = {"type": ctype}
    if ctype == "open_loop":
        r.mapping(co, cp, OPEN_LOOP_KEYS)
        for name, kind in (("omega", "frequency"), ("delta", "angular_rate"), ("eta", "angle")):
            both = _sequence(r, co, cp, name, kind, None)
            for side in ("R", "L"):
                seq = _sequence(r, co, cp, f"{name}_{side}", kind, both)
                if seq is not None:
                    controller[f"{name}_{side}"] = seq
                    if name == "omega" and any(math.isfinite(s) and s < 0 for s in seq):
                        r.error(cp + (f"{name}_{side}",), "frequencies must not be negative")
        for side in ("R", "L"):
            om = controller.get(f"omega_{side}")
            de = controller.get(f"delta_{side}")
            if om and de:
                for o, dl in zip(om, de, strict=False):
                    if o > 0 and not abs(dl) < 0.5 * o:
                        r.error(
                            cp + (f"delta_{side}",),
                            f"|delta| = {abs(dl):g} rad/s must stay below omega/2 = {o / 2:g} rad/s",
                        )
                        break
    elif ctype == "wingbeat":
        r.mapping(co, cp, WINGBEAT_KEYS)
        controller.update({k: v for k, v in co.items() if k != "type"})
        alloc = co.get("allocation", "hover")
        if alloc not in ("hover", "scheduled"):
            r.error(cp + ("allocation",), f"must be one of hover, scheduled; got {alloc!r}")
        controller["design_model"] = r.choice(co, cp, "design_model", DESIGN_MODELS, "flown")
        if "tolerance" in co:
            tp = cp + ("tolerance",)
            to = r.mapping(co["tolerance"], tp, TOLERANCE_KEYS)
            tol = {}
            if "position" in to:
                tol["position"] = r.quantity(to, tp, "position", "length", positive=True)
            if "attitude" in to:
                tol["attitude"] = r.quantity(to, tp, "attitude", "angle", positive=True)
            controller["tolerance"] = tol
        if "phase_yaw" in co:
            controller["phase_yaw"] = r.quantity(co, cp, "phase_yaw", "moment")
        if not waypoints:
            r.error(path + ("waypoints",), "a wingbeat controller needs waypoints")
    else:
        r.error(cp + ("type",), f"must be one of open_loop, wingbeat; got {ctype!r}")
    if len(r.problems) > n0 or vehicle is None:
        return None
    name = obj.get("name", Path(doc.file).stem)
    return Mission(
        name=str(name),
        vehicle=vehicle,
        duration=duration,
        initial=initial,
        settings=settings,
        controller=controller,
        waypoints=tuple(waypoints),
        vehicle_source=vsrc,
        vehicle_path_escapes=escapes,
    )


def load_mission(path: str | os.PathLike) -> Mission:
    doc = load_yaml(path)
    r = Reader(doc)
    m = read_mission(r, doc)
    r.raise_if_problems()
    return m


def mission_to_dict(m: Mission) -> dict:
    from dataclasses import asdict

    return {
        "name": m.name,
        "vehicle": vehicle_to_dict(m.vehicle),
        "vehicle_source": m.vehicle_source,
        "vehicle_path_escapes": m.vehicle_path_escapes,
        "duration_s": m.duration,
        "initial": asdict(m.initial),
        "simulation": asdict(m.settings),
        "controller": m.controller,
        "waypoints": [asdict(w) for w in m.waypoints],
    }


# --------------------------------------------------------------------------- sweep
SWEEP_KEYS = {
    "name",
    "description",
    "vehicle",
    "design",
    "samples",
    "seed",
    "parameters",
    "metrics",
    "fly",
    "batch_size",
}
PARAM_KEYS = {"values", "start", "stop", "num", "low", "high", "distribution", "mean", "std"}


def read_sweep(r: Reader, doc: Document):
    """Build a :class:`flapcli.sweep.SweepSpec`, recording every problem in ``r``."""
    import numpy as np

    from .sweep import METRICS, PARAMETER_KINDS, ParameterSpec, SweepSpec

    obj = r.mapping(doc.data, (), SWEEP_KEYS, {"vehicle", "parameters"})
    if not obj:
        return None
    n0 = len(r.problems)
    base = None
    if "vehicle" in obj:
        base, _, _ = _read_vehicle_ref(r, doc, obj["vehicle"], ("vehicle",))
    design = r.choice(obj, (), "design", ("grid", "lhs", "random"), "grid")
    samples = r.integer(obj, (), "samples", 100, lo=1, hi=10_000_000)
    seed = r.integer(obj, (), "seed", 1, lo=0, hi=2**32 - 1)
    batch = r.integer(obj, (), "batch_size", 512, lo=1, hi=100_000)
    params = []
    po = obj.get("parameters")
    if not isinstance(po, dict) or not po:
        r.error(("parameters",), "expected a non-empty mapping of dotted paths")
        po = {}
    for path, spec in po.items():
        pp = ("parameters", path)
        if path not in PARAMETER_KINDS:
            hint = _closest(path, PARAMETER_KINDS)
            r.error(
                pp,
                "not a sweepable parameter"
                + (f" (did you mean {hint!r}?)" if hint else f"; one of {', '.join(PARAMETER_KINDS)}"),
            )
            continue
        kind = PARAMETER_KINDS[path]
        if not isinstance(spec, dict):
            r.error(pp, f"expected a mapping, got {type(spec).__name__}")
            continue
        so = r.mapping(spec, pp, PARAM_KEYS)
        values = None
        if "values" in so:
            vl = so["values"]
            if not isinstance(vl, list) or not vl:
                r.error(pp + ("values",), "expected a non-empty list")
            else:
                values = []
                for i, x in enumerate(vl):
                    try:
                        values.append(parse_quantity(x, kind))
                    except ValueError as exc:
                        r.error(pp + ("values", i), str(exc))
                values = tuple(values)
        elif "start" in so or "stop" in so or "num" in so:
            a = r.quantity(so, pp, "start", kind)
            b = r.quantity(so, pp, "stop", kind)
            num = r.integer(so, pp, "num", 0, lo=1, hi=100_000)
            if "num" not in so:
                r.error(pp + ("num",), "missing required key")
            if math.isfinite(a) and math.isfinite(b) and num:
                values = tuple(float(x) for x in np.linspace(a, b, num))
        dist = r.choice(so, pp, "distribution", ("uniform", "normal"), "uniform")
        low = high = mean = std = None
        if dist == "normal":
            mean = r.quantity(so, pp, "mean", kind)
            std = r.quantity(so, pp, "std", kind, positive=True)
        elif "low" in so or "high" in so:
            low = r.quantity(so, pp, "low", kind)
            high = r.quantity(so, pp, "high", kind)
            if math.isfinite(low) and math.isfinite(high) and not low < high:
                r.error(pp, f"need low < high (got {low:g}, {high:g} SI)")
        if design == "grid" and values is None:
            r.error(pp, "a grid design needs values: [...] or start/stop/num")
        if design != "grid" and values is None and low is None and mean is None:
            r.error(pp, f"a {design} design needs low/high, mean/std (distribution: normal) or values")
        params.append(ParameterSpec(path, values, low, high, dist, mean, std))
    metrics = []
    fly_ref = obj.get("fly")
    ml = obj.get("metrics", ["derivatives", "rank"])
    if not isinstance(ml, list) or not ml:
        r.error(("metrics",), "expected a non-empty list")
        ml = []
    for i, m in enumerate(ml):
        if isinstance(m, dict) and set(m) == {"fly"}:
            fly_ref = m["fly"]
        elif m in METRICS and m != "fly":
            metrics.append(m)
        else:
            r.error(("metrics", i), f"unknown metric {m!r} (derivatives, rank, or {{fly: mission.yaml}}}})")
    mission = None
    if fly_ref is not None:
        metrics.append("fly")
        if not isinstance(fly_ref, str):
            r.error(("fly",), "expected a mission file path")
        else:
            target = resolve_relative(doc.path, fly_ref)
            try:
                mdoc = load_yaml(target)
                mr = Reader(mdoc)
                mission = read_mission(mr, mdoc)
                r.problems.extend(mr.problems)
            except ConfigError as exc:
                r.problems.extend(exc.problems)
    if design == "grid" and params and all(p.values for p in params):
        n = 1
        for p in params:
            n *= len(p.values)
        if n > 10_000_000:
            r.error(("parameters",), f"the grid has {n} designs; the limit is 10,000,000")
    if len(r.problems) > n0 or base is None:
        return None
    name = obj.get("name", Path(doc.file).stem)
    return SweepSpec(
        name=str(name),
        base=base,
        parameters=tuple(params),
        design=design,
        samples=samples,
        seed=seed,
        metrics=tuple(dict.fromkeys(metrics)),
        mission=mission,
        batch_size=batch,
    )


def load_sweep(path: str | os.PathLike):
    doc = load_yaml(path)
    r = Reader(doc)
    s = read_sweep(r, doc)
    r.raise_if_problems()
    return s


def sweep_to_dict(s) -> dict:
    from dataclasses import asdict

    return {
        "name": s.name,
        "base_vehicle": vehicle_to_dict(s.base),
        "design": s.design,
        "samples": s.samples,
        "seed": s.seed,
        "metrics": list(s.metrics),
        "parameters": [asdict(p) for p in s.parameters],
        "batch_size": s.batch_size,
        "mission": mission_to_dict(s.mission) if s.mission is not None else None,
    }


# --------------------------------------------------------------------------- validate
def detect_kind(data) -> str:
    """vehicle | mission | sweep, from the top-level keys of a document."""
    if isinstance(data, dict):
        if "parameters" in data or "design" in data:
            return "sweep"
        if "duration" in data or "waypoints" in data or "controller" in data:
            return "mission"
    return "vehicle"


def validate_file(path: str | os.PathLike, kind: str | None = None) -> tuple[str, list[Problem]]:
    """Check one config file without running anything: (kind, every problem found)."""
    try:
        doc = load_yaml(path)
    except ConfigError as exc:
        return kind or "unknown", exc.problems
    k = kind or detect_kind(doc.data)
    r = Reader(doc)
    try:
        if k == "vehicle":
            read_vehicle(r, doc.data, default_name=Path(path).stem)
        elif k == "mission":
            read_mission(r, doc)
        else:
            read_sweep(r, doc)
    except ConfigError as exc:
        r.problems.extend(exc.problems)
    return k, r.problems
