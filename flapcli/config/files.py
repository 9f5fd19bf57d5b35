"""Vehicle, mission and sweep files: references between files, and the checks that need more
than one spec (hover-dependent limits, missions flown by sweeps).

Each ``read_*`` builds a spec with :class:`~flapcli.config.reader.Reader`, recording every
problem; ``load_*`` raises :class:`ConfigError` with all of them; ``validate_file`` runs the
same checks and returns them.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from ..aero.quasi_steady import hover_frequency
from ..control.specs import CONTROLLER_SPECS
from ..mission import Mission
from ..spec import KINDS as _SPEC_KINDS
from ..spec import spec_fields
from ..study.metrics import METRICS
from ..study.optimize import (
    SENSES,
    Objective,
    OptimizeSpec,
    Variable,
    VariableRange,
    closed_form_metrics,
    metric_names,
)
from ..study.parameters import (
    MISSION_PARAMETERS,
    apply_parameters,
    sweepable_parameters,
    vehicle_hover_problems,
)
from ..study.sensitivity import is_power_of_two, next_power_of_two, sobol_evaluations
from ..study.specs import ParameterRange, ParameterSpec, SweepSpec
from ..vehicle import Vehicle, vehicle_problems
from .reader import Reader, _type_name, closest, spec_to_dict
from .yamlio import ConfigError, Document, Problem, load_yaml, path_str

KIND_SI = {k: v[0] for k, v in _SPEC_KINDS.items()}


# --------------------------------------------------------------------------- paths
def resolve_relative(base_file: Path, ref: str) -> Path:
    """A path named in a file, relative to that file's folder."""
    p = Path(ref)
    return p if p.is_absolute() else (base_file.parent / p)


def path_escapes(base_file: Path, target: Path) -> bool:
    """True when ``target`` resolves outside the folder of ``base_file`` (via '..' or symlinks)."""
    try:
        target.resolve().relative_to(base_file.resolve().parent)
        return False
    except (ValueError, OSError, RuntimeError):  # RuntimeError: a symlink loop (Python < 3.13)
        return True


# --------------------------------------------------------------------------- vehicle
def vehicle_plausibility(v: Vehicle) -> list[tuple[str, str]]:
    """Admissible but probably unintended values (warnings, not errors): (key, message)."""
    out = []
    if not 1e-6 <= v.mass <= 1.0:
        out.append(("mass", f"{v.mass:g} kg is outside 1 mg - 1 kg (a unit slip?)"))
    for key, wing in (("wing", v.wing), ("wing_left", v.wing_left)):
        for k in ("chord", "length"):
            x = getattr(wing, k) if wing is not None else math.nan
            if not math.isnan(x) and not 1e-3 <= x <= 1.0:
                out.append((f"{key}.{k}", f"{x:g} m is outside 1 mm - 1 m (a unit slip?)"))
    for k in ("height", "width", "depth"):
        x = getattr(v.body, k)
        if math.isfinite(x) and not 1e-4 <= x <= 1.0:
            out.append((f"body.{k}", f"{x:g} m is outside 0.1 mm - 1 m (a unit slip?)"))
    roots = (("wing_root", v.wing_root), ("wing_root_left", v.wing_root_left))
    for key, p in roots:
        d = math.dist(p, (0.0, 0.0, 0.0)) if p is not None else math.nan
        if math.isfinite(d) and d > 1.0:
            out.append((key, f"{d:.4g} m from the body's centre, beyond 1 m (a unit slip?)"))
    if v.inertia is not None and all(math.isfinite(x) and x > 0 for x in v.inertia):
        b = v.body
        box = [v.mass * (b.width**2 + b.depth**2) / 12, v.mass * (b.height**2 + b.depth**2) / 12]
        box.append(v.mass * (b.height**2 + b.width**2) / 12)
        for axis, given, ref in zip("xyz", v.inertia, box, strict=True):
            if math.isfinite(ref) and ref > 0 and not 1e-3 <= given / ref <= 1e3:
                out.append(
                    (
                        "inertia",
                        f"I{axis * 2} = {given:g} kg m^2 is {given / ref:.3g} x the uniform box's "
                        f"{ref:.3g} kg m^2 (its mass in its box), outside 0.001 - 1000 x (a unit slip?)",
                    )
                )
                break
    plausible = (
        ("air_viscosity", v.air_viscosity, 1e-6, 1e-3, "Pa s", "air: 1.8e-05 Pa s"),
        ("air_density", v.air_density, 1e-2, 20.0, "kg/m^3", "air at sea level: 1.225 kg/m^3"),
        ("gravity", v.gravity, 0.1, 100.0, "m/s^2", "the Earth's: 9.81 m/s^2"),
        ("inertia_scale", v.inertia_scale, 0.1, 10.0, "", "a factor on the moments of inertia"),
        ("scaling.force", v.scaling.force, 1e-9, 1e3, "N", ""),
        ("scaling.moment", v.scaling.moment, 1e-12, 1e2, "N m", ""),
        ("scaling.bobweight_travel", v.scaling.bobweight_travel, 1e-6, 0.1, "m", ""),
    )
    for key, x, lo, hi, unit, note in plausible:
        if math.isfinite(x) and not lo <= x <= hi:
            u = f" {unit}" if unit else ""
            why = f"({note}; a unit slip?)" if note else "(a unit slip?)"
            out.append((key, f"{x:g}{u} is outside {lo:g} - {hi:g}{u} {why}"))
    k = v.aero.induced_power_factor
    if not 1.0 <= k <= 3.0:
        out.append(
            (
                "aero.induced_power_factor",
                f"{k:g} is outside 1 - 3 (1 is the ideal actuator disk; hovering insects 1.1 - 1.5)",
            )
        )
    return out


