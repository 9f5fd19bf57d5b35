"""What a design study may vary, and whether a design is an admissible vehicle.

Each design is a set of values (SI) for dotted paths into the vehicle (``wing.length``,
``mass``, ``wing_root.x``, ...), read off the vehicle's specs. :func:`design_problems` checks a
batch of designs as a vehicle file would be checked (declared bounds, each spec's cross-field
checks, and the frequency limits against the hover frequency).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from ..aero.quasi_steady import hover_frequency
from ..spec import spec_fields
from ..vehicle import Vehicle, WingOverride


def _field_infos() -> dict:
    """Dotted path -> (the spec class owning it, its field name, its FieldInfo)."""
    out = {}

    def walk(cls, prefix):
        for f in spec_fields(cls):
            if f.info.form == "quantity":
                out[prefix + f.key] = (cls, f.name, f.info)
            elif f.info.form == "vector" and f.info.keys:
                for k in f.info.keys:
                    out[f"{prefix}{f.key}.{k}"] = (cls, f.name, f.info)
            elif f.info.form == "spec":
                walk(f.info.item, f"{prefix}{f.key}.")

    walk(Vehicle, "")
    return out


def sweepable_parameters() -> dict[str, tuple[str, str]]:
    """Dotted paths into the vehicle that a sweep may vary: path -> (unit kind, stored unit),
    read off the vehicle's specs (every scalar quantity, and each component of the vectors
    written as mappings: ``wing_root``, ``wing_root_left``, ``cg``)."""
    return {path: (info.kind, info.unit) for path, (_, _, info) in _field_infos().items()}


#: Sweepable dotted paths -> unit kind (see :func:`sweepable_parameters`).
PARAMETER_KINDS = {path: kind for path, (kind, _) in sweepable_parameters().items()}

#: Parameters of the flown mission rather than the vehicle (a flight sweep only): path ->
#: (unit kind, stored unit, what it does). Applied by :func:`flapcli.study.metrics.apply_mission_parameters`.
MISSION_PARAMETERS = {
    "fly.wind_heading": (
        "angle",
        "",
        "turns the flown mission's steady wind about the vertical X to this heading (0 blows toward "
        "+Z, +90 deg toward -Y), its horizontal speed and vertical part kept",
    ),
    "fly.seed": (
        "number",
        "",
        "seed of the flown mission's sensor noise and turbulence (rounded down to a whole number)",
    ),
}


def vehicle_parameters(params: dict) -> dict:
    """The values of ``params`` that are paths into the vehicle (not :data:`MISSION_PARAMETERS`)."""
    return {p: v for p, v in params.items() if p not in MISSION_PARAMETERS}


def apply_parameters(base: Vehicle, params: dict) -> Vehicle:
    """The base vehicle with dotted-path values replaced (SI).

    A left-wing key (``wing_left.*``, ``wing_root_left.*``) of a base without one starts from
    the mirror of the right wing as it is after the other paths (so that a sweep of
    ``wing.chord`` and ``wing_left.length`` keeps the left chord equal to the swept right one);
    ``cg.*`` starts from the box centre.
    """
    v = base
    params = vehicle_parameters(params)
    left_last = sorted(params, key=lambda p: p.startswith(("wing_left.", "wing_root_left.")))
    for path in left_last:
        val = float(params[path])
        head, _, tail = path.partition(".")
        if not tail:
            v = replace(v, **{head: val})
        elif head in ("wing_root", "wing_root_left", "cg"):
            cur = getattr(v, head)
            if cur is None:
                cur = (
                    (v.wing_root[0], -v.wing_root[1], v.wing_root[2])
                    if head == "wing_root_left"
                    else (0.0,) * 3
                )
            vec = list(cur)
            vec["xyz".index(tail)] = val
            v = replace(v, **{head: tuple(vec)})
        elif head == "wing_left":
            v = replace(v, wing_left=replace(v.wing_left or WingOverride(), **{tail: val}))
        else:
            v = replace(v, **{head: replace(getattr(v, head), **{tail: val})})
    return v


def vehicle_hover_problems(v: Vehicle) -> list[tuple[str, str]]:
    """Checks that need the hover frequency: frequency limits consistent with hover."""
    out = []
    try:
        w0 = hover_frequency(v)
    except (ValueError, ZeroDivisionError, FloatingPointError):
        return out
    if not math.isfinite(w0) or w0 <= 0:
        return [("wing", "the wing makes no lift at this alpha (hover frequency undefined)")]
    lo, hi = v.limits.omega_bounds(w0)
    hz = 1 / (2 * math.pi)
    if not lo < w0 < hi:
        out.append(
            (
                "limits",
                f"the hover frequency {w0 * hz:.4g} Hz must lie inside the frequency limits "
                f"[{lo * hz:.4g}, {hi * hz:.4g}] Hz",
            )
        )
    return out


_INFOS: dict = {}


def design_problems(base: Vehicle, columns: dict[str, np.ndarray], n: int) -> list[list[str]]:
    """Why each of N designs is not an admissible vehicle (empty lists when it is).

    The base vehicle was checked when it was read, so only the swept paths can break it: their
    declared bounds are checked on whole columns, and the cross-field checks (``check()``) of the
    specs they belong to on each design (a wing whose taper starts beyond its tip ...).
    """
    if not _INFOS:
        _INFOS.update(_field_infos())
    probs: list[list[str]] = [[] for _ in range(n)]
    groups: dict[str, dict[str, np.ndarray]] = {}
    for path, col in columns.items():
        info = _INFOS[path][2]
        bad = ~np.isfinite(col)
        for attr, op in (
            ("gt", np.greater),
            ("ge", np.greater_equal),
            ("lt", np.less),
            ("le", np.less_equal),
        ):
            bound = getattr(info, attr)
            if bound is not None:
                bad |= ~op(col, bound)
        for i in np.flatnonzero(bad):
            msg = info.check(float(col[i])) if np.isfinite(col[i]) else f"must be finite, got {col[i]!r}"
            probs[i].append(f"{path}: {msg}")
        head, _, tail = path.partition(".")
        # a nested spec with its own checks (wing, limits) is checked alone; the vector keys
        # (wing_root, cg, ...) and the specs checked by the vehicle (body, wing_left) with it
        own = tail and callable(getattr(getattr(base, head, None), "check", None))
        groups.setdefault(head if own else "", {})[path] = col
    for head, cols in groups.items():
        lists = {p: c.tolist() for p, c in cols.items()}
        for i in range(n):
            if probs[i]:
                continue
            if head:  # a nested spec (wing, limits, ...): its own cross-field checks, if any
                spec_cls = type(getattr(base, head))
                if not hasattr(spec_cls, "check"):  # body, scaling: bounds per field only
                    continue
                obj = replace(getattr(base, head), **{p.partition(".")[2]: v[i] for p, v in lists.items()})
                probs[i] += [f"{head}.{k}: {m}" if k else f"{head}: {m}" for k, m in obj.check()]
                if head == "wing" and base.wing_left is not None:  # the left wing takes the rest
                    v = apply_parameters(base, {p: vals[i] for p, vals in lists.items()})
                    probs[i] += [f"{k}: {m}" for k, m in v.check() if k.startswith("wing_left.")]
            else:  # top-level fields and the wing root: the vehicle's own checks
                v = apply_parameters(base, {p: vals[i] for p, vals in lists.items()})
                probs[i] += [f"{k}: {m}" for k, m in v.check()]
    # the check a vehicle file gets that needs the hover frequency: it lies inside the frequency
    # limits, which only explicit omega_min / omega_max (the base's or swept) can break
    lim = base.limits
    if {"limits.omega_min", "limits.omega_max"} & set(columns) or np.isfinite(
        [lim.omega_min, lim.omega_max]
    ).any():
        lists = {p: c.tolist() for p, c in columns.items()}
        for i in range(n):
            if not probs[i]:
                v = apply_parameters(base, {p: vals[i] for p, vals in lists.items()})
                probs[i] += [f"{k}: {m}" for k, m in vehicle_hover_problems(v)]
    return probs
