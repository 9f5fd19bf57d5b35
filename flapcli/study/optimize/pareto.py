"""Pareto fronts by the epsilon-constraint method: the two anchors, then the first objective
optimised with the second held at evenly spaced levels between them."""

from __future__ import annotations

import numpy as np

from .assemble import _constraint_states, _result
from .engine import _as_float, _Engine
from .problem import Constraint, Objective, OptimizeProblem
from .result import OptimizeResult, ParetoResult
from .solvers import _lhs, _solve


def _pareto(engine: _Engine, problem: OptimizeProblem, method: str, base, landscape_points) -> OptimizeResult:
    o1, o2 = problem.pareto.objectives
    base_cons = {c.metric: c for c in problem.constraints}
    scales = {(m, s): sc for (m, s, _b), sc in zip(engine.components, engine.c_scales, strict=True)}
    all_outcomes = []

    def solve(obj: Objective, extra: Constraint | None, phase: str, warm=()):
        engine.phase = phase
        engine.objective = obj
        cons = dict(base_cons)
        if extra is not None:
            old = cons.get(extra.metric)
            lo = [b for b in (extra.min, old.min if old else None) if b is not None]
            hi = [b for b in (extra.max, old.max if old else None) if b is not None]
            cons[extra.metric] = Constraint(extra.metric, max(lo) if lo else None, min(hi) if hi else None)
        engine.set_constraints(tuple(cons.values()), scales)
        # a common scale for the epsilon constraint: the second objective's typical size
        for i, (m, _s, _b) in enumerate(engine.components):
            if m == o2.metric:
                engine.c_scales[i] = f2_scale
        starts = _lhs(engine.D, problem.n_starts, problem.seed)
        engine.calibrate(starts)
        out = _solve(engine, method, problem.seed, problem.max_iterations, problem.n_starts, warm)
        all_outcomes.extend(out[0])
        return out

    engine.objective = o2
    engine.calibrate(_lhs(engine.D, problem.n_starts, problem.seed))
    f2_scale = engine.f_scale
    # anchors: each objective alone
    _o, u1, st1, msg1 = solve(o1, None, "anchor 1")
    _o, u2, st2, _m2 = solve(o2, None, "anchor 2")
    points = []
    main = (u1, st1, msg1)
    if u1 is not None and u2 is not None and st1 != "infeasible" and st2 != "infeasible":
        e_a = _as_float(engine.rows(np.asarray(u1)[None, :])[0].get(o2.metric))
        e_b = _as_float(engine.rows(np.asarray(u2)[None, :])[0].get(o2.metric))
        levels = np.linspace(e_b, e_a, problem.pareto.points)
        warm = np.atleast_2d(u2)
        for j, eps in enumerate(levels):
            if j == len(levels) - 1:
                u, st, msg = u1, st1, msg1
            else:
                # a hair of slack at the anchor of objective 2, where the level is attainable only
                # exactly
                e = eps + (abs(e_b) * 1e-9 if j == 0 else 0.0) * (1 if o2.sense == "minimize" else -1)
                extra = (
                    Constraint(o2.metric, max=e) if o2.sense == "minimize" else Constraint(o2.metric, min=e)
                )
                _o, u, st, msg = solve(o1, extra, f"pareto {j + 1}", warm)
            if u is not None:
                warm = np.atleast_2d(u)
            row = engine.rows(np.asarray(u)[None, :])[0] if u is not None else {}
            cons = {}  # every constraint of the problem: its value and whether its own bound binds
            engine.set_constraints(problem.constraints, scales)  # not the level's epsilon bound
            states = _constraint_states(engine, row, problem.constraints) if u is not None else ()
            for c in states:
                cons[c.metric] = c.value
                cons[f"{c.metric}_active"] = c.active
            points.append(
                {
                    "point": j + 1,
                    "epsilon": float(eps),
                    "status": st,
                    o1.metric: _as_float(row.get(o1.metric)),
                    o2.metric: _as_float(row.get(o2.metric)),
                    **(engine.to_si(u) if u is not None else {}),
                    **cons,
                    "message": msg,
                }
            )
    # dominated points (both objectives at least as good elsewhere, one strictly)
    ok = [p for p in points if p["status"] in ("optimal", "not_converged")]
    for p in points:
        a1, a2 = o1.sign * p[o1.metric], o2.sign * p[o2.metric]
        p["dominated"] = any(
            (o1.sign * q[o1.metric] <= a1 and o2.sign * q[o2.metric] <= a2)
            and (o1.sign * q[o1.metric] < a1 - 1e-9 * abs(a1) or o2.sign * q[o2.metric] < a2 - 1e-9 * abs(a2))
            for q in ok
            if q is not p
        )
    front = ParetoResult(objectives=(o1, o2), points=tuple(points))
    # the main design: the first objective's optimum under the problem's own constraints
    engine.phase = "anchor 1"
    engine.objective = o1
    engine.set_constraints(problem.constraints, scales)
    u1, st1, msg1 = main
    return _result(engine, problem, method, all_outcomes, u1, st1, msg1, base, landscape_points, front)