#: Hover frequencies (Hz) of the vehicles the wingbeat controller can be designed for
#: (insect-scale); outside them the identification flights of the design diverge.
FLYABLE_HOVER_FREQUENCY_HZ = (10.0, 2000.0)


def vehicle_unflyable(v: Vehicle) -> list[tuple[str, str]]:
    """Warnings that say a valid vehicle cannot be flown (:class:`UnflyableWarning`; ``flapcli
    validate`` exits 1): (key, message)."""
    lo, hi = FLYABLE_HOVER_FREQUENCY_HZ
    f0 = hover_frequency(v) / (2 * math.pi)
    if math.isfinite(f0) and not lo <= f0 <= hi:
        return [
            (
                "",
                f"the hover frequency {f0:.4g} Hz is outside {lo:g} Hz - {hi / 1e3:g} kHz "
                "(insect-scale vehicles), the range the controller can be designed for: "
                "it cannot be flown",
            )
        ]
    return []


def read_vehicle(r: Reader, data, path: tuple = (), default_name: str = "vehicle") -> Vehicle | None:
    """Build a :class:`Vehicle` from a mapping, recording every problem in ``r`` (and its
    plausibility warnings in ``r.warnings``)."""
    v = r.read(Vehicle, data, path, defaults={"name": default_name})
    if v is not None:
        n0 = len(r.problems)
        for key, msg in vehicle_hover_problems(v):
            r.error(path + tuple(key.split(".")), msg)
        if len(r.problems) > n0:
            return None
        for key, msg in vehicle_plausibility(v):
            r.warn(path + tuple(k for k in key.split(".") if k), msg)
        for key, msg in vehicle_unflyable(v):
            r.warn(path + tuple(k for k in key.split(".") if k), msg, unflyable=True)
    return v


def _path_argument(path, name: str = "path") -> None:
    """A file path argument of the Python API: a str or an os.PathLike (TypeError naming it)."""
    if isinstance(path, bool) or not isinstance(path, (str, os.PathLike)):
        raise TypeError(
            f"{name}: expected a file path (str or os.PathLike), got {type(path).__name__} {path!r:.60}"
        )


def _mapping_argument(data, name: str, optional: bool = False) -> None:
    """A mapping argument of the Python API (TypeError naming it)."""
    from collections.abc import Mapping

    if data is None and optional:
        return
    if not isinstance(data, Mapping):
        raise TypeError(
            f"{name}: expected a mapping (dict) of keys and values, got {type(data).__name__} {data!r:.60}"
        )


def load_vehicle(path: str | os.PathLike) -> Vehicle:
    """Load and validate a vehicle file.

    Raises
    ------
    ConfigError
        With every problem found (file, key, line).
    """
    return load_file(path, "vehicle")


def make_vehicle(data: dict | None = None, **fields) -> Vehicle:
    """A vehicle from Python data with units, checked exactly as a vehicle file is.

    Parameters
    ----------
    data : dict, optional
        The mapping a vehicle file holds; keyword arguments add to it (or replace keys).
    **fields
        Keys of a vehicle file: ``mass="90 mg"``, ``wing={"chord": "4 mm", ...}``...

    Raises
    ------
    ConfigError
        With every problem found (``<python>`` in place of the file name).

    Examples
    --------
    >>> from flapcli import make_vehicle
    >>> v = make_vehicle(
    ...     name="long-wing", mass="90 mg", body={"height": "14 mm", "width": "8 mm", "depth": "3 mm"},
    ...     wing={"chord": "4 mm", "taper_start": "3 mm", "length": "18 mm", "alpha": "45 deg"},
    ...     wing_root={"x": "2 mm", "y": "4 mm", "z": "0 mm"},
    ... )
    >>> v.wing.length, round(v.mass, 9)
    (0.018, 9e-05)
    """
    _mapping_argument(data, "data", optional=True)
    doc = Document("<python>", {**(data or {}), **fields})
    r = Reader(doc)
    v = read_vehicle(r, doc.data, default_name="vehicle")
    r.raise_if_problems()
    return v


def vehicle_to_dict(vehicle: Vehicle) -> dict:
    """The resolved vehicle in SI, as plain data (manifests, sweeps, and a vehicle file that
    reads back to the same vehicle)."""
    return spec_to_dict(vehicle)


