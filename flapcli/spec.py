"""Declarative input specs: dataclass fields that carry their unit kind, bounds and meaning.

Every input flapcli reads (vehicle, limits, mission, waypoints, controllers, simulation
settings, sweeps) is a frozen dataclass whose fields are declared with the helpers below. The
metadata is the one source of truth for the file reader (:mod:`flapcli.config`), for
``flapcli validate``, for the ``*_to_dict`` exporters and for the key tables of
``docs/reference/configuration.md``. This module sits on the bottom floor: it parses nothing and touches
no files.

Unit kinds (SI unit inside flapcli):

================  ===========  ======================================================
kind              SI unit      accepted in files
================  ===========  ======================================================
length            m            ``4 mm``, ``0.5 m``; a bare number is metres
mass              kg           ``90 mg``
time              s            ``2 s``, ``250 ms``
angle             rad          ``45 deg``, ``0.2 rad``; a bare number is radians
frequency         rad/s        ``120 Hz`` (times 2 pi), ``754 rad/s``
angular_rate      rad/s        ``10 deg/s``, ``2 rad/s`` (no Hz: not a cycle rate)
velocity          m/s          ``0.1 m/s``
acceleration      m/s^2        ``9.81 m/s^2``
density           kg/m^3       ``1.225 kg/m^3``
viscosity         Pa s         ``1.81e-5 Pa*s``
inertia           kg m^2       ``1.6e-9 kg*m^2``
force             N            ``0.9 mN``
moment            N m          ``12 uN*m``
moment_per_angle  N m/rad      ``8.7e-7 N*m/rad`` (a moment per radian of a phase)
number            (none)       a plain number
================  ===========  ======================================================

A field whose stored unit is not SI says so in its name (``max_tilt_deg``) and in its
``unit``; a bare number there is in that unit.
"""

from __future__ import annotations

import dataclasses
import math
import typing
from dataclasses import MISSING, dataclass
from typing import Any

#: kind -> (SI unit, example value in a file)
KINDS: dict[str, tuple[str, str]] = {
    "length": ("m", "4 mm"),
    "mass": ("kg", "90 mg"),
    "time": ("s", "2 s"),
    "angle": ("rad", "45 deg"),
    "frequency": ("rad/s", "120 Hz"),
    "angular_rate": ("rad/s", "10 deg/s"),
    "velocity": ("m/s", "0.1 m/s"),
    "acceleration": ("m/s^2", "9.81 m/s^2"),
    "density": ("kg/m^3", "1.225 kg/m^3"),
    "viscosity": ("Pa s", "1.81e-5 Pa*s"),
    "inertia": ("kg m^2", "1.6e-9 kg*m^2"),
    "force": ("N", "0.9 mN"),
    "moment": ("N m", "12 uN*m"),
    "moment_per_angle": ("N m/rad", "8.7e-7 N*m/rad"),
    "number": ("", "0.15"),
}

META = "flapcli"


