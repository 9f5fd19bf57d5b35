"""Units in files: a small, bounded parser (no evaluation) from strings to SI floats.

A quantity in a file is a bare number (SI, or the unit a field's name spells, such as
``max_tilt_deg``) or a string ``"<number> <unit expression>"``: ``"90 mg"``, ``"4 mm"``,
``"45 deg"``, ``"120 Hz"``, ``"1.6e-9 kg*m^2"``, ``"9.81 m/s^2"``, ``"12 uN m"``. The unit
expression is a product of unit names with SI prefixes, each with an optional integer power
(``^2``, ``**-1``), joined by ``*``, ``/``, a space or a middle dot, with at most one level of
parentheses. Nothing is evaluated: the grammar is checked token by token and the length is
capped, so a hostile string costs microseconds.

Dimensions are tracked on five bases: length, mass, time, plane angle and cycles. An angle unit
is required where an angle is meant (``deg``, ``rad``), and cycles (``Hz``, ``rpm``, ``rev``)
only where a wingbeat frequency is meant; there one cycle is 2 pi rad.
"""

from __future__ import annotations

import math
import re
from typing import Any

MAX_UNIT_STRING = 80

# dimension vector: (length, mass, time, angle, cycles)
_D = tuple[int, int, int, int, int]
# scale = factor * 10**exp10, kept apart so that "90 mg" is 90 / 1e6 = 9e-05 exactly as typed
_BASE: dict[str, tuple[float, _D]] = {
    "m": (1.0, (1, 0, 0, 0, 0)),
    "g": (1.0, (0, 1, 0, 0, 0)),
    "s": (1.0, (0, 0, 1, 0, 0)),
    "min": (60.0, (0, 0, 1, 0, 0)),
    "h": (3600.0, (0, 0, 1, 0, 0)),
    "N": (1.0, (1, 1, -2, 0, 0)),
    "Pa": (1.0, (-1, 1, -2, 0, 0)),
    "J": (1.0, (2, 1, -2, 0, 0)),
    "W": (1.0, (2, 1, -3, 0, 0)),
    "rad": (1.0, (0, 0, 0, 1, 0)),
    "deg": (math.pi / 180.0, (0, 0, 0, 1, 0)),
    "Hz": (1.0, (0, 0, -1, 0, 1)),
    "rpm": (1.0 / 60.0, (0, 0, -1, 0, 1)),
    "rev": (1.0, (0, 0, 0, 0, 1)),
    "cycle": (1.0, (0, 0, 0, 0, 1)),
}
_ALIASES = {
    "meter": "m",
    "metre": "m",
    "meters": "m",
    "metres": "m",
    "gram": "g",
    "grams": "g",
    "second": "s",
    "seconds": "s",
    "sec": "s",
    "newton": "N",
    "radian": "rad",
    "radians": "rad",
    "degree": "deg",
    "degrees": "deg",
    "°": "deg",
    "hertz": "Hz",
    "revolution": "rev",
    "revolutions": "rev",
    "turn": "rev",
    "cycles": "cycle",
    "watt": "W",
    "joule": "J",
    "pascal": "Pa",
}
_PREFIX = {"p": -12, "n": -9, "u": -6, "µ": -6, "μ": -6, "m": -3, "c": -2, "d": -1, "k": 3, "M": 6, "G": 9}
_EXP10 = {"g": -3}  # the gram is 1e-3 kg
_PREFIXABLE = {"m", "g", "s", "N", "Pa", "J", "W", "Hz", "rad"}

