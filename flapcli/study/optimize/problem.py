"""An optimisation problem: variables, objective, constraints, Pareto front, and the
tolerances every part of the optimiser shares (see :mod:`flapcli.study.optimize`)."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ...spec import custom, integer, quantity, text
from ..metrics import smooth_columns

METHODS = ("auto", "slsqp", "differential_evolution")
SENSES = ("minimize", "maximize")
#: Largest scaled constraint violation of a feasible design.
FEASIBILITY_TOL = 1e-6
#: Largest scaled slack of an active constraint, and scaled distance of an active bound.
ACTIVE_TOL = 1e-6
#: Central-difference step in the scaled variables.
FD_STEP = 1e-6
#: Starts whose scaled objectives lie within this of the best reached the same optimum: the
#: first of them in start order is reported (SLSQP stops at ftol 1e-15 of the scaled
#: objective, so equal optima agree far closer; distinct local optima differ far more).
OBJECTIVE_TIE_TOL = 1e-9
#: What the restoration phase of an infeasible problem minimises (and the reported
#: least-violating design minimises).
RESTORATION_MEASURE = "sum of squared scaled violations"
#: A variable changes neither the objective (relative to its scale, the median magnitude over
#: the start designs) nor any active constraint (relative to its scale) by more than this
#: along its whole range: it has no effect (rounding in closed forms is ~1e-16).
NO_EFFECT_TOL = 1e-9
#: Points (scaled, the reported design's own value besides) of the no-effect check.
_NO_EFFECT_POINTS = (0.0, 1.0 / 3.0, 2.0 / 3.0, 1.0)

#: Metrics that are smooth (analytic) functions of every sweepable parameter, as the metric
#: registry declares them (:attr:`flapcli.study.metrics.Column.smooth`) when flapcli was imported;
#: :func:`choose_method` reads the registry itself.
SMOOTH_METRICS = smooth_columns()

Evaluate = Callable[[list[dict[str, float]]], list[dict[str, Any]]]


# --------------------------------------------------------------------------- problem
@dataclass(frozen=True)
class Variable:
    """A design variable: a dotted path into the vehicle and its bounds (SI)."""

    path: str
    low: float
    high: float

    def __post_init__(self):
        if not (math.isfinite(self.low) and math.isfinite(self.high) and self.low < self.high):
            raise ValueError(f"{self.path}: need finite low < high, got {self.low!r}, {self.high!r}")


@dataclass(frozen=True)
class Objective:
    """The metric to optimise and the sense (``minimize`` | ``maximize``)."""

    metric: str
    sense: str = "minimize"

    def __post_init__(self):
        if self.sense not in SENSES:
            raise ValueError(f"objective sense must be minimize or maximize, got {self.sense!r}")

    @property
    def sign(self) -> float:
        """+1 to minimise, -1 to maximise (the solver always minimises sign * metric)."""
        return 1.0 if self.sense == "minimize" else -1.0


@dataclass(frozen=True)
class Constraint:
    """``min <= metric <= max`` (metric units, SI); either bound may be None."""

    metric: str = text(doc="the metric bounded (a metric column, see below)")
    min: float | None = quantity(
        "number", None, doc="lower bound, a plain number in the metric's own unit (its name says which)"
    )
    max: float | None = quantity("number", None, doc="upper bound, a plain number in the metric's unit")

    def __post_init__(self):
        if self.min is None and self.max is None:
            raise ValueError(f"constraint on {self.metric}: give min and/or max")
        for b in (self.min, self.max):
            if b is not None and not math.isfinite(b):
                raise ValueError(f"constraint on {self.metric}: bounds must be finite")
        if self.min is not None and self.max is not None and not self.min <= self.max:
            raise ValueError(f"constraint on {self.metric}: min {self.min} > max {self.max}")


@dataclass(frozen=True)
class Pareto:
    """Two objectives traded off by the epsilon-constraint method, ``points`` designs on the
    front (both anchors included)."""

    objectives: tuple[Objective, Objective] = custom(
        doc="the two objectives: the first is optimised, the second held at evenly spaced levels",
        example="[{minimize: M1}, {maximize: M2}]",
    )
    points: int = integer(9, doc="designs on the front, both anchors included", ge=2, le=1000)

    def __post_init__(self):
        if len(self.objectives) != 2:
            raise ValueError("pareto: exactly two objectives")
        if self.objectives[0].metric == self.objectives[1].metric:
            raise ValueError("pareto: the two objectives must be different metrics")
        if self.points < 2:
            raise ValueError("pareto: at least 2 points")


@dataclass(frozen=True)
class OptimizeProblem:
    """An optimisation problem over vehicle parameters.

    Parameters
    ----------
    variables : tuple of Variable
        Dotted paths and bounds (SI); unique paths.
    objective : Objective or None
        Required unless ``pareto`` is given (then it defaults to the first Pareto objective).
    constraints : tuple of Constraint
        At most one per metric (combine min and max in it).
    method : str
        ``auto`` | ``slsqp`` | ``differential_evolution``.
    seed : int
        Seeds the multi-start designs and the global method.
    name : str
        Label for reports.
    starts : int
        Number of starts of the gradient method; 0 means ``max(4, 2 * len(variables))``.
    max_iterations : int
        Iterations per gradient start, generations of the global method.
    pareto : Pareto or None
        Trace a trade-off front instead of a single optimum.
    """

    variables: tuple[Variable, ...]
    objective: Objective | None = None
    constraints: tuple[Constraint, ...] = ()
    method: str = "auto"
    seed: int = 1
    name: str = "optimize"
    starts: int = 0
    max_iterations: int = 200
    pareto: Pareto | None = None

    def __post_init__(self):
        object.__setattr__(self, "variables", tuple(self.variables))
        object.__setattr__(self, "constraints", tuple(self.constraints))
        if not self.variables:
            raise ValueError("at least one variable")
        paths = [v.path for v in self.variables]
        if len(set(paths)) != len(paths):
            raise ValueError("variables: each dotted path once")
        metrics = [c.metric for c in self.constraints]
        if len(set(metrics)) != len(metrics):
            raise ValueError("constraints: one per metric (give min and max in the same one)")
        if self.method not in METHODS:
            raise ValueError(f"method must be one of {', '.join(METHODS)}; got {self.method!r}")
        if self.objective is None:
            if self.pareto is None:
                raise ValueError("an objective (or a pareto front) is required")
            object.__setattr__(self, "objective", self.pareto.objectives[0])
        if self.starts < 0 or self.max_iterations < 1:
            raise ValueError("starts >= 0 and max_iterations >= 1")

    @property
    def paths(self) -> tuple[str, ...]:
        return tuple(v.path for v in self.variables)

    @property
    def lower(self) -> np.ndarray:
        return np.array([v.low for v in self.variables])

    @property
    def upper(self) -> np.ndarray:
        return np.array([v.high for v in self.variables])

    @property
    def n_starts(self) -> int:
        return self.starts or max(4, 2 * len(self.variables))

    @property
    def metrics(self) -> tuple[str, ...]:
        """Every metric the problem reads (objective(s) first, then constraints)."""
        names = [self.objective.metric]
        if self.pareto is not None:
            names += [o.metric for o in self.pareto.objectives]
        names += [c.metric for c in self.constraints]
        return tuple(dict.fromkeys(names))


def choose_method(problem: OptimizeProblem, smooth_metrics=None) -> str:
    """The method :func:`optimize` uses: the problem's, or for ``auto`` ``slsqp`` when every
    metric it reads is in ``smooth_metrics`` (default: the columns the metric registry declares
    smooth), else ``differential_evolution``."""
    if problem.method != "auto":
        return problem.method
    if smooth_metrics is None:
        smooth_metrics = smooth_columns()
    return "slsqp" if all(m in smooth_metrics for m in problem.metrics) else "differential_evolution"
