"""The reported design, checked and assembled into an :class:`OptimizeResult`: its constraint
states, active bounds, variables without effect, and the landscape through it."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ...vehicle import Vehicle
from .engine import _as_float, _Engine
from .problem import _NO_EFFECT_POINTS, ACTIVE_TOL, FEASIBILITY_TOL, NO_EFFECT_TOL
from .result import ConstraintState, Landscape, OptimizeResult


def _landscape(engine: _Engine, u_opt: np.ndarray, n: int) -> Landscape:
    """Objective over the two variables along which it varies most through the optimum."""
    count0 = len(engine.history)
    D = engine.D
    m = engine.objective.metric
    infl = {}
    line = np.linspace(0, 1, 11)
    for i, path in enumerate(engine.p.paths):
        U = np.repeat(u_opt[None, :], line.size, axis=0)
        U[:, i] = line
        vals = np.array([_as_float(r.get(m)) for r in engine.rows(U, purpose="landscape")])
        vals = vals[np.isfinite(vals)]
        infl[path] = float(np.ptp(vals)) if vals.size else 0.0
    order = sorted(range(D), key=lambda i: -infl[engine.p.paths[i]])[: min(2, D)]
    order.sort()
    g = np.linspace(0, 1, n)
    if len(order) == 2:
        gx, gy = np.meshgrid(g, g)
        U = np.repeat(u_opt[None, :], gx.size, axis=0)
        U[:, order[0]] = gx.ravel()
        U[:, order[1]] = gy.ravel()
        shape = gx.shape
    else:
        U = np.repeat(u_opt[None, :], n, axis=0)
        U[:, order[0]] = g
        shape = (n,)
    rows = engine.rows(U, purpose="landscape")
    obj = np.array([_as_float(r.get(m)) if engine._valid(r) else math.nan for r in rows]).reshape(shape)
    cons = {
        c.metric: np.array(
            [_as_float(r.get(c.metric)) if engine._valid(r) else math.nan for r in rows]
        ).reshape(shape)
        for c in engine.constraints
    }
    feas = np.array(
        [
            engine._valid(r) and float(np.max(engine.violations_of(r), initial=0.0)) <= FEASIBILITY_TOL
            for r in rows
        ]
    ).reshape(shape)
    lo, hi = engine.lo, engine.hi
    xs = lo[order[0]] + (hi[order[0]] - lo[order[0]]) * g
    ys = lo[order[1]] + (hi[order[1]] - lo[order[1]]) * g if len(order) == 2 else np.array([])
    n_eval = len(engine.history) - count0
    # the landscape's designs are for the figure, not part of the optimisation's record
    del engine.history[count0:]
    return Landscape(
        x_path=engine.p.paths[order[0]],
        y_path=engine.p.paths[order[1]] if len(order) == 2 else None,
        x=xs,
        y=ys,
        objective=obj,
        constraints=cons,
        feasible=feas,
        influence=infl,
        evaluations=n_eval,
    )


def _constraint_states(engine: _Engine, row: dict, constraints) -> tuple[ConstraintState, ...]:
    g = engine.g_of(row)
    out = []
    for c in constraints:
        idx = [i for i, (m, _s, _b) in enumerate(engine.components) if m == c.metric]
        slack = g[idx]
        out.append(
            ConstraintState(
                metric=c.metric,
                value=_as_float(row.get(c.metric)),
                min=c.min,
                max=c.max,
                active=bool(np.any(np.abs(slack) <= ACTIVE_TOL)) and engine._valid(row),
                violation=float(np.max(np.maximum(0.0, -slack), initial=0.0)),
            )
        )
    return tuple(out)


def _no_effect(engine: _Engine, u: np.ndarray, active: Sequence[str]) -> tuple[tuple[str, ...], int]:
    """Variables along whose whole range (the others at ``u``) neither the scaled objective nor
    an active scaled constraint moves by more than :data:`NO_EFFECT_TOL`. A range, not the
    local gradient: at an interior optimum every gradient vanishes. Also the number of designs
    the check evaluated (not counted in the optimisation's)."""
    row0 = engine.rows(u[None, :])[0]
    if not engine._valid(row0):
        return (), 0
    idx = [i for i, (m, _s, _b) in enumerate(engine.components) if m in set(active)]
    f0, g0 = engine.f_of(row0), engine.g_of(row0)[idx]
    count0 = len(engine.history)
    U = []
    for i in range(engine.D):
        for t in _NO_EFFECT_POINTS:
            v = u.copy()
            v[i] = t
            U.append(v)
    rows = engine.rows(np.array(U), purpose="no-effect check")
    n_eval = len(engine.history) - count0
    del engine.history[count0:]  # a check of the result, not part of the optimisation's record
    k = len(_NO_EFFECT_POINTS)
    out = []
    for i, path in enumerate(engine.p.paths):
        part = rows[i * k : (i + 1) * k]
        if not all(engine._valid(r) for r in part):
            continue
        df = max(abs(engine.f_of(r) - f0) for r in part)
        dg = max((float(np.max(np.abs(engine.g_of(r)[idx] - g0), initial=0.0)) for r in part), default=0.0)
        if df <= NO_EFFECT_TOL and dg <= NO_EFFECT_TOL:
            out.append(path)
    return tuple(out), n_eval


def _active_bounds(engine: _Engine, u: np.ndarray) -> dict:
    out = {}
    for path, ui in zip(engine.p.paths, u, strict=True):
        if ui <= ACTIVE_TOL:
            out[path] = "low"
        elif ui >= 1.0 - ACTIVE_TOL:
            out[path] = "high"
    return out


def _vehicle_of(base: Vehicle | None, x: dict) -> Vehicle | None:
    if base is None:
        return None
    from ..parameters import PARAMETER_KINDS, apply_parameters

    if not all(p in PARAMETER_KINDS for p in x):
        return None
    return apply_parameters(base, x)


def _strip(outcomes):
    return tuple({k: v for k, v in o.items() if k != "u"} for o in outcomes)


def _result(engine, problem, method, outcomes, u, status, message, base, landscape_points, pareto=None):
    if u is None:
        return OptimizeResult(
            problem=problem,
            status="failed",
            message=message,
            method=method,
            x={},
            metrics={},
            objective_value=math.nan,
            constraints=(),
            active_bounds={},
            evaluations=len(engine.history),
            history=tuple(engine.history),
            convergence=tuple(engine.convergence),
            starts=_strip(outcomes),
            pareto=pareto,
        )
    u = np.clip(np.asarray(u, dtype=float), 0, 1)
    row = engine.rows(u[None, :])[0]
    x = engine.to_si(u)
    n_eval = len(engine.history)
    states = _constraint_states(engine, row, problem.constraints)
    no_effect, n_check = _no_effect(engine, u, [c.metric for c in states if c.active])
    land = None
    if landscape_points and engine._valid(row):
        land = _landscape(engine, u, landscape_points)
    return OptimizeResult(
        problem=problem,
        status=status,
        message=message,
        method=method,
        x=x,
        metrics=dict(row),
        objective_value=_as_float(row.get(problem.objective.metric)),
        constraints=states,
        active_bounds=_active_bounds(engine, u),
        evaluations=n_eval,
        history=tuple(engine.history),
        convergence=tuple(engine.convergence),
        starts=_strip(outcomes),
        vehicle=_vehicle_of(base, x),
        landscape=land,
        pareto=pareto,
        no_effect=no_effect,
        check_evaluations=n_check,
    )