#: kind -> accepted dimensions (first = SI), SI unit, an example
KIND_DIMS: dict[str, tuple[tuple[_D, ...], str, str]] = {
    "length": (((1, 0, 0, 0, 0),), "m", "4 mm"),
    "mass": (((0, 1, 0, 0, 0),), "kg", "90 mg"),
    "time": (((0, 0, 1, 0, 0),), "s", "2 s"),
    "angle": (((0, 0, 0, 1, 0),), "rad", "45 deg"),
    "frequency": (((0, 0, -1, 1, 0), (0, 0, -1, 0, 1)), "rad/s", "120 Hz"),
    "angular_rate": (((0, 0, -1, 1, 0),), "rad/s", "10 deg/s"),
    "velocity": (((1, 0, -1, 0, 0),), "m/s", "0.1 m/s"),
    "acceleration": (((1, 0, -2, 0, 0),), "m/s^2", "9.81 m/s^2"),
    "density": (((-3, 1, 0, 0, 0),), "kg/m^3", "1.225 kg/m^3"),
    "viscosity": (((-1, 1, -1, 0, 0),), "Pa s", "1.81e-5 Pa*s"),
    "inertia": (((2, 1, 0, 0, 0),), "kg m^2", "1.6e-9 kg*m^2"),
    "force": (((1, 1, -2, 0, 0),), "N", "0.9 mN"),
    "moment": (((2, 1, -2, 0, 0),), "N m", "12 uN*m"),
    "power": (((2, 1, -3, 0, 0),), "W", "5 mW"),
    "moment_per_angle": (((2, 1, -2, -1, 0), (2, 1, -2, 0, 0)), "N m/rad", "8.7e-7 N*m/rad"),
    "number": (((0, 0, 0, 0, 0),), "", "0.15"),
}
# the whole string is at most MAX_UNIT_STRING characters, so a long exponent costs nothing and
# overflows to inf ("not finite") instead of leaving digits for the unit parser
_NUMBER = re.compile(r"^\s*([+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)\s*(.*?)\s*$", re.S)
_TOKEN = re.compile(r"\s*(?:(\*\*|\^)\s*([+-]?\d{1,2})|([*/·()])|([A-Za-zµμ°_]+)|(\S))")


def _dims_text(d: _D) -> str:
    names = ("length", "mass", "time", "angle", "cycles")
    parts = [f"{n}^{p}" if p != 1 else n for n, p in zip(names, d, strict=True) if p]
    return " ".join(parts) or "dimensionless"


def _unit(name: str) -> tuple[float, int, _D] | None:
    """(factor, power of ten, dimensions) of one unit name, prefixes included."""
    name = _ALIASES.get(name, name)
    if name in _BASE:
        f, d = _BASE[name]
        return f, _EXP10.get(name, 0), d
    for pre, e in _PREFIX.items():
        rest = name[len(pre) :]
        if name.startswith(pre) and rest in _PREFIXABLE:
            f, d = _BASE[rest]
            return f, e + _EXP10.get(rest, 0), d
    return None


def parse_unit(expr: str) -> tuple[float, int, _D]:
    """Scale to SI (factor and power of ten) and dimensions of a unit expression
    (``"mN*m"``, ``"kg/m^3"``).

    Raises
    ------
    ValueError
        On an unknown unit or a malformed expression (one-line reason).
    """
    scale, exp10, dims = 1.0, 0, [0, 0, 0, 0, 0]
    sign = 1  # +1 numerator, -1 after "/"
    group: list | None = None  # (scale, dims, sign at open) inside parentheses
    last: list | None = None  # the last factor, for a following power
    pos = 0
    while pos < len(expr):
        m = _TOKEN.match(expr, pos)
        if not m or m.end() == pos:
            break
        pos = m.end()
        power_op, power, op, name, junk = m.groups()
        if junk:
            raise ValueError(f"unexpected {junk!r} in the unit")
        if name:
            u = _unit(name)
            if u is None:
                raise ValueError(f"unknown unit {name!r}")
            last = [u[0], u[1], list(u[2]), sign]
            scale *= u[0] ** sign
            exp10 += sign * u[1]
            for i in range(5):
                dims[i] += sign * u[2][i]
            if group is None:
                sign = 1
            else:
                sign = group[2]
        elif power_op:
            if last is None:
                raise ValueError("a power needs a unit before it")
            p = int(power)
            f, e, d, sg = last
            scale *= f ** (sg * (p - 1))
            exp10 += sg * e * (p - 1)
            for i in range(5):
                dims[i] += sg * d[i] * (p - 1)
            last = None
        elif op == "/":
            sign = -1 if group is None else -group[2]
        elif op in ("*", "·"):
            pass
        elif op == "(":
            if group is not None:
                raise ValueError("nested parentheses are not supported in units")
            group = [scale, list(dims), sign]
            last = None
        elif op == ")":
            if group is None:
                raise ValueError("unbalanced ')' in the unit")
            group = None
            sign = 1
            last = None
    if group is not None:
        raise ValueError("unbalanced '(' in the unit")
    return scale, exp10, (dims[0], dims[1], dims[2], dims[3], dims[4])


