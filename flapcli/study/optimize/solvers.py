"""The solvers on an engine: multi-start SLSQP, differential evolution with its polish, the
restoration of feasibility, and the choice among the starts' outcomes."""

from __future__ import annotations

import math

import numpy as np

from .engine import _as_float, _Engine
from .problem import FEASIBILITY_TOL, OBJECTIVE_TIE_TOL, RESTORATION_MEASURE


def _slsqp(engine: _Engine, u0, start_label, max_iterations: int):
    from scipy.optimize import minimize

    it = [0]

    def cb(xk):
        it[0] += 1
        engine.log_iteration(start_label, it[0], xk)

    cons = []
    if engine.components:
        cons = [
            {
                "type": "ineq",
                "fun": lambda u: engine.fg(u)[1],
                "jac": lambda u: engine.fd(u)[1],
            }
        ]
    engine.log_iteration(start_label, 0, u0)
    res = minimize(
        lambda u: engine.fg(u)[0],
        np.asarray(u0, dtype=float),
        jac=lambda u: engine.fd(u)[0],
        method="SLSQP",
        bounds=[(0.0, 1.0)] * engine.D,
        constraints=cons,
        callback=cb,
        options={"maxiter": max_iterations, "ftol": 1e-15},
    )
    return res


def _outcome(engine, res, s: dict, start: str, method: str) -> dict:
    """The record of one start (or global run): scipy's result ``res`` and the engine's state
    ``s`` at its design."""
    return {
        "phase": engine.phase,
        "start": start,
        "method": method,
        "success": bool(res.success),
        "message": str(res.message),
        "iterations": int(getattr(res, "nit", 0)),
        "objective": _as_float(s["row"].get(engine.objective.metric)),
        "max_violation": s["max_violation"],
        "feasible": s["max_violation"] <= FEASIBILITY_TOL,
        "u": s["u"],
        **engine.to_si(s["u"]),
    }


def _run_starts(engine: _Engine, starts: np.ndarray, max_iterations: int, label: str):
    outcomes = []
    for k, u0 in enumerate(starts):
        res = _slsqp(engine, u0, f"{label}{k + 1}", max_iterations)
        s = engine.state(res.x)
        outcomes.append(_outcome(engine, res, s, f"{label}{k + 1}", "slsqp"))
    return outcomes


def _differential_evolution(engine: _Engine, seed: int, max_iterations: int, polish: bool = True):
    from scipy.optimize import NonlinearConstraint, differential_evolution

    gen = [0]

    def f_vec(U):
        U = np.asarray(U, dtype=float)
        if U.ndim == 1:
            return engine.f_of(engine.rows(U[None, :], purpose="global")[0])
        rows = engine.rows(U.T, purpose="global")
        return np.array([engine.f_of(r) for r in rows])

    def g_vec(U):
        U = np.asarray(U, dtype=float)
        if U.ndim == 1:
            return engine.g_of(engine.rows(U[None, :], purpose="global")[0])
        rows = engine.rows(U.T, purpose="global")
        return np.array([engine.g_of(r) for r in rows]).T

    def cb(xk, convergence=None):  # the signature every scipy since 1.10 accepts
        gen[0] += 1
        engine.log_iteration("de", gen[0], xk)

    kwargs = {}
    if engine.components:
        kwargs["constraints"] = NonlinearConstraint(g_vec, 0.0, np.inf)
    res = differential_evolution(
        f_vec,
        bounds=[(0.0, 1.0)] * engine.D,
        seed=seed,
        maxiter=max_iterations,
        popsize=15,
        tol=1e-8,
        atol=1e-10,
        init="latinhypercube",
        polish=False,
        vectorized=True,
        updating="deferred",
        callback=cb,
        **kwargs,
    )
    s = engine.state(res.x)
    outcomes = [_outcome(engine, res, s, "de", "differential_evolution")]
    if polish:
        pol = _run_starts(engine, s["u"][None, :], max_iterations, "polish")[0]
        better = pol["feasible"] and (not outcomes[0]["feasible"] or engine.state(pol["u"])["f"] <= s["f"])
        pol["success"] = bool(pol["success"] and better)
        pol["accepted"] = bool(better)
        outcomes.append(pol)
    return outcomes