def _read_vehicle_ref(r: Reader, doc: Document, ref, path: tuple):
    """A vehicle given as a path (relative to the referring file) or inline."""
    if isinstance(ref, dict):
        return read_vehicle(r, ref, path), "inline", False
    if not isinstance(ref, str) or not ref.strip():
        r.error(path, "expected a vehicle file path or an inline vehicle mapping")
        return None, "", False
    target = resolve_relative(doc.path or Path("."), ref)
    escapes = path_escapes(doc.path or Path("."), target)
    if escapes:
        r.note(f"{doc.file}: {path_str(path)}: reads {target}, outside this file's folder")
    vdoc = _referenced(r, doc, target, path, "vehicle")
    if vdoc is None:
        return None, str(target), escapes
    vr = Reader(vdoc)
    veh = read_vehicle(vr, vdoc.data, default_name=Path(target).stem)
    r.absorb(vr)
    return veh, str(target), escapes


def _looks_like(kind: str, data) -> bool:
    """Whether a mapping has at least one key of a flapcli file of ``kind``."""
    # any tool's file has a name and a description
    keys = {f.key for f in spec_fields(FILE_KINDS[kind].spec)} - {"name", "description"}
    return isinstance(data, dict) and any(k in data for k in keys)


def _referenced(r: Reader, doc: Document, target: Path, path: tuple, kind: str) -> Document | None:
    """Load a file named by another, or record why not. A file that is not a flapcli file of
    that kind is reported without echoing anything it holds."""
    try:
        tdoc = load_yaml(target)
    except ConfigError as exc:
        for p in exc.problems:
            r.problems.append(
                Problem(p.file, p.path, p.message + f" (referenced by {doc.file}: {path_str(path)})", p.line)
            )
        return None
    found = detect_kind(tdoc.data)
    # detect_kind calls anything that is not another kind a vehicle: that needs a vehicle's key
    if found != kind and (found != "vehicle" or _looks_like(found, tdoc.data)):
        r.error(path, f"{target} is {FILE_KINDS[found].article} file, not {FILE_KINDS[kind].article} file")
        return None
    if not _looks_like(kind, tdoc.data):
        r.error(path, f"{target} is not a flapcli {kind} file (none of its keys)")
        return None
    return tdoc


# --------------------------------------------------------------------------- mission
def _read_controller(r: Reader, value: Any, path: tuple, has_waypoints: bool, doc: Document | None = None):
    default = "wingbeat" if has_waypoints else "open_loop"
    if value is None:
        value = {"type": default}
    if not isinstance(value, dict):
        r.error(path, "expected a mapping")
        return None
    ctype = value.get("type", default)
    if not isinstance(ctype, str) or ctype not in CONTROLLER_SPECS:  # a list is not even hashable
        r.error(path + ("type",), f"must be one of {', '.join(CONTROLLER_SPECS)}; got {ctype!r}"[:160])
        return None

    def design_vehicle(rd, v, p):
        if doc is None:
            rd.error(p, "a design vehicle is read with its mission")
            return None
        return _read_vehicle_ref(rd, doc, v, p)[0]

    return r.read(
        CONTROLLER_SPECS[ctype], {"type": ctype, **value}, path, custom={"design_vehicle": design_vehicle}
    )


def read_mission(r: Reader, doc: Document, data=None, path: tuple = ()) -> Mission | None:
    """Build a :class:`Mission`, recording every problem in ``r``."""
    data = doc.data if data is None else data
    found: dict[str, Any] = {}

    def vehicle(rd, value, p):
        veh, found["source"], found["escapes"] = _read_vehicle_ref(rd, doc, value, p)
        return veh

    def controller(rd, value, p):
        wps = data.get("waypoints") if isinstance(data, dict) else None
        return _read_controller(rd, value, p, bool(wps), doc)

    n0 = len(r.problems)
    m = r.read(
        Mission,
        data,
        path,
        custom={"vehicle": vehicle, "controller": controller},
        defaults={"name": Path(doc.file).stem},
    )
    if m is not None and m.controller is None:
        ctl = _read_controller(r, None, path + ("controller",), bool(m.waypoints), doc)
        m = replace(m, controller=ctl)
        for key, msg in m.check():
            r.error(path + tuple(_split_key(key)), msg)
    if m is None or len(r.problems) > n0:
        return None
    far = [("initial.position", m.initial.position)]
    far += [(f"waypoints[{i}].position", w.position) for i, w in enumerate(m.waypoints)]
    for key, p in far:
        d = math.dist(p, (0.0, 0.0, 0.0))
        if d > 1000.0:
            r.warn(path + tuple(_split_key(key)), f"{d:.4g} m from the origin (a unit slip?)")
    f0 = hover_frequency(m.vehicle) / (2 * math.pi)
    if math.isfinite(f0) and f0 > 0 and m.duration * f0 < 1.0:
        r.warn(
            path + ("duration",),
            f"{m.duration:g} s is shorter than one wingbeat ({1e3 / f0:.3g} ms at hover): nothing "
            "is flown but the start (a unit slip?)",
        )
    source, escapes = found.get("source", "inline"), found.get("escapes", False)
    return replace(m, vehicle_source=source, vehicle_path_escapes=escapes)


