"""The generic reader: a mapping from a file becomes a spec dataclass (flapcli.spec).

Every problem is collected (file, key path, line) instead of stopping at the first, so that
``flapcli validate`` reports them all. The same walk, reversed, gives :func:`spec_to_dict`
(plain SI data that reads back to the same spec).
"""

from __future__ import annotations

import difflib
import math
import re
from collections.abc import Callable
from typing import Any

from ..spec import KINDS, SpecField, spec_fields
from .units import parse_quantity
from .yamlio import ConfigError, Document, Problem, path_str

CustomReader = Callable[["Reader", Any, tuple], Any]


def closest(key: str, allowed) -> str | None:
    """The allowed key nearest to a misspelt one, if any is close."""
    m = difflib.get_close_matches(str(key), [str(a) for a in allowed], n=1, cutoff=0.6)
    return m[0] if m else None


def _type_name(v: Any) -> str:
    return {dict: "a mapping", list: "a list", str: "text", bool: "true/false", type(None): "nothing"}.get(
        type(v), type(v).__name__
    )


class Reader:
    """Walks a document, building specs and collecting problems instead of stopping."""

    def __init__(self, doc: Document):
        self.doc = doc
        self.problems: list[Problem] = []
        self.warnings: list[Problem] = []  # plausibility: admissible, probably not meant
        self.unflyable: list[Problem] = []  # those of them that say the vehicle cannot be flown
        self.notes: list[str] = []  # what the user should know (files read from elsewhere)
        self.bare: dict[tuple, tuple] = {}  # keys given as bare numbers -> (number, unit read in)

    # ------------------------------------------------------------------ problems
    def error(self, path: tuple, message: str) -> None:
        """Record a problem (once: the same key and message are not repeated)."""
        line = None
        for k in range(len(path), -1, -1):
            line = self.doc.lines.get(tuple(path[:k]))
            if line:
                break
        bare = self.bare.get(tuple(path))
        if bare and "read" not in message:
            value, si = bare
            unit = "radians" if si == "rad" else si
            suggestion = f"'{value:g} deg'" if si == "rad" else f"the unit, e.g. '{_example(si)}'"
            message = f"{message} (the bare number {value:g} was read in SI, as {unit}; write {suggestion})"
        p = Problem(self.doc.file, path_str(path), message, line)
        if p not in self.problems:
            self.problems.append(p)

    def warn(self, path: tuple, message: str, unflyable: bool = False) -> None:
        """Record a plausibility warning (the run goes on); ``unflyable``: it says the vehicle
        cannot be flown (issued as :class:`flapcli.errors.UnflyableWarning`)."""
        line = self.doc.lines.get(tuple(path)) or self.doc.lines.get(tuple(path[:1]))
        w = Problem(self.doc.file, path_str(path), message, line)
        if w not in self.warnings:
            self.warnings.append(w)
        if unflyable and w not in self.unflyable:
            self.unflyable.append(w)

    def note(self, message: str) -> None:
        if message not in self.notes:
            self.notes.append(message)

    def absorb(self, other: Reader) -> None:
        """Take the problems, warnings and notes of a reader of a file this one references."""
        self.problems.extend(other.problems)
        self.warnings.extend(w for w in other.warnings if w not in self.warnings)
        self.unflyable.extend(w for w in other.unflyable if w not in self.unflyable)
        self.notes.extend(n for n in other.notes if n not in self.notes)

    def raise_if_problems(self) -> None:
        """Raise the problems; otherwise issue the warnings and notes (Python warnings, which the
        command line prints as ``warning:`` and ``note:`` lines)."""
        if self.problems:
            raise ConfigError(self.problems)
        self.emit()

    def emit(self) -> None:
        from ..errors import OutsideFolderNote, PlausibilityWarning, UnflyableWarning, warn

        for w in self.warnings:
            warn(str(w), UnflyableWarning if w in self.unflyable else PlausibilityWarning)
        for n in self.notes:
            warn(n, OutsideFolderNote)

    # ------------------------------------------------------------------ specs
    def mapping(self, obj, path: tuple, allowed, required=()) -> dict | None:
        """``obj`` as a mapping with only ``allowed`` keys and every ``required`` one."""
        if not isinstance(obj, dict):
            self.error(path, f"expected a mapping, got {_type_name(obj)}")
            return None
        for key in obj:
            if key not in allowed:
                hint = closest(key, allowed)
                self.error(path + (key,), "unknown key" + (f" (did you mean {hint!r}?)" if hint else ""))
        for key in required:
            if key not in obj:
                self.error(path + (key,), "missing required key")
        return obj

    def read(
        self,
        cls: type,
        obj: Any,
        path: tuple = (),
        custom: dict[str, CustomReader] | None = None,
        defaults: dict[str, Any] | None = None,
    ):
        """Build ``cls`` from the mapping ``obj``; None (with problems recorded) when it cannot.

        ``custom`` reads the ``custom`` fields (by key); ``defaults`` replaces declared defaults
        (and makes a required field optional), e.g. a vehicle's name from its file name.
        """
        fields = spec_fields(cls)
        defaults = defaults or {}
        required = [f.key for f in fields if f.required and f.key not in defaults]
        n0 = len(self.problems)
        obj = self.mapping(obj, path, [f.key for f in fields], required)
        if obj is None:
            return None
        kwargs: dict[str, Any] = {}
        for f in fields:
            if f.key not in obj:
                if f.key in defaults:
                    kwargs[f.name] = defaults[f.key]
                elif not f.required:
                    kwargs[f.name] = f.default
                continue
            kwargs[f.name] = self._value(f, obj[f.key], path + (f.key,), custom or {})
        if len(self.problems) > n0:
            return None
        try:
            out = cls(**kwargs)
        except (TypeError, ValueError) as exc:  # a spec's own __post_init__ refused it
            msg = str(exc)
            if path and msg.startswith(f"{path[-1]}: "):  # "pareto: ..." at the key pareto
                msg = msg[len(f"{path[-1]}: ") :]
            self.error(path, msg)
            return None
        check = getattr(out, "check", None)  # the bounds were checked field by field
        for key, msg in check() if callable(check) else ():
            self.error(path + tuple(_split(key)), msg)
        return out if len(self.problems) == n0 else None

    def _value(self, f: SpecField, value: Any, path: tuple, custom: dict[str, CustomReader]):
        info = f.info
        form = info.form
        if form == "quantity":
            return self._bounded(self.quantity(value, path, info.kind, info.unit, info.plausible), path, info)
        if form == "vector":
            vec = self._vector(value, path, info)
            if vec is not None:
                names = info.keys or range(len(vec))
                for k, x in zip(names, vec, strict=True):
                    self._bounded(x, path + (k,), info)
            return vec
        if form == "sequence":
            items = value if isinstance(value, list) else [value]
            if not items:
                self.error(path, "empty list")
                return None
            return tuple(
                self._bounded(
                    self.quantity(v, path + ((i,) if isinstance(value, list) else ()), info.kind, info.unit),
                    path + ((i,) if isinstance(value, list) else ()),
                    info,
                )
                for i, v in enumerate(items)
            )
        if form == "integer":
            return self.integer(value, path, info.ge, info.le)
        if form == "boolean":
            if not isinstance(value, bool):
                self.error(path, f"expected true or false, got {_type_name(value)}")
                return None
            return value
        if form == "text":
            if not isinstance(value, str) or (f.required and not value.strip()):
                self.error(path, "must be a non-empty string" if f.required else "expected text")
                return None
            return value
        if form == "choice":
            if not isinstance(value, str) or value not in info.choices:
                shown = repr(value) if isinstance(value, (str, int, float)) else _type_name(value)
                if isinstance(value, str) and len(value) > 60:
                    shown = f"{value[:40]!r}... ({len(value)} characters)"
                self.error(path, f"must be one of {', '.join(map(str, info.choices))}; got {shown}")
                return None
            return value
        if form == "spec":
            return self.read(info.item, value, path, custom)
        if form == "specs":
            if not isinstance(value, list):
                self.error(path, f"expected a list, got {_type_name(value)}")
                return None
            return tuple(self.read(info.item, v, path + (i,), custom) for i, v in enumerate(value))
        if form == "custom":
            if f.key not in custom:
                raise KeyError(f"no reader for the custom field {f.key!r}")
            return custom[f.key](self, value, path)
        raise ValueError(f"unknown field form {form!r}")

    # ------------------------------------------------------------------ scalars
    def quantity(
        self, value: Any, path: tuple, kind: str, unit: str = "", plausible: tuple | None = None
    ) -> float:
        """One quantity in SI (or ``unit``); nan (with a problem recorded) when unreadable.

        A bare number is SI (or ``unit``). Where that is probably a slip it says so: a bare
        angle beyond one turn (2 pi) warns that it was read as radians, and a bare heading
        beyond one turn is refused; a bare number outside the field's ``plausible`` range
        warns, naming the unit assumed. Errors about a bare number say it was read in SI."""
        try:
            x = parse_quantity(value, kind, unit)
        except ValueError as exc:
            self.error(path, str(exc))
            return math.nan
        if isinstance(value, (int, float)) and not isinstance(value, bool) and kind != "number":
            si = unit or KINDS[kind][0]
            self.bare[tuple(path)] = (value, si)
            key = path[-1] if path else ""
            if kind == "angle" and not unit and abs(x) > 2 * math.pi:
                deg = math.degrees(x)
                hint = (
                    f"read as radians ({x:g} rad = {deg:.4g} deg, more than a full turn); "
                    f"write '{value:g} deg'"
                )
                if key == "heading" and "waypoints" in path:
                    self.error(path, f"a bare {value:g} is {hint}")
                else:
                    self.warn(path, f"a bare {value:g} is {hint} if degrees were meant")
            elif plausible is not None and not plausible[0] <= abs(x) <= plausible[1]:
                lo, hi = plausible
                self.warn(
                    path,
                    f"a bare {value:g} is read in {si} ({value:g} {si}), outside the plausible "
                    f"{lo:g} - {hi:g} {si}; write the unit (e.g. '{_example(si)}')",
                )
        return x

    def _bounded(self, x: float, path: tuple, info) -> float:
        """``x`` after checking the field's declared bounds (a problem recorded if it breaks one)."""
        msg = info.check(x) if isinstance(x, float) and not math.isnan(x) else None
        if msg:
            self.error(path, msg)
        return x

    def integer(self, value: Any, path: tuple, lo=None, hi=None) -> int | None:
        if isinstance(value, bool) or not isinstance(value, int):
            self.error(path, f"expected a whole number, got {value!r}"[:120])
            return None
        if (lo is not None and value < lo) or (hi is not None and value > hi):
            got = str(value) if abs(value) < 10**30 else f"a {len(str(abs(value)))}-digit number"
            self.error(path, f"must be between {lo:g} and {hi:g}, got {got}")
            return None
        return value

    def _vector(self, value: Any, path: tuple, info):
        if info.keys:
            obj = self.mapping(value, path, info.keys, info.keys)
            if obj is None or any(k not in obj for k in info.keys):
                return None
            return tuple(self.quantity(obj[k], path + (k,), info.kind, info.unit) for k in info.keys)
        if not isinstance(value, list) or len(value) != info.size:
            self.error(path, f"expected a list of {info.size} values")
            return None
        return tuple(self.quantity(v, path + (i,), info.kind, info.unit) for i, v in enumerate(value))