@dataclass(frozen=True)
class FieldInfo:
    """What a spec field accepts.

    Attributes
    ----------
    form : str
        ``quantity`` (one value of ``kind``), ``vector`` (``size`` values, or a mapping with
        ``keys``), ``sequence`` (a value or a list of values, applied cycle by cycle),
        ``integer``, ``boolean``, ``text``, ``choice``, ``spec`` (a nested mapping), ``specs``
        (a list of nested mappings), ``mapping`` (string keys to nested specs) or ``custom``
        (read by the file layer, e.g. a vehicle given as a path).
    kind : str
        Unit kind of a quantity, vector or sequence (see :data:`KINDS`).
    doc : str
        One-line meaning, for error messages and the documentation.
    unit : str
        Stored unit when it is not the kind's SI unit (``deg``), else empty.
    gt, ge, lt, le : float or None
        Bounds on the stored value (strict ``gt``/``lt``, inclusive ``ge``/``le``).
    choices : tuple
        Allowed values of a choice.
    item : type or None
        Nested spec class of ``spec``, ``specs`` and ``mapping`` fields.
    size : int
        Number of values of a vector.
    keys : tuple or None
        A vector written as a mapping with these keys (``{x: .., y: .., z: ..}``).
    key : str or None
        The key in files when it differs from the attribute name.
    example : str
        An example value as written in a file.
    plausible : (float, float) or None
        The range (stored unit) a bare number is expected in; outside it, a bare number warns
        that it was read in SI (``tolerance.attitude: 5`` is 5 rad), naming the unit.
    """

    form: str
    doc: str
    kind: str = ""
    unit: str = ""
    gt: float | None = None
    ge: float | None = None
    lt: float | None = None
    le: float | None = None
    choices: tuple = ()
    item: type | None = None
    size: int = 0
    keys: tuple | None = None
    key: str | None = None
    example: str = ""
    plausible: tuple[float, float] | None = None

    def bounds_text(self) -> str:
        """The bounds in words ("> 0", "in [0, 0.5)"), empty when unbounded."""
        lo = f"> {self.gt:g}" if self.gt is not None else (f">= {self.ge:g}" if self.ge is not None else "")
        hi = f"< {self.lt:g}" if self.lt is not None else (f"<= {self.le:g}" if self.le is not None else "")
        return ", ".join(x for x in (lo, hi) if x)

    def check(self, value: float) -> str | None:
        """The bound ``value`` violates, in words, or None."""
        if isinstance(value, float) and math.isnan(value):
            return None
        si = KINDS.get(self.kind, ("", ""))[0]
        unit = f" {self.unit or si}" if (self.unit or si) else ""
        if self.gt == 0 and not value > 0:
            return f"must be positive, got {value:g}{unit}"
        if self.ge == 0 and not value >= 0:
            return f"must not be negative, got {value:g}{unit}"
        got = f", got {value:g}{unit}"
        if self.gt is not None and not value > self.gt:
            return f"must be greater than {self.gt:g}{unit}{got}"
        if self.ge is not None and not value >= self.ge:
            return f"must be at least {self.ge:g}{unit}{got}"
        if self.lt is not None and not value < self.lt:
            return f"must be below {self.lt:g}{unit}{got}"
        if self.le is not None and not value <= self.le:
            return f"must be at most {self.le:g}{unit}{got}"
        return None


def _field(info: FieldInfo, default=MISSING, default_factory=MISSING):
    kw: dict[str, Any] = {"metadata": {META: info}}
    if default_factory is not MISSING:
        kw["default_factory"] = default_factory
    elif default is not MISSING:
        kw["default"] = default
    return dataclasses.field(**kw)


def quantity(
    kind: str,
    default=MISSING,
    *,
    doc: str,
    unit: str = "",
    key: str | None = None,
    plausible: tuple[float, float] | None = None,
    **bounds,
):
    """A physical quantity of ``kind`` (stored in SI, or in ``unit`` when given); a bare
    number outside ``plausible`` warns (see :class:`FieldInfo`)."""
    if kind not in KINDS:
        raise ValueError(f"unknown kind {kind!r}")
    return _field(FieldInfo("quantity", doc, kind, unit, key=key, plausible=plausible, **bounds), default)


def vector(kind: str, default=MISSING, *, doc: str, size: int = 3, keys=None, unit: str = "", **bounds):
    """``size`` quantities of ``kind`` (a list, or a mapping with ``keys``), stored as a tuple."""
    return _field(FieldInfo("vector", doc, kind, unit, size=size, keys=keys, **bounds), default)


def sequence(kind: str, default=MISSING, *, doc: str, unit: str = "", **bounds):
    """One quantity or a list of them, applied cycle by cycle (the last one held); a tuple."""
    return _field(FieldInfo("sequence", doc, kind, unit, **bounds), default)


def integer(default=MISSING, *, doc: str, **bounds):
    """A whole number."""
    return _field(FieldInfo("integer", doc, **bounds), default)


def boolean(default=MISSING, *, doc: str):
    """true or false."""
    return _field(FieldInfo("boolean", doc), default)


def text(default=MISSING, *, doc: str):
    """A non-empty string."""
    return _field(FieldInfo("text", doc), default)


