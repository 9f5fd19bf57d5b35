"""What :func:`~flapcli.study.optimize.optimize` returns: the result, its constraint states,
landscape and Pareto front."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ...result import jsonable, short_repr
from ...vehicle import Vehicle
from .problem import ACTIVE_TOL, FD_STEP, FEASIBILITY_TOL, RESTORATION_MEASURE, Objective, OptimizeProblem


@dataclass(frozen=True)
class ConstraintState:
    """A constraint at a design: its value, bounds, whether it is active or violated."""

    metric: str
    value: float
    min: float | None
    max: float | None
    active: bool
    violation: float  # scaled, >= 0

    def to_dict(self) -> dict:
        return {"value": self.value, "min": self.min, "max": self.max, "active": self.active}


@dataclass(frozen=True)
class Landscape:
    """The objective (and constraints) over the two most influential variables, the others
    held at the optimum: what a contour figure of the optimum draws.

    Attributes
    ----------
    x_path, y_path : str
        Variables along the axes (``y_path`` None for a one-variable problem).
    x, y : ndarray
        Grid values (SI); ``y`` empty for one variable.
    objective : ndarray (ny, nx) or (nx,)
        Objective metric values (metric units; nan where a design is rejected).
    constraints : dict
        metric -> array of its values on the grid.
    feasible : ndarray of bool
    influence : dict
        path -> range of the objective along that variable through the optimum (metric units).
    evaluations : int
        Designs evaluated for the landscape (not counted in the optimisation's).
    """

    x_path: str
    y_path: str | None
    x: np.ndarray
    y: np.ndarray
    objective: np.ndarray
    constraints: dict
    feasible: np.ndarray
    influence: dict
    evaluations: int


@dataclass(frozen=True)
class ParetoResult:
    """The trade-off front: one row per epsilon level (``to_pandas``)."""

    objectives: tuple[Objective, Objective]
    points: tuple[dict, ...]

    def to_pandas(self):
        """Columns: point, epsilon, status, <objective 1>, <objective 2>, variables (SI), every
        constraint's value and ``<metric>_active`` (it binds at that point), message,
        dominated (True when another feasible point is at least as good in both)."""
        import pandas as pd

        return pd.DataFrame(list(self.points))


@dataclass(frozen=True)
class OptimizeResult:
    """Outcome of :func:`optimize`.

    Attributes
    ----------
    problem : OptimizeProblem
    status : str
        ``optimal`` (a converged feasible design), ``not_converged`` (feasible, but no start
        met the convergence test within ``max_iterations``), ``infeasible`` (the
        least-violating design is reported), ``failed`` (no design could be evaluated).
    message : str
    method : str
        The method used (``slsqp`` | ``differential_evolution``).
    x : dict
        Dotted path -> SI value of the reported design.
    metrics : dict
        The evaluator's full row at that design.
    objective_value : float
        Objective metric at the design (metric units).
    constraints : tuple of ConstraintState
    active_bounds : dict
        Path -> ``low`` | ``high`` for the variables sitting on a bound.
    evaluations : int
        Designs evaluated by the optimisation (finite-difference points included; the
        landscape's are not).
    history : tuple of dict
        Every evaluation, in order (see :meth:`history_to_pandas`).
    convergence : tuple of dict
        Per iteration (gradient starts) or generation (global method): phase, start,
        iteration, objective, max_violation, the variables.
    starts : tuple of dict
        Outcome of every start (and of the global run, polish, restoration).
    vehicle : Vehicle or None
        The base vehicle with the reported design applied (when a base was given).
    landscape : Landscape or None
    pareto : ParetoResult or None
    no_effect : tuple of str
        Variables without effect on the objective and the active constraints (see
        :data:`NO_EFFECT_TOL`): their values are arbitrary.
    check_evaluations : int
        Designs evaluated by that check (not counted in ``evaluations``).
    """

    problem: OptimizeProblem
    status: str
    message: str
    method: str
    x: dict
    metrics: dict
    objective_value: float
    constraints: tuple
    active_bounds: dict
    evaluations: int
    history: tuple = field(repr=False)
    convergence: tuple = field(repr=False)
    starts: tuple = field(repr=False)
    vehicle: Vehicle | None = field(default=None, repr=False)
    landscape: Landscape | None = field(default=None, repr=False)
    pareto: ParetoResult | None = field(default=None, repr=False)
    no_effect: tuple = ()
    check_evaluations: int = 0

    @property
    def feasible(self) -> bool:
        return self.status in ("optimal", "not_converged")

    @property
    def active_constraints(self) -> tuple[str, ...]:
        return tuple(c.metric for c in self.constraints if c.active)

    def to_dict(self, full: bool = False) -> dict:
        """The summary contract (what ``flapcli optimize --json`` prints, beside the name,
        method and message): ``status``, ``objective`` {metric, value}, ``variables``
        (path -> SI value), ``constraints`` (metric -> {value, min, max, active}),
        ``active_bounds`` (path -> low | high), ``evaluations``, ``no_effect`` (paths whose
        value is arbitrary), and for an infeasible result ``minimised`` (what the reported
        design minimises, :data:`RESTORATION_MEASURE`). An undefined value is None.

        ``full``: ``summary.json``, the contract plus the details a report keeps (name,
        method, message, sense, tolerances, the full metric row, starts, Pareto front)."""
        d = {
            "status": self.status,
            "objective": {"metric": self.problem.objective.metric, "value": self.objective_value},
            "variables": dict(self.x),
            "constraints": {c.metric: c.to_dict() for c in self.constraints},
            "active_bounds": dict(self.active_bounds),
            "evaluations": self.evaluations,
            "no_effect": list(self.no_effect),
        }
        if self.status == "infeasible":
            d["minimised"] = RESTORATION_MEASURE
        if not full:
            return jsonable(d)
        d.update(
            name=self.problem.name,
            method=self.method,
            message=self.message,
            sense=self.problem.objective.sense,
            seed=self.problem.seed,
            bounds={v.path: [v.low, v.high] for v in self.problem.variables},
            tolerances={"feasibility": FEASIBILITY_TOL, "active": ACTIVE_TOL, "fd_step": FD_STEP},
            metrics={k: v for k, v in self.metrics.items() if isinstance(v, (int, float, str))},
            starts=list(self.starts),
            iterations=len(self.convergence),
        )
        if self.landscape is not None:
            d["influence"] = dict(self.landscape.influence)
        if self.pareto is not None:
            d["pareto"] = list(self.pareto.points)
        return jsonable(d)

    def summary(self) -> str:
        """A few lines: the status, the objective at the reported design, the design (SI),
        what binds (bounds and constraints) and the evaluations it took."""
        obj = self.problem.objective
        what = f"{obj.sense}d to" if self.feasible else "at the least-violating design:"
        lines = [
            f"{self.status} ({self.method}): {obj.metric} {what} {self.objective_value:.6g} "
            f"in {self.evaluations} evaluations"
        ]
        if self.x:
            lines.append("design: " + ", ".join(f"{p} = {v:.6g}" for p, v in self.x.items()))
        binds = [f"{p} at its {side} bound" for p, side in self.active_bounds.items()]
        binds += [f"{c} active" for c in self.active_constraints]
        if binds:
            lines.append("binding: " + ", ".join(binds))
        if self.no_effect:
            lines.append("no effect (value arbitrary): " + ", ".join(self.no_effect))
        if self.message and not self.feasible:
            lines.append(self.message)
        return "\n".join(lines)

    def __repr__(self) -> str:
        return short_repr(
            self,
            status=self.status,
            objective=self.problem.objective.metric,
            value=self.objective_value,
            method=self.method,
            evaluations=self.evaluations,
        )

    def to_pandas(self):
        """One row per objective, variable and constraint: kind, name, value, min, max,
        active (for a variable: its bounds, and active = low | high | '')."""
        import pandas as pd

        rows = [
            {
                "kind": "objective",
                "name": self.problem.objective.metric,
                "value": self.objective_value,
                "min": None,
                "max": None,
                "active": self.problem.objective.sense,
            }
        ]
        for v in self.problem.variables:
            rows.append(
                {
                    "kind": "variable",
                    "name": v.path,
                    "value": self.x.get(v.path, math.nan),
                    "min": v.low,
                    "max": v.high,
                    "active": self.active_bounds.get(v.path, ""),
                }
            )
        for c in self.constraints:
            rows.append(
                {
                    "kind": "constraint",
                    "name": c.metric,
                    "value": c.value,
                    "min": c.min,
                    "max": c.max,
                    "active": c.active,
                }
            )
        return pd.DataFrame(rows)

    def history_to_pandas(self):
        """Every evaluation: evaluation, phase, purpose, the variables (SI), status, the
        problem's metrics, max_violation (scaled) and feasible."""
        import pandas as pd

        return pd.DataFrame(list(self.history))

    def convergence_to_pandas(self):
        import pandas as pd

        return pd.DataFrame(list(self.convergence))