def _example(si: str) -> str:
    """An example of a value with a unit, for the unit a bare number was read in."""
    return {"rad": "5 deg", "m": "4 mm", "kg": "90 mg", "s": "250 ms", "rad/s": "120 Hz", "deg": "5 deg"}.get(
        si, f"1 {si}"
    )


def _split(dotted: str) -> list:
    """``waypoints[2].time`` -> ["waypoints", 2, "time"]."""
    out: list = []
    for part in dotted.split(".") if dotted else []:
        while "[" in part:
            head, _, rest = part.partition("[")
            if head:
                out.append(head)
            idx, _, part = rest.partition("]")
            out.append(int(idx))
        if part:
            out.append(part)
    return out


# --------------------------------------------------------------------------- export
def spec_to_dict(obj: Any, custom: dict[str, Callable[[Any], Any]] | None = None) -> dict:
    """A spec as plain data in SI (file keys; nan and None left out), which :meth:`Reader.read`
    turns back into an equal spec. ``custom`` exports the ``custom`` fields by key."""
    custom = custom or {}
    out: dict[str, Any] = {}
    for f in spec_fields(type(obj)):
        val = getattr(obj, f.name)
        form = f.info.form
        if val is None or (isinstance(val, float) and math.isnan(val)):
            continue
        if form == "custom":
            if f.key in custom:
                out[f.key] = custom[f.key](val)
            continue
        if form == "spec":
            out[f.key] = spec_to_dict(val, custom)
        elif form == "specs":
            out[f.key] = [spec_to_dict(v, custom) for v in val]
        elif form == "vector" and f.info.keys:
            out[f.key] = dict(zip(f.info.keys, (float(v) for v in val), strict=True))
        elif form in ("vector", "sequence"):
            out[f.key] = [float(v) for v in val]
        elif form == "quantity":
            out[f.key] = float(val)
        else:
            out[f.key] = val
    return out