def choice(default=MISSING, *, doc: str, options: tuple = ()):
    """One of ``options``, or of the values of the field's ``Literal[...]`` annotation."""
    return _field(FieldInfo("choice", doc, choices=tuple(options)), default)


def nested(cls: type, *, doc: str, required: bool = False, key: str | None = None, optional: bool = False):
    """A nested spec (a mapping in files); when absent, its own defaults apply (or the key is
    required, or with ``optional`` the field is None)."""
    info = FieldInfo("spec", doc, item=cls, key=key)
    if required:
        return _field(info)
    if optional:
        return _field(info, None)
    return _field(info, default_factory=cls)


def spec_list(cls: type, default=(), *, doc: str):
    """A list of nested specs, stored as a tuple."""
    return _field(FieldInfo("specs", doc, item=cls), default)


def custom(default=MISSING, *, doc: str, example: str = "", key: str | None = None):
    """A field the file layer reads itself (a vehicle given as a path or inline, ...)."""
    return _field(FieldInfo("custom", doc, example=example, key=key), default)


# --------------------------------------------------------------------------- introspection
@dataclass(frozen=True)
class SpecField:
    """One field of a spec: attribute name, key in files, metadata, default."""

    name: str
    key: str
    info: FieldInfo
    default: Any
    required: bool


_FIELDS_CACHE: dict[type, list[SpecField]] = {}


def spec_fields(cls: type) -> list[SpecField]:
    """The declared fields of a spec class, in order (fields without metadata are skipped).
    Choices come from the field's ``Literal[...]`` annotation."""
    if cls in _FIELDS_CACHE:
        return _FIELDS_CACHE[cls]
    hints = None
    out = []
    for f in dataclasses.fields(cls):
        info = f.metadata.get(META)
        if info is None:
            continue
        if info.form == "choice" and not info.choices:
            hints = hints or typing.get_type_hints(cls)
            info = dataclasses.replace(info, choices=typing.get_args(hints[f.name]))
        if f.default is not MISSING:
            default, required = f.default, False
        elif f.default_factory is not MISSING:
            default, required = f.default_factory(), False
        else:
            default, required = None, True
        out.append(SpecField(f.name, info.key or f.name, info, default, required))
    _FIELDS_CACHE[cls] = out
    return out


def is_spec(cls: Any) -> bool:
    """True for a dataclass whose fields carry spec metadata."""
    return dataclasses.is_dataclass(cls) and any(META in f.metadata for f in dataclasses.fields(cls))


def field_problems(obj: Any, prefix: str = "", recursive: bool = True) -> list[tuple[str, str]]:
    """Bound violations of every field (nested specs included unless ``recursive`` is false)
    and the spec's own cross-field checks (its ``check()`` method): (dotted key, message)."""
    out: list[tuple[str, str]] = []
    for sf in spec_fields(type(obj)):
        val = getattr(obj, sf.name)
        path = f"{prefix}{sf.key}"
        info = sf.info
        if (
            info.form in ("quantity", "integer")
            and isinstance(val, (int, float))
            and not isinstance(val, bool)
        ):
            if isinstance(val, float) and not math.isfinite(val) and not math.isnan(val):
                out.append((path, f"must be finite, got {val!r}"))
                continue
            msg = info.check(val)
            if msg:
                out.append((path, msg))
        elif info.form in ("vector", "sequence") and val is not None:
            names = info.keys or range(len(val))
            for k, x in zip(names, val, strict=False):
                msg = info.check(x)
                if msg:
                    sub = f"{path}.{k}" if info.keys else f"{path}[{k}]"
                    out.append((sub, msg))
        elif not recursive:
            continue
        elif info.form == "spec" and val is not None and is_spec(type(val)):
            out.extend(field_problems(val, path + "."))
        elif info.form == "specs" and val:
            for i, item in enumerate(val):
                out.extend(field_problems(item, f"{path}[{i}]."))
    check = getattr(obj, "check", None)
    if callable(check):
        out.extend((f"{prefix}{k}" if k else prefix.rstrip("."), m) for k, m in check())
    return out