def _restore_feasibility(engine: _Engine, max_iterations: int):
    """Minimise the sum of squared scaled violations (:data:`RESTORATION_MEASURE`) from the
    design seen with the smallest such sum; the better of the two by that same sum."""
    from scipy.optimize import minimize

    best = None
    for key, row in engine.cache.items():
        if not engine._valid(row):
            continue
        tv = float(np.sum(engine.violations_of(row) ** 2))
        if best is None or tv < best[0]:
            best = (tv, np.array(key))
    if best is None:
        return None

    def v2(u):
        g = engine.fg(u)[1]
        return float(np.sum(np.minimum(g, 0.0) ** 2))

    def v2_grad(u):
        g = engine.fg(u)[1]
        dg = engine.fd(u)[1]
        return 2.0 * (np.minimum(g, 0.0) @ dg)

    res = minimize(
        v2,
        best[1],
        jac=v2_grad,
        method="L-BFGS-B",
        bounds=[(0.0, 1.0)] * engine.D,
        options={"maxiter": max_iterations, "ftol": 1e-15, "gtol": 1e-12},
    )
    cands = [best[1], res.x]
    return min(cands, key=lambda u: engine.state(u)["squared_violation"])


def _lhs(D: int, n: int, seed: int) -> np.ndarray:
    from scipy.stats import qmc

    return qmc.LatinHypercube(d=D, seed=np.random.default_rng(seed)).random(n)


def _first_best(engine: _Engine, outcomes: list) -> dict:
    """The first outcome (in start order) whose scaled objective is within
    :data:`OBJECTIVE_TIE_TOL` of the best: starts that reached the same optimum differ only in
    the last bits of their sums, which the machine and the library versions decide, so the
    reported start (and its design, equal to the others' within the tolerance) must not."""
    f = [engine.state(o["u"])["f"] for o in outcomes]
    f_best = min(f)
    return next(o for o, fk in zip(outcomes, f, strict=True) if fk <= f_best + OBJECTIVE_TIE_TOL)


def _label_optima(engine: _Engine, outcomes: list) -> None:
    """Number the distinct optima the feasible outcomes reached, 1 the best: outcomes whose
    scaled objectives lie within :data:`OBJECTIVE_TIE_TOL` of each other share a number
    (``optimum``); an infeasible one gets none."""
    feas = [o for o in outcomes if o["feasible"] and math.isfinite(o["objective"])]
    fs = sorted((engine.state(o["u"])["f"], k) for k, o in enumerate(feas))
    group, last = 0, -math.inf
    for f, k in fs:
        if f > last + OBJECTIVE_TIE_TOL:
            group, last = group + 1, f
        feas[k]["optimum"] = group


def _solve(engine: _Engine, method: str, seed: int, max_iterations: int, n_starts: int, extra_starts=()):
    """One optimisation on the engine's current objective and constraints: the outcomes of
    every start and the chosen design (u, status, message)."""
    outcomes, u, status, message = _solve_once(engine, method, seed, max_iterations, n_starts, extra_starts)
    _label_optima(engine, outcomes)
    return outcomes, u, status, message


def _solve_once(engine: _Engine, method: str, seed: int, max_iterations: int, n_starts: int, extra_starts=()):
    starts = _lhs(engine.D, n_starts, seed)
    if len(extra_starts):
        starts = np.vstack([np.atleast_2d(extra_starts), starts])
    if method == "slsqp":
        outcomes = _run_starts(engine, starts, max_iterations, "start ")
    else:
        outcomes = _differential_evolution(engine, seed, max_iterations)
    feasible = [o for o in outcomes if o["feasible"] and math.isfinite(o["objective"])]
    if not feasible:
        engine.phase, phase = "restoration", engine.phase
        u = _restore_feasibility(engine, max_iterations)
        engine.phase = phase
        if u is not None and engine.state(u)["max_violation"] <= FEASIBILITY_TOL:
            more = _run_starts(engine, u[None, :], max_iterations, "restored ")
            outcomes += more
            feasible = [o for o in more if o["feasible"]]
        if not feasible:
            if u is None:
                return outcomes, None, "failed", "no design could be evaluated"
            return (
                outcomes,
                u,
                "infeasible",
                "no design satisfies the constraints; reporting the least-violating design "
                f"(minimised: {RESTORATION_MEASURE})",
            )

    conv = [o for o in feasible if o["success"]]
    if conv:
        best = _first_best(engine, conv)
        return outcomes, best["u"], "optimal", f"{best['start']}: {best['message']}"
    best = _first_best(engine, feasible)
    return (
        outcomes,
        best["u"],
        "not_converged",
        f"feasible, but no start met the convergence test ({best['start']}: {best['message']})",
    )