#: kind -> (unit written in files, factor from SI); SI where a person thinks in SI
DISPLAY_UNITS = {
    "length": ("mm", 1e3),
    "mass": ("mg", 1e6),
    "time": ("s", 1.0),
    "angle": ("deg", 180.0 / math.pi),
    "frequency": ("Hz", 1.0 / (2.0 * math.pi)),
    "angular_rate": ("deg/s", 180.0 / math.pi),
    "velocity": ("m/s", 1.0),
    "acceleration": ("m/s^2", 1.0),
    "density": ("kg/m^3", 1.0),
    "viscosity": ("Pa*s", 1.0),
    "inertia": ("kg*m^2", 1.0),
    "force": ("N", 1.0),
    "moment": ("N*m", 1.0),
    "moment_per_angle": ("N*m/rad", 1.0),
    "number": ("", 1.0),
}


def _yaml_value(x: float, kind: str, unit: str) -> str:
    if unit or kind == "number":  # stored in the unit its name spells (deg), or plain
        return f"{x:.12g}"
    u, f = DISPLAY_UNITS[kind]
    return f"{x * f:.12g} {u}"


# what a YAML comment cannot hold: control characters (refused by the reader) and line breaks
_NOT_IN_COMMENT = re.compile("[\x00-\x08\x0b-\x1f\x7f-\x9f\u2028\u2029\ufeff\ufffe\uffff]")