def _split_key(key: str) -> list:
    from .reader import _split

    return _split(key)


def load_mission(path: str | os.PathLike) -> Mission:
    """Load and validate a mission file (and the vehicle it names).

    Raises
    ------
    ConfigError
        With every problem found (file, key, line).
    """
    return load_file(path, "mission")


def make_mission(data: dict, base: str | os.PathLike = ".") -> Mission:
    """A mission from Python data with units, checked exactly as a mission file is; a vehicle
    named by path is looked for relative to the folder ``base``.

    Examples
    --------
    >>> from flapcli import make_mission
    >>> m = make_mission({"vehicle": "configs/paper_vehicle.yaml", "duration": "1 s",
    ...                   "waypoints": [{"time": "0 s", "position": ["0 mm", "0 mm", "0 mm"]}]})
    >>> m.controller.type, m.settings.model
    ('wingbeat', 'truth')
    """
    _mapping_argument(data, "data")
    _path_argument(base, "base")
    doc = Document("<python>", data, path=Path(base) / "<python>")
    r = Reader(doc)
    m = read_mission(r, doc)
    r.raise_if_problems()
    return m


def mission_to_dict(m: Mission) -> dict:
    """The resolved mission in SI, as plain data (the vehicle inline; a mission file that reads
    back to the same mission)."""
    custom: dict = {"vehicle": vehicle_to_dict, "design_vehicle": vehicle_to_dict}
    custom["controller"] = lambda c: spec_to_dict(c, custom)
    return spec_to_dict(m, custom=custom)


# --------------------------------------------------------------------------- sweep
def _parameter_kind(r: Reader, name, path: tuple, mission: bool = False) -> tuple[str, str] | None:
    """(unit kind, stored unit) of a dotted path into the vehicle (or, with ``mission``, one of
    the flown mission's parameters), or None with the problem recorded (with a suggestion for a
    near miss)."""
    kinds = sweepable_parameters()
    if mission:
        kinds.update({k: (kind, unit) for k, (kind, unit, _) in MISSION_PARAMETERS.items()})
    if name in kinds:
        return kinds[name]
    hint = closest(name, kinds)
    r.error(
        path,
        "not a sweepable parameter"
        + (f" (did you mean {hint!r}?)" if hint else f"; one of {_path_groups(kinds)}"),
    )
    return None


def _path_groups(paths) -> str:
    """The sweepable paths grouped by their first part (``wing.*``), so that the line naming
    them stays short however many the registries hold (docs/reference lists each one)."""
    groups: dict[str, str] = {}
    for p in paths:
        head, dot, _ = p.partition(".")
        groups[head] = f"{head}.*" if dot else groups.get(head, head)
    return ", ".join(groups.values())


def _quantity_reader(kind: str, unit: str):
    """A custom field reader for one quantity of ``kind`` (a parameter's bound, value ...)."""

    def one(rd: Reader, v, p: tuple) -> float:
        return rd.quantity(v, p, kind, unit)

    return one


#: Where a bare number (SI) of a swept or optimised quantity is plausible for an insect-scale
#: vehicle; outside, it warns that it was read in SI (a bound of `3` on a chord is 3 m).
BARE_PLAUSIBLE = {"length": (1e-6, 1.0), "mass": (1e-7, 1.0)}


def _bare_slips(r: Reader, raw: Any, path: tuple, kind: str, unit: str) -> None:
    """Warn for bare numbers of a parameter's or variable's entries (low, high, mean, std,
    start, stop) that are probably a slip: beside an entry written with a unit and 100 times
    away from it, or outside :data:`BARE_PLAUSIBLE` for the kind; the warning names the key
    and the unit the number was read in."""
    from .units import parse_quantity

    if not isinstance(raw, dict) or unit or kind == "number":
        return
    keys = ("low", "high", "mean", "std", "start", "stop")
    si = KIND_SI.get(kind, "")
    ref = None
    for k in keys:
        v = raw.get(k)
        if isinstance(v, str):
            try:
                x = abs(parse_quantity(v, kind))
            except ValueError:
                continue
            if x > 0:
                ref = (k, v, x)
                break
    for k in keys:
        v = raw.get(k)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or v == 0:
            continue
        x = abs(float(v))
        if ref is not None and not ref[2] / 100 <= x <= ref[2] * 100:
            r.warn(
                path + (k,),
                f"a bare {v:g} is read in SI ({v:g} {si}), {x / ref[2]:.3g} times {ref[0]} "
                f"({ref[1]}); write the unit",
            )
        elif (
            ref is None
            and kind in BARE_PLAUSIBLE
            and not BARE_PLAUSIBLE[kind][0] <= x <= BARE_PLAUSIBLE[kind][1]
        ):
            lo, hi = BARE_PLAUSIBLE[kind]
            r.warn(
                path + (k,),
                f"a bare {v:g} is read in SI ({v:g} {si}), outside the plausible {lo:g} - {hi:g} {si}; "
                "write the unit",
            )


