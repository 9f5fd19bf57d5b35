"""Argument checks of the Python API: every public function validates what it is given and
raises TypeError (a wrong type) or ValueError (a wrong value) naming the argument, instead of
an AttributeError, a ZeroDivisionError or a result computed from NaN.

A spec argument (a :class:`~flapcli.vehicle.Vehicle`, :class:`~flapcli.mission.Mission`,
settings, ...) is checked against the same bounds its file is (:func:`flapcli.spec.field_problems`),
plus what a file cannot get wrong but Python can: NaN, an integer field given a float, a vector
of the wrong length. So a vehicle with a negative mass made by :func:`dataclasses.replace` is
refused where it enters, as ``vehicle.mass: must be positive``.
"""

from __future__ import annotations

import math
import numbers
import weakref
from collections.abc import Iterable
from typing import Any

from .spec import field_problems, is_spec, spec_fields

#: what to say when a vehicle argument is something else (a file name)
VEHICLE_HINT = "flapcli.load_vehicle(path) reads a vehicle file"
#: and when a mission argument is
MISSION_HINT = "flapcli.load_mission(path) reads a mission file"

#: specs that passed :func:`spec_argument`, by identity (not by value: 12.0 == 12, and a
#: float where an integer belongs must still be refused)
_VALID: dict[int, weakref.ref] = {}


