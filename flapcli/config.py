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
    "dimensionless": ("", "", "0.1"),
}


def units():
    """The shared pint registry (created on first use: units are parsed only at load)."""
    global _UREG
    if _UREG is None:
        import pint

        _UREG = pint.UnitRegistry()
    return _UREG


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
            want = "dimensionless" if dim == "" else dim
            if qdim != want:
                raise ValueError(
                    f"{value!r} is not a {kind.replace('_', ' ')} (its dimension is {qdim}; e.g. {example!r})"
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
        line = None
        for k in range(len(path), -1, -1):
            line = self.doc.lines.get(tuple(path[:k]))
            if line:
                break
        self.problems.append(Problem(self.doc.file, _path_str(path), message, line))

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