def _read_parameters(r: Reader, value: Any, path: tuple):
    if not isinstance(value, dict) or not value:
        r.error(path, "expected a non-empty mapping of dotted paths")
        return ()
    out = []
    for name, spec in value.items():
        pp = path + (name,)
        found = _parameter_kind(r, name, pp, mission=True)
        if found is None:
            continue
        kind, unit = found
        one = _quantity_reader(kind, unit)

        def many(rd, v, p, kind=kind, unit=unit):
            if not isinstance(v, list) or not v:
                rd.error(p, "expected a non-empty list")
                return None
            return tuple(rd.quantity(x, p + (i,), kind, unit) for i, x in enumerate(v))

        custom = {k: one for k in ("start", "stop", "low", "high", "mean", "std")}
        custom["values"] = many
        _bare_slips(r, spec, pp, kind, unit)
        n0 = len(r.problems)
        rng = r.read(ParameterRange, spec, pp, custom=custom)
        if rng is None or len(r.problems) > n0:
            continue
        values = rng.values
        if values is None and (rng.start is not None or rng.stop is not None or rng.num is not None):
            for k in ("start", "stop", "num"):
                if getattr(rng, k) is None:
                    r.error(pp + (k,), "missing required key")
            if rng.start is not None and rng.stop is not None and rng.num:
                import numpy as np

                values = tuple(float(x) for x in np.linspace(rng.start, rng.stop, rng.num))
        if rng.distribution == "normal":
            for k in ("mean", "std"):
                if getattr(rng, k) is None:
                    r.error(pp + (k,), "missing required key")
            if rng.std is not None and not rng.std > 0:
                r.error(pp + ("std",), "must be positive")
        elif rng.low is not None or rng.high is not None:
            for k in ("low", "high"):
                if getattr(rng, k) is None:
                    r.error(pp + (k,), "missing required key")
            if rng.low is not None and rng.high is not None and not rng.low < rng.high:
                r.error(pp, f"need low < high (got {rng.low:g}, {rng.high:g} SI)")
        out.append(
            ParameterSpec(
                name,
                values,
                rng.low if rng.distribution != "normal" else None,
                rng.high if rng.distribution != "normal" else None,
                rng.distribution,
                rng.mean,
                rng.std,
                _written_unit(spec),
            )
        )
    return tuple(out)


def _written_unit(spec) -> str | None:
    """The unit a parameter's range is written in (its first quantity with a unit)."""
    from .units import unit_expression

    if not isinstance(spec, dict):
        return None
    for key in ("values", "start", "stop", "low", "high", "mean", "std"):
        vals = spec.get(key)
        for v in vals if isinstance(vals, list) else [vals]:
            u = unit_expression(v)
            if u:
                return u
    return None


def _read_plots(r: Reader, value: Any, path: tuple, metrics: tuple) -> tuple | None:
    """``plots:`` a list of metric columns of the sweep's metrics."""
    if value is None:
        return None
    if not isinstance(value, list) or not value or not all(isinstance(x, str) for x in value):
        r.error(path, "expected a non-empty list of metric columns")
        return None
    known = metric_names(metrics)
    out = []
    for i, name in enumerate(value):
        if name in known:
            out.append(name)
            continue
        hint = closest(name, known)
        r.error(
            path + (i,),
            f"{name[:80]!r} is not a metric column of this sweep's metrics ({', '.join(metrics)})"
            + (f"; did you mean {hint!r}?" if hint else ""),
        )
    return tuple(dict.fromkeys(out))


def _read_fly_mission(r: Reader, doc: Document, ref, path: tuple):
    if not isinstance(ref, str) or not ref.strip():
        r.error(path, "expected a mission file path")
        return None
    target = resolve_relative(doc.path or Path("."), ref)
    if path_escapes(doc.path or Path("."), target):
        r.note(f"{doc.file}: {path_str(path)}: reads {target}, outside this file's folder")
    mdoc = _referenced(r, doc, target, path, "mission")
    if mdoc is None:
        return None
    mr = Reader(mdoc)
    mission = read_mission(mr, mdoc)
    r.absorb(mr)
    return mission