def _show(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _type_name(value: Any) -> str:
    return type(value).__name__


def _has_nan(default: Any) -> bool:
    vals = default if isinstance(default, (tuple, list)) else (default,)
    return any(isinstance(x, float) and math.isnan(x) for x in vals)


def _form_problems(obj: Any, prefix: str) -> list[tuple[str, str, type]]:
    """What a file cannot say but Python can: NaN, non-integers, wrong vector lengths, wrong types
    (key, message, TypeError for a wrong type or ValueError for a wrong value)."""
    out: list[tuple[str, str, type]] = []
    for sf in spec_fields(type(obj)):
        val = getattr(obj, sf.name)
        path = f"{prefix}{sf.key}"
        form = sf.info.form
        if val is None:
            continue
        # NaN is "not given" where the field's default is NaN (limits.omega_min): allowed there
        nan_ok = _has_nan(sf.default)
        if form == "integer":
            if isinstance(val, bool) or not isinstance(val, numbers.Integral):
                out.append((path, f"must be an integer, got {_type_name(val)} {_show(val)}", TypeError))
        elif form == "quantity":
            if isinstance(val, bool) or not isinstance(val, numbers.Real):
                out.append((path, f"must be a number (SI), got {_type_name(val)} {_show(val)}", TypeError))
            elif math.isnan(val) and not nan_ok:
                out.append((path, "must be a number, got nan", ValueError))
        elif form == "vector":
            if isinstance(val, (str, bytes)) or not isinstance(val, Iterable):
                out.append(
                    (path, f"must be {sf.info.size} numbers, got {_type_name(val)} {_show(val)}", TypeError)
                )
                continue
            vals = list(val)
            if sf.info.size and len(vals) != sf.info.size:
                out.append(
                    (path, f"must be {sf.info.size} numbers, got {len(vals)}: {_show(val)}", ValueError)
                )
            elif any(isinstance(x, bool) or not isinstance(x, numbers.Real) for x in vals):
                out.append((path, f"must be numbers (SI), got {_show(val)}", TypeError))
            elif any(math.isnan(x) for x in vals) and not nan_ok:
                out.append((path, f"must be numbers, got {_show(val)}", ValueError))
        elif form == "choice" and sf.info.choices and val not in sf.info.choices:
            opts = ", ".join(map(str, sf.info.choices))
            out.append((path, f"must be one of {opts}; got {_show(val)}", ValueError))
        elif form == "spec" and is_spec(type(val)):
            out.extend(_form_problems(val, path + "."))
    return out


def spec_argument(value: Any, cls: type, name: str, hint: str = "") -> Any:
    """``value`` when it is a valid ``cls``; else TypeError (not a ``cls``) or ValueError
    (the first problem of its fields, as ``name.key: message``)."""
    if not isinstance(value, cls):
        extra = f" ({hint})" if hint else ""
        raise TypeError(f"{name}: expected a {cls.__name__}{extra}, got {_type_name(value)} {_show(value)}")
    ref = _VALID.get(id(value))
    if ref is not None and ref() is value:  # this very spec was checked (frozen: unchanged since)
        return value
    problems = _form_problems(value, "")
    if not problems:
        try:
            problems = [(k, m, ValueError) for k, m in field_problems(value)]
        except (TypeError, ValueError, AttributeError) as exc:  # a field of a foreign type
            problems = [("", f"cannot be checked ({type(exc).__name__}: {exc})", TypeError)]
    if problems:
        key, msg, error = problems[0]
        where = f"{name}.{key}" if key else name
        more = f" (and {len(problems) - 1} more)" if len(problems) > 1 else ""
        raise error(f"{where}: {msg}{more}")
    try:
        if len(_VALID) > 256:
            _VALID.clear()
        _VALID[id(value)] = weakref.ref(value)
    except TypeError:  # no weak references to it: checked each time
        pass
    return value


def optional_spec(value: Any, cls: type, name: str) -> Any:
    """:func:`spec_argument` unless ``value`` is None."""
    return None if value is None else spec_argument(value, cls, name)


def real(
    value: Any,
    name: str,
    *,
    gt: float | None = None,
    ge: float | None = None,
    lt: float | None = None,
    le: float | None = None,
) -> float:
    """``value`` as a finite float within the bounds given; else TypeError or ValueError."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name}: expected a number, got {_type_name(value)} {_show(value)}")
    x = float(value)
    if not math.isfinite(x):
        raise ValueError(f"{name}: must be a finite number, got {x!r}")
    for bound, ok, words in (
        (gt, lambda b: x > b, "greater than"),
        (ge, lambda b: x >= b, "at least"),
        (lt, lambda b: x < b, "below"),
        (le, lambda b: x <= b, "at most"),
    ):
        if bound is not None and not ok(bound):
            raise ValueError(f"{name}: must be {words} {bound:g}, got {x:g}")
    return x


def integer(value: Any, name: str, *, ge: int | None = None, le: int | None = None) -> int:
    """``value`` as an int within the bounds given (a bool or a float is a TypeError)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{name}: expected an integer, got {_type_name(value)} {_show(value)}")
    n = int(value)
    if ge is not None and n < ge:
        raise ValueError(f"{name}: must be at least {ge}, got {n}")
    if le is not None and n > le:
        raise ValueError(f"{name}: must be at most {le}, got {n}")
    return n


def boolean(value: Any, name: str) -> bool:
    if not isinstance(value, bool):
        raise TypeError(f"{name}: expected True or False, got {_type_name(value)} {_show(value)}")
    return value


def one_of(value: Any, name: str, options: Iterable[str]) -> str:
    """``value`` when it is one of ``options`` (strings); else TypeError or ValueError."""
    opts = tuple(options)
    if not isinstance(value, str):
        raise TypeError(f"{name}: expected one of {', '.join(opts)}, got {_type_name(value)} {_show(value)}")
    if value not in opts:
        raise ValueError(f"{name}: must be one of {', '.join(opts)}; got {_show(value)}")
    return value


def names(value: Any, name: str, options: Iterable[str]) -> tuple[str, ...]:
    """A non-empty sequence of distinct names among ``options`` (a bare string is a TypeError:
    ``('bias',)``, not ``'bias'``)."""
    opts = tuple(options)
    if isinstance(value, str):
        raise TypeError(
            f"{name}: expected a sequence of names, got the string {_show(value)} (write ({value!r},))"
        )
    if not isinstance(value, Iterable):
        raise TypeError(f"{name}: expected a sequence of names, got {_type_name(value)} {_show(value)}")
    vals = tuple(value)
    if not vals:
        raise ValueError(f"{name}: must name at least one of {', '.join(opts)}")
    for v in vals:
        one_of(v, name, opts)
    if len(set(vals)) != len(vals):
        raise ValueError(f"{name}: each name once, got {_show(vals)}")
    return vals


def callable_or_none(value: Any, name: str) -> Any:
    if value is not None and not callable(value):
        raise TypeError(f"{name}: expected a function or None, got {_type_name(value)} {_show(value)}")
    return value