def _article(word: str) -> str:
    return "an" if word[:1] in "aeiou" else "a"


def unit_expression(value: Any) -> str | None:
    """The unit a file wrote a quantity in (``"4 mm"`` -> ``"mm"``), None for a bare number or
    anything that does not read as a quantity."""
    if not isinstance(value, str) or len(value) > MAX_UNIT_STRING:
        return None
    m = _NUMBER.match(value.strip())
    return (m.group(2) or None) if m else None


def parse_quantity(value: Any, kind: str, unit: str = "") -> float:
    """Convert a file value to a float in SI (or in ``unit``, e.g. ``deg``, when given).

    A bare number is already in SI (or in ``unit``). A string must carry a unit of the right
    dimension (``"4 mm"``); a frequency in Hz or rpm is converted to rad/s (one cycle is
    2 pi rad).

    Raises
    ------
    ValueError
        With a one-line reason: wrong type, unknown unit, wrong dimension, no unit, not finite.
    """
    dims_ok, si, example = KIND_DIMS[kind]
    label = kind.replace("_", " ")
    if unit:
        example = {"deg": "30 deg"}.get(unit, example)
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        names = {dict: "a mapping", list: "a list", type(None): "nothing (an empty value)"}
        got = repr(value) if isinstance(value, bool) else names.get(type(value), type(value).__name__)
        raise ValueError(f"expected {_article(label)} {label} (e.g. {example!r}), got {got}")
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) > 10**300:
        raise ValueError(f"{str(value)[:20]}... is not a finite number")
    if isinstance(value, (int, float)):
        out = float(value)
    else:
        text = value.strip()
        if len(text) > MAX_UNIT_STRING:
            raise ValueError(f"a quantity is at most {MAX_UNIT_STRING} characters (e.g. {example!r})")
        first = text.split()[0].lower() if text.split() else ""
        if first.lstrip("+-") in ("inf", "infinity", "nan", ".inf", ".nan"):
            raise ValueError(f"{value!r} is not finite")
        m = _NUMBER.match(text)
        if not m:
            raise ValueError(f"cannot read {value!r} as a quantity (e.g. {example!r})")
        number, expr = float(m.group(1)), m.group(2)
        if not expr:
            if kind == "number":
                raise ValueError(f"{value!r} is text; write the number without quotes")
            raise ValueError(f"{value!r} has no unit; write it with one (e.g. {example!r})")
        try:
            scale, exp10, dims = parse_unit(expr)
        except ValueError as exc:
            raise ValueError(f"cannot read {value!r}: {exc} (e.g. {example!r})") from None
        if dims not in dims_ok:
            if kind == "angular_rate" and dims == (0, 0, -1, 0, 1):
                raise ValueError(
                    f"{value!r}: cycles per second are for wingbeat frequencies; write a rotation "
                    "rate in deg/s or rad/s"
                )
            if kind == "frequency" and dims == (0, 0, -1, 0, 0):
                raise ValueError(f"{value!r} is ambiguous; write Hz (cycles per second) or rad/s")
            raise ValueError(
                f"{value!r} is not {_article(label)} {label} "
                f"(its dimension is {_dims_text(dims)}; e.g. {example!r})"
            )
        if unit == "deg":  # stored in degrees: scale relative to the degree (exact for "30 deg")
            scale /= math.pi / 180.0
        out = number * scale
        out = out / 10.0 ** (-exp10) if exp10 < 0 else out * 10.0**exp10
        if dims[4]:  # cycles -> radians
            out *= 2.0 * math.pi
    if not math.isfinite(out):
        raise ValueError(f"{value!r} is not finite")
    return out