def _comment(text: str) -> str:
    """Text for a comment line, with what a comment cannot hold escaped (names are user text)."""
    return _NOT_IN_COMMENT.sub(lambda m: ascii(m.group())[1:-1], text)


def spec_to_yaml(obj: Any, header: str | None = None, indent: str = "") -> str:
    """A spec as the YAML text of its file, every quantity with its unit (12 significant
    digits), which the reader turns back into the same spec to 1e-11 relative."""
    import json

    lines = [f"# {_comment(ln)}" if ln else "#" for ln in (header or "").splitlines()] if header else []
    for f in spec_fields(type(obj)):
        val = getattr(obj, f.name)
        info = f.info
        if val is None or (isinstance(val, float) and math.isnan(val)) or info.form == "custom":
            continue
        if info.form == "spec":
            body = spec_to_yaml(val, indent=indent + "  ")
            if body.strip():
                lines.append(f"{indent}{f.key}:")
                lines.append(body.rstrip("\n"))
        elif info.form == "vector" and info.keys:
            parts = ", ".join(
                f"{k}: {_yaml_value(v, info.kind, info.unit)}" for k, v in zip(info.keys, val, strict=True)
            )
            lines.append(f"{indent}{f.key}: {{{parts}}}")
        elif info.form in ("vector", "sequence"):
            lines.append(f"{indent}{f.key}: [{', '.join(_yaml_value(v, info.kind, info.unit) for v in val)}]")
        elif info.form == "quantity":
            lines.append(f"{indent}{f.key}: {_yaml_value(val, info.kind, info.unit)}")
        elif info.form in ("text", "choice"):
            if val != "" or f.required:
                lines.append(f"{indent}{f.key}: {json.dumps(val)}")
        elif info.form in ("integer", "boolean"):
            lines.append(f"{indent}{f.key}: {json.dumps(val)}")
    return "\n".join(lines) + "\n"