def read_sweep(r: Reader, doc: Document):
    """Build a :class:`flapcli.study.specs.SweepSpec`, recording every problem in ``r``."""
    found: dict[str, Any] = {}

    def vehicle(rd, value, p):
        return _read_vehicle_ref(rd, doc, value, p)[0]

    def metrics(rd, value, p):
        if not isinstance(value, list) or not value:
            rd.error(p, "expected a non-empty list")
            return ()
        names = []
        for i, m in enumerate(value):
            if isinstance(m, dict) and set(m) == {"fly"}:
                found["mission"] = _read_fly_mission(rd, doc, m["fly"], p + (i, "fly"))
                names.append("fly")
            elif isinstance(m, str) and m in METRICS and m != "fly":
                names.append(m)
            else:
                if isinstance(m, dict):
                    shown = f": a mapping with keys {', '.join(map(str, m))}" if m else ": an empty mapping"
                else:
                    shown = f" {m!r}" if isinstance(m, (str, int, float)) else f": {_type_name(m)}"
                choices = ", ".join(x for x in METRICS if x != "fly")
                rd.error(p + (i,), f"unknown metric{shown} ({choices}, or {{fly: MISSION.yaml}})"[:200])
        return tuple(dict.fromkeys(names))

    def fly(rd, value, p):
        found["mission"] = _read_fly_mission(rd, doc, value, p)
        return None

    n0 = len(r.problems)
    s = r.read(
        SweepSpec,
        doc.data,
        (),
        custom={
            "vehicle": vehicle,
            "parameters": _read_parameters,
            "metrics": metrics,
            "fly": fly,
            "plots": lambda rd, value, p: value,  # checked below, against the metrics
        },
        defaults={"name": Path(doc.file).stem},
    )
    if s is None:
        return None
    metrics_ = s.metrics
    if found.get("mission") is not None and "fly" not in metrics_:
        metrics_ = (*metrics_, "fly")
    plots = _read_plots(r, s.plots, ("plots",), metrics_) if s.plots is not None else None
    s = replace(s, metrics=metrics_, mission=found.get("mission"), plots=plots)
    _check_mission_parameters(r, s)
    for p in s.parameters:
        pp = ("parameters", p.path)
        if s.design == "grid" and p.values is None:
            r.error(pp, "a grid design needs values: [...] or start/stop/num")
        if s.design != "grid" and p.values is None and p.low is None and p.mean is None:
            r.error(pp, f"a {s.design} design needs low/high, mean/std (distribution: normal) or values")
    if s.design == "grid" and s.parameters and all(p.values for p in s.parameters):
        n = math.prod(len(p.values) for p in s.parameters)
        if n > 10_000_000:
            r.error(("parameters",), f"the grid has {n} designs; the limit is 10,000,000")
    if s.design == "sobol":
        if s.samples < 4:
            r.error(
                ("samples",),
                f"a sobol design needs at least 4 samples (the intervals come from independent "
                f"replicates of at least 2 each), got {s.samples}",
            )
        if len(s.parameters) < 2:
            r.error(
                ("parameters",),
                "a sobol design needs at least two parameters (with one, it explains all of the "
                "variance by itself: S1 = ST = 1)",
            )
        n = sobol_evaluations(s.samples, len(s.parameters))
        if n > 10_000_000:
            r.error(
                ("samples",),
                f"{s.samples} samples of {len(s.parameters)} parameters make {n} designs "
                "(samples x (parameters + 2)); the limit is 10,000,000",
            )
        if not is_power_of_two(s.samples) and len(r.problems) == n0:
            up = next_power_of_two(s.samples)
            r.warn(
                ("samples",),
                f"{s.samples} is not a power of two; rounded up to {up} (Sobol' points are balanced "
                "only at powers of two, and the error is several times larger between them)",
            )
            s = replace(s, samples=up)
            if sobol_evaluations(up, len(s.parameters)) > 10_000_000:
                r.error(
                    ("samples",),
                    f"rounded up to {up}, {len(s.parameters)} parameters make "
                    f"{sobol_evaluations(up, len(s.parameters))} designs; the limit is 10,000,000",
                )
    if len(r.problems) > n0:
        return None
    return s


def _check_mission_parameters(r: Reader, s) -> None:
    """The flown mission's parameters (``fly.*``) need a flown mission that has what they change."""
    for p in s.parameters:
        if p.path not in MISSION_PARAMETERS:
            continue
        pp = ("parameters", p.path)
        if s.mission is None:
            r.error(pp, "a parameter of the flown mission needs one: metrics: [{fly: MISSION.yaml}]")
            continue
        env = getattr(s.mission, "environment", None)
        if p.path == "fly.wind_heading" and (env is None or not any(env.wind[1:])):
            r.error(pp, "the flown mission has no horizontal steady wind (environment.wind) to turn")
        if (
            p.path == "fly.seed"
            and getattr(s.mission, "sensors", None) is None
            and (env is None or getattr(env, "turbulence", None) is None)
        ):
            r.error(pp, "the flown mission has neither sensors: nor environment.turbulence to seed")


def load_sweep(path: str | os.PathLike):
    """Load and validate a sweep file (and the vehicle and mission it names).

    Raises
    ------
    ConfigError
        With every problem found (file, key, line).
    """
    return load_file(path, "sweep")


def sweep_to_dict(s) -> dict:
    """The resolved sweep in SI, as plain data (vehicle and mission inline)."""
    from dataclasses import asdict

    return {
        "name": s.name,
        "base_vehicle": vehicle_to_dict(s.base),
        "design": s.design,
        "samples": s.samples,
        "seed": s.seed,
        "metrics": list(s.metrics),
        # the unit a parameter was written in, and the plots, change no result: kept out of
        # the resolved config (and so of the hash --resume checks)
        "parameters": [{k: v for k, v in asdict(p).items() if k != "unit"} for p in s.parameters],
        "batch_size": s.batch_size,
        "mission": mission_to_dict(s.mission) if s.mission is not None else None,
    }


# --------------------------------------------------------------------------- optimize


