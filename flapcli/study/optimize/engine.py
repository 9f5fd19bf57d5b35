"""The optimiser's engine: the problem scaled to [0, 1], over a cached, recorded evaluator
that runs its batches in this process, a local pool or on Dask."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from ..executors import executor, shared
from .problem import FD_STEP, FEASIBILITY_TOL, Constraint, Evaluate, OptimizeProblem


def _as_float(v) -> float:
    try:
        f = float(v)
    except (TypeError, ValueError):
        return math.nan
    return f


def _evaluate_chunk(evaluate: Evaluate, designs: list[dict]) -> list[dict]:
    """One evaluator call where a worker runs it (``evaluate`` sent to each worker once)."""
    return list(shared(evaluate)(designs))


class _Engine:
    """Scaled views of the problem over a cached, recorded evaluator."""

    def __init__(
        self, problem: OptimizeProblem, evaluate: Evaluate, workers: int = 1, dask_address: str | None = None
    ):
        self.p = problem
        self.evaluate = evaluate
        self.workers = int(workers)
        self.dask_address = dask_address
        self._executor = None  # the workers', started at the first batch that needs them
        self._remote = None  # the evaluator as the workers' tasks see it
        self.lo, self.hi = problem.lower, problem.upper
        self.D = len(problem.variables)
        self.cache: dict[tuple, dict] = {}
        self.history: list[dict] = []
        self.convergence: list[dict] = []
        self.phase = "start"
        self.f_scale = 1.0
        self.objective = problem.objective
        self.set_constraints(problem.constraints)
        self.worst_f = 1.0
        self.progress: Callable[[int], None] | None = None
        self.evaluated = 0  # designs evaluated, the landscape's included (for progress reports)

    # ---- constraints as scaled inequality components g >= 0
    def set_constraints(self, constraints: Sequence[Constraint], scales: dict | None = None):
        self.constraints = tuple(constraints)
        comps = []
        for c in self.constraints:
            for side, bound in (("min", c.min), ("max", c.max)):
                if bound is not None:
                    comps.append((c.metric, side, float(bound)))
        self.components = comps
        self.c_scales = np.array(
            [(scales or {}).get((m, s), abs(b) if b != 0 else 1.0) for m, s, b in comps], dtype=float
        )

    def to_si(self, u) -> dict[str, float]:
        x = self.lo + (self.hi - self.lo) * np.clip(np.asarray(u, dtype=float), 0.0, 1.0)
        return {p: float(v) for p, v in zip(self.p.paths, x, strict=True)}

    # ---- evaluation
    def _flies(self) -> bool:
        return "fly" in tuple(getattr(self.evaluate, "metrics", ()))

    def _chunks(self, designs: list[dict]) -> list[list[dict]]:
        """The batch as the evaluator's calls. A flown design is one call wherever it runs (a
        flight costs far more than a task), so the rows are the same on any number of workers
        or a Dask cluster; closed forms are split in ``workers`` parts as ever."""
        if self._flies():
            return [[d] for d in designs]
        if self.workers <= 1 and self.dask_address is None:
            return [designs]
        n = math.ceil(len(designs) / max(1, self.workers))
        return [designs[i : i + n] for i in range(0, len(designs), n)]

    def _call(self, designs: list[dict]) -> list[dict]:
        chunks = self._chunks(designs)
        if self.dask_address is None and (
            self.workers <= 1 or (len(designs) < 2 * self.workers and not self._flies())
        ):
            parts = [self.evaluate(c) for c in chunks]
        else:
            if self._executor is None:
                self._executor = executor(self.workers, self.dask_address, flies=self._flies())
                self._remote = self._executor.share(self.evaluate)
            parts = self._executor.map(_evaluate_chunk, [(self._remote, c) for c in chunks])
        out = []
        for part in parts:
            out.extend(part)
        return out

    def close(self, abort: bool = False):
        """Close the workers: wait for them, or (``abort``: interrupted or failing) terminate
        them without waiting for running flights."""
        if self._executor is not None:
            self._executor.close(abort=abort)
            self._executor = None

    def rows(self, U: np.ndarray, purpose: str = "point") -> list[dict]:
        """Metric rows of scaled designs U (S, D), evaluating the new ones in one batch."""
        U = np.atleast_2d(np.asarray(U, dtype=float))
        keys = [tuple(np.clip(u, 0.0, 1.0).tolist()) for u in U]
        new = list(dict.fromkeys(k for k in keys if k not in self.cache))
        if new:
            designs = [self.to_si(k) for k in new]
            try:
                out = self._call(designs)
                if len(out) != len(designs):
                    raise RuntimeError(f"the evaluator returned {len(out)} rows for {len(designs)} designs")
            except Exception as exc:  # noqa: BLE001 - a failing batch marks its designs failed
                out = [{"status": "failed", "reason": f"{type(exc).__name__}: {exc}"} for _ in designs]
            for k, d, row in zip(new, designs, out, strict=True):
                row = dict(row)
                row.setdefault("status", "ok")
                self.cache[k] = row
                self._record(k, d, row, purpose)
            self.evaluated += len(new)
            if self.progress is not None:
                self.progress(self.evaluated)
        return [self.cache[k] for k in keys]

    def _valid(self, row: dict) -> bool:
        if row.get("status", "ok") != "ok":
            return False
        return all(math.isfinite(_as_float(row.get(m))) for m in self.p.metrics)

    def _record(self, key, design, row, purpose):
        ok = self._valid(row)
        status = str(row.get("status", "ok"))
        entry = {"evaluation": len(self.history), "phase": self.phase, "purpose": purpose, **design}
        entry["status"] = status if status != "ok" or ok else "failed"
        entry["reason"] = (
            str(row.get("reason", "")) if status != "ok" else ("" if ok else "non-finite metric")
        )
        for m in self.p.metrics:
            entry[m] = _as_float(row.get(m))
        entry["max_violation"] = float(np.max(self.violations_of(row), initial=0.0)) if ok else math.inf
        entry["feasible"] = bool(ok and entry["max_violation"] <= FEASIBILITY_TOL)
        self.history.append(entry)

    # ---- scaled functions
    def f_of(self, row: dict) -> float:
        if not self._valid(row):
            return self.worst_f
        return self.objective.sign * _as_float(row[self.objective.metric]) / self.f_scale

    def g_of(self, row: dict) -> np.ndarray:
        """Scaled slacks (>= 0 feasible) of every constraint component."""
        if not self._valid(row):
            return -np.ones(len(self.components))
        out = np.empty(len(self.components))
        for i, (m, side, b) in enumerate(self.components):
            v = _as_float(row[m])
            out[i] = (v - b if side == "min" else b - v) / self.c_scales[i]
        return out

    def violations_of(self, row: dict) -> np.ndarray:
        return np.maximum(0.0, -self.g_of(row))

    def fg(self, u) -> tuple[float, np.ndarray]:
        row = self.rows(np.asarray(u)[None, :])[0]
        return self.f_of(row), self.g_of(row)

    def fd(self, u) -> tuple[np.ndarray, np.ndarray]:
        """Gradient of f (D,) and Jacobian of g (M, D), central differences (one-sided within
        FD_STEP of a bound), all points as one batch."""
        u = np.clip(np.asarray(u, dtype=float), 0.0, 1.0)
        h = FD_STEP
        pts, plan = [u], []
        for i in range(self.D):
            up, dn = u.copy(), u.copy()
            a = min(h, 1.0 - u[i])
            b = min(h, u[i])
            if a < 0.5 * h:  # at the upper bound: backward difference
                a, b = 0.0, h
            elif b < 0.5 * h:  # at the lower bound: forward
                a, b = h, 0.0
            up[i] += a
            dn[i] -= b
            plan.append((len(pts), len(pts) + 1, a + b))
            pts += [up, dn]
        rows = self.rows(np.array(pts), purpose="gradient")
        f = np.array([self.f_of(r) for r in rows])
        g = np.array([self.g_of(r) for r in rows]).reshape(len(rows), -1)
        df = np.empty(self.D)
        dg = np.empty((g.shape[1], self.D))
        for i, (jp, jm, step) in enumerate(plan):
            df[i] = (f[jp] - f[jm]) / step
            dg[:, i] = (g[jp] - g[jm]) / step
        return df, dg

    def calibrate(self, U: np.ndarray) -> None:
        """Objective scale (median |objective| over U) and scales of constraints bounded at 0."""
        rows = self.rows(U, purpose="start")
        vals = np.array([_as_float(r.get(self.objective.metric)) for r in rows if self._valid(r)])
        vals = np.abs(vals[np.isfinite(vals)])
        vals = vals[vals > 0]
        self.f_scale = float(np.median(vals)) if vals.size else 1.0
        for i, (m, _s, b) in enumerate(self.components):
            if b == 0:
                cv = np.array([abs(_as_float(r.get(m))) for r in rows if self._valid(r)])
                cv = cv[np.isfinite(cv) & (cv > 0)]
                self.c_scales[i] = float(np.median(cv)) if cv.size else 1.0
        fs = [self.f_of(r) for r in rows if self._valid(r)]
        self.worst_f = (max(fs) + abs(max(fs)) + 1.0) if fs else 1.0

    def state(self, u) -> dict:
        row = self.rows(np.asarray(u)[None, :])[0]
        f = self.f_of(row)
        viol = self.violations_of(row)
        return {
            "u": np.clip(np.asarray(u, dtype=float), 0, 1),
            "row": row,
            "f": f,
            "valid": self._valid(row),
            "max_violation": float(np.max(viol, initial=0.0)) if self._valid(row) else math.inf,
            "squared_violation": float(np.sum(viol**2)) if self._valid(row) else math.inf,
        }

    def log_iteration(self, start, iteration, u):
        s = self.state(u)
        self.convergence.append(
            {
                "phase": self.phase,
                "start": start,
                "iteration": iteration,
                "objective": _as_float(s["row"].get(self.objective.metric)),
                "max_violation": s["max_violation"],
                **self.to_si(u),
            }
        )