def _read_objective(r: Reader, value: Any, path: tuple):
    """``{minimize: METRIC}`` or ``{maximize: METRIC}`` as an :class:`~flapcli.study.optimize.Objective`."""
    if not isinstance(value, dict) or len(value) != 1:
        r.error(path, "expected {minimize: METRIC} or {maximize: METRIC}")
        return None
    ((sense, metric),) = value.items()
    if sense not in SENSES:
        hint = closest(sense, SENSES)
        r.error(
            path + (sense,),
            "expected minimize or maximize" + (f" (did you mean {hint!r}?)" if hint else ""),
        )
        return None
    if not isinstance(metric, str) or not metric.strip():
        r.error(path + (sense,), "expected a metric name")
        return None
    return Objective(metric, sense)


def _read_objectives(r: Reader, value: Any, path: tuple):
    if not isinstance(value, list) or len(value) != 2:
        r.error(path, "expected a list of two objectives: [{minimize: M1}, {maximize: M2}]")
        return None
    objs = tuple(_read_objective(r, v, path + (i,)) for i, v in enumerate(value))
    return None if None in objs else objs


def _read_variables(r: Reader, value: Any, path: tuple):
    """``path: {low, high}`` entries, each bound in the dotted path's unit kind."""
    if not isinstance(value, dict) or not value:
        r.error(path, "expected a non-empty mapping of dotted paths to {low, high}")
        return ()
    out = []
    for name, spec in value.items():
        pp = path + (name,)
        found = _parameter_kind(r, name, pp)
        if found is None:
            continue
        one = _quantity_reader(*found)
        _bare_slips(r, spec, pp, *found)
        n0 = len(r.problems)
        rng = r.read(VariableRange, spec, pp, custom={"low": one, "high": one})
        if rng is None or len(r.problems) > n0:
            continue
        if not rng.low < rng.high:
            r.error(pp, f"need low < high (got {rng.low:g}, {rng.high:g} SI)")
            continue
        out.append(Variable(name, rng.low, rng.high))
    return tuple(out)


def _variable_bound_problems(r: Reader, spec) -> None:
    """A bound that by itself makes the base vehicle inadmissible (a negative chord, a hinge
    angle of 90 deg), reported at the bound: every design there would be rejected."""
    for var in spec.variables:
        for side in ("low", "high"):
            value = getattr(var, side)
            try:
                probs = vehicle_problems(apply_parameters(spec.base, {var.path: value}))
            except (TypeError, ValueError) as exc:
                probs = [(var.path, str(exc))]
            for key, msg in probs:
                if key == var.path:
                    r.error(("variables", var.path, side), f"{msg} (the vehicle at this bound is invalid)")


def _check_metrics(r: Reader, data) -> None:
    """Every metric an objective or a constraint names is a numeric column of the metrics
    evaluated (the fly_* ones need a mission). Read off the document itself, so that a bad
    name is reported beside every other problem of the file."""
    if not isinstance(data, dict):
        return
    known = metric_names(closed_form_metrics() + (("fly",) if data.get("fly") is not None else ()))
    flown = metric_names((*closed_form_metrics(), "fly"))
    named: list[tuple[object, tuple]] = []

    def objective(o, path):
        if isinstance(o, dict) and len(o) == 1:
            ((sense, metric),) = o.items()
            if sense in SENSES:
                named.append((metric, path + (sense,)))

    objective(data.get("objective"), ("objective",))
    pareto = data.get("pareto")
    if isinstance(pareto, dict) and isinstance(pareto.get("objectives"), list):
        for i, o in enumerate(pareto["objectives"]):
            objective(o, ("pareto", "objectives", i))
    if isinstance(data.get("constraints"), list):
        for i, c in enumerate(data["constraints"]):
            if isinstance(c, dict) and "metric" in c:
                named.append((c["metric"], ("constraints", i, "metric")))
    for metric, path in named:
        if not isinstance(metric, str) or metric in known:
            continue  # not text: the reader says so
        if metric in flown:
            r.error(
                path, f"{metric} is a flight metric: it needs fly: MISSION.yaml (a mission flown per design)"
            )
            continue
        hint = closest(metric, flown)
        r.error(
            path,
            f"unknown metric {metric!r}"
            + (
                f" (did you mean {hint!r}?)"
                if hint
                else "; the metric columns are in docs/reference/configuration.md"
            ),
        )


def read_optimize(r: Reader, doc: Document):
    """Build a :class:`flapcli.study.optimize.OptimizeSpec`, recording every problem in ``r``."""

    def vehicle(rd, value, p):
        return _read_vehicle_ref(rd, doc, value, p)[0]

    def fly(rd, value, p):
        if isinstance(value, dict):  # inline, as optimize_to_dict writes it
            mr = Reader(doc)
            m = read_mission(mr, doc, data=value, path=p)
            rd.problems.extend(mr.problems)
            return m
        return _read_fly_mission(rd, doc, value, p)

    n0 = len(r.problems)
    s = r.read(
        OptimizeSpec,
        doc.data,
        (),
        custom={
            "vehicle": vehicle,
            "variables": _read_variables,
            "objective": _read_objective,
            "objectives": _read_objectives,
            "fly": fly,
        },
        defaults={"name": Path(doc.file).stem},
    )
    _check_metrics(r, doc.data)
    if s is None:
        return None
    _variable_bound_problems(r, s)
    if len(r.problems) > n0:
        return None
    return s


def load_optimize(path: str | os.PathLike):
    """Load and validate an optimisation file (and the vehicle and mission it names).

    Raises
    ------
    ConfigError
        With every problem found (file, key, line).
    """
    return load_file(path, "optimize")


def optimize_to_dict(s) -> dict:
    """The resolved optimisation in SI, as plain data: an optimisation file (vehicle and
    mission inline) that reads back to the same problem."""
    return spec_to_dict(
        s,
        custom={
            "vehicle": vehicle_to_dict,
            "variables": lambda vs: {v.path: {"low": v.low, "high": v.high} for v in vs},
            "objective": lambda o: {o.sense: o.metric},
            "objectives": lambda os_: [{o.sense: o.metric} for o in os_],
            "fly": mission_to_dict,
        },
    )


# --------------------------------------------------------------------------- kinds
@dataclass(frozen=True)
class FileKind:
    """One kind of flapcli file: how it is recognised, read, named, and which command takes it."""

    kind: str
    article: str  # "a vehicle": how messages name a file of this kind
    command: str  # the command that reads it
    marks: tuple[str, ...]  # top-level keys that make a document this kind (the vehicle: none)
    spec: type  # the spec its keys come from
    read: Callable[[Reader, Document], Any]  # the spec read from a document, problems in the reader


def _read_vehicle_file(r: Reader, doc: Document) -> Vehicle | None:
    return read_vehicle(r, doc.data, default_name=Path(doc.file).stem)


#: The kinds of flapcli files, vehicle first; a document is the last kind whose marks it has
#: (an optimisation file names a vehicle, a sweep file a mission), a vehicle when it has none.
FILE_KINDS: dict[str, FileKind] = {
    k.kind: k
    for k in (
        FileKind("vehicle", "a vehicle", "flapcli derivatives / rank", (), Vehicle, _read_vehicle_file),
        FileKind(
            "mission",
            "a mission",
            "flapcli fly",
            ("duration", "waypoints", "controller"),
            Mission,
            read_mission,
        ),
        FileKind("sweep", "a sweep", "flapcli sweep", ("parameters", "design"), SweepSpec, read_sweep),
        FileKind(
            "optimize",
            "an optimisation",
            "flapcli optimize",
            ("variables", "objective", "pareto"),
            OptimizeSpec,
            read_optimize,
        ),
    )
}
KINDS = tuple(FILE_KINDS)


def detect_kind(data) -> str:
    """vehicle | mission | sweep | optimize, from the top-level keys of a document."""
    if isinstance(data, dict):
        for k in reversed(FILE_KINDS.values()):
            if any(m in data for m in k.marks):
                return k.kind
    return "vehicle"


def load_file(path: str | os.PathLike, kind: str):
    """Load and validate a file of ``kind`` (and the files it names): its spec.

    Raises
    ------
    ConfigError
        With every problem found (file, key, line), or when the file is of another kind.
    """
    _path_argument(path)
    if kind not in FILE_KINDS:
        raise ValueError(f"kind: must be one of {', '.join(FILE_KINDS)}; got {kind!r:.40}")
    doc = load_yaml(path)
    found = detect_kind(doc.data)
    if found != kind:
        raise wrong_kind(doc.file, found, kind)
    r = Reader(doc)
    spec = FILE_KINDS[kind].read(r, doc)
    r.raise_if_problems()
    return spec


def wrong_kind(file: str, kind: str, wanted: str) -> ConfigError:
    """The one-line error for a file of the wrong kind."""
    return ConfigError(
        [
            Problem(
                file,
                "",
                f"this is {FILE_KINDS[kind].article} file; {FILE_KINDS[wanted].command} needs "
                f"{FILE_KINDS[wanted].article} file ({FILE_KINDS[kind].command} takes this one)",
            )
        ]
    )


def validate_file(path: str | os.PathLike, kind: str | None = None) -> tuple[str, list[Problem]]:
    """Check one config file without running anything: (kind, every problem found)."""
    try:
        doc = load_yaml(path)
    except ConfigError as exc:
        return kind or "unknown", exc.problems
    k = kind or detect_kind(doc.data)
    r = Reader(doc)
    try:
        FILE_KINDS[k].read(r, doc)
    except ConfigError as exc:
        r.problems.extend(exc.problems)
    if not r.problems:
        r.emit()
    return k, r.problems


def spec_keys(cls: type, prefix: str = "") -> list[str]:
    """Every key path a spec accepts in files (nested specs expanded), for docs and tests."""
    out = []
    for f in spec_fields(cls):
        out.append(prefix + f.key)
        if f.info.form in ("spec", "specs") and f.info.item is not None:
            sub = f"{prefix}{f.key}[]." if f.info.form == "specs" else f"{prefix}{f.key}."
            out.extend(spec_keys(f.info.item, sub))
    return out
