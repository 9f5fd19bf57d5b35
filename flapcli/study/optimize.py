"""Design optimisation over dotted vehicle parameters, with constraints and Pareto fronts.

A problem (:class:`OptimizeProblem`) names bounded variables (dotted paths into the vehicle,
as in sweeps; SI), one objective metric to minimise or maximise, and constraints
``min <= metric <= max`` on any other metric. :func:`optimize` solves it with scipy:

* ``slsqp``: a gradient method (sequential least squares) from several starts, the starts a
  Latin hypercube in the scaled box (deterministic from ``seed``). Gradients are central
  differences (one-sided at the bounds) evaluated as one batch of designs per point, so a
  batched evaluator costs one call per iterate. The right method where every metric involved
  is a smooth closed form of the variables (:data:`SMOOTH_METRICS`).
* ``differential_evolution``: scipy's global method with the constraints as nonlinear
  constraints, seeded, the population evaluated as one batch per generation, then polished
  by the gradient method above (kept only when it stays feasible and improves). For
  non-smooth metrics: integer ranks, singular values and condition numbers (kinks where
  singular values cross), attainable wrenches (a minimum over inputs), flight metrics.
* ``auto`` picks ``slsqp`` when every metric of the objective and constraints is smooth,
  else ``differential_evolution`` (:func:`choose_method`).

Internally every variable is scaled to [0, 1] by its bounds, the objective by the median
magnitude over the start designs, and each constraint by the magnitude of its bound (or of
its typical value when the bound is 0), so tolerances are relative:

* a design is feasible when no scaled constraint is violated by more than
  :data:`FEASIBILITY_TOL`;
* a constraint is *active* when its scaled slack is at most :data:`ACTIVE_TOL`, a bound is
  active when the scaled variable lies within :data:`ACTIVE_TOL` of 0 or 1.

Designs the evaluator rejects (invalid vehicles, failed evaluations, non-finite metrics) count
as violating every constraint by one scaled unit, with the worst objective seen; keep the
bounds inside the admissible region for the gradient method.

When no start reaches a feasible design, the sum of the squared scaled violations (smooth,
which suits the gradient method; :data:`RESTORATION_MEASURE`) is minimised from the design
with the smallest such sum seen; if that reaches feasibility the optimisation restarts from
it, else the result has status ``infeasible`` and holds the design with the smallest sum of
squared scaled violations (not, in general, the one with the smallest plain sum).

A variable along whose whole range (the others held at the reported design) neither the
scaled objective nor any active scaled constraint changes by more than :data:`NO_EFFECT_TOL`
has no effect: its value is arbitrary, and the result lists it in ``no_effect``.

Pareto fronts (:class:`Pareto`) use the epsilon-constraint method: optimise the first
objective with the second bounded by a sweep of levels between its two anchor values.

The evaluator is any callable mapping a list of parameter dicts (dotted path -> SI value) to
a list of metric dicts (one per design, same order; a ``status`` other than ``ok`` marks a
rejected design). The default, :class:`SweepEvaluator`, evaluates the sweep's closed-form
batch metrics plus :data:`flapcli.power.POWER_METRICS`. No I/O, no plotting.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from ..spec import choice, custom, integer, nested, quantity, spec_list, text
from ..vehicle import Vehicle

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

#: Metrics that are smooth (analytic) functions of every sweepable parameter: closed forms
#: in the planform, mass, gravity, density, hinge angle and root position.
SMOOTH_METRICS = frozenset(
    {
        "omega0_rad_s",
        "hover_frequency_hz",
        "IA_m4",
        "kL",
        "kD",
        "xcp_m",
        "ycp_m",
        "area_m2",
        "dMy_deta_persistent",
        "dFx_domega",
        "dMz_domega",
        "dMx_ddelta",
        "hover_power_W",
        "profile_power_W",
        "induced_power_W",
        "power_loading_N_per_W",
        "specific_power_W_per_kg",
        "reynolds_number",
    }
)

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


def choose_method(problem: OptimizeProblem, smooth_metrics=SMOOTH_METRICS) -> str:
    """The method :func:`optimize` uses: the problem's, or for ``auto`` ``slsqp`` when every
    metric it reads is in ``smooth_metrics``, else ``differential_evolution``."""
    if problem.method != "auto":
        return problem.method
    return "slsqp" if all(m in smooth_metrics for m in problem.metrics) else "differential_evolution"


# --------------------------------------------------------------------------- evaluator
@dataclass(frozen=True)
class SweepEvaluator:
    """Evaluate designs as a sweep does (closed-form batch metrics), plus the power metrics.

    Parameters
    ----------
    base : Vehicle
        The vehicle the dotted paths modify.
    metrics : tuple of str
        The sweep's metric groups (``derivatives``, ``rank``, ``fly``).
    mission : object, optional
        A :class:`flapcli.config.Mission` when ``metrics`` holds ``fly``.

    Calling it with a list of parameter dicts returns one row per design: the parameters,
    ``status`` (``ok`` | ``invalid`` | ``failed``), ``reason`` and the metrics.
    """

    base: Vehicle
    metrics: tuple[str, ...] = ("derivatives", "rank", "power")
    mission: object | None = None

    @property
    def smooth_metrics(self) -> frozenset:
        return SMOOTH_METRICS

    def __call__(self, designs: list[dict[str, float]]) -> list[dict[str, Any]]:
        from types import SimpleNamespace

        from .parameters import sweepable_parameters
        from .sweep import evaluate_batch

        kinds = sweepable_parameters()
        for d in designs[:1]:
            unknown = [p for p in d if p not in kinds]
            if unknown:
                raise ValueError(f"not a vehicle parameter: {', '.join(unknown)}")
        spec = SimpleNamespace(mission=self.mission)
        return evaluate_batch(self.base, list(enumerate(designs)), self.metrics, spec)


# --------------------------------------------------------------------------- files
def _problem_default(name: str):
    return OptimizeProblem.__dataclass_fields__[name].default


_ONE = "a quantity of the variable's kind"


@dataclass(frozen=True)
class VariableRange:
    """How one variable is written in an optimisation file: its bounds, quantities of the
    dotted path's kind (``wing.length: {low: 10 mm, high: 20 mm}``)."""

    low: float = custom(doc="lower bound", example=_ONE)
    high: float = custom(doc="upper bound (above low)", example=_ONE)


@dataclass(frozen=True)
class OptimizeSpec:
    """An optimisation file: the base vehicle and the problem over its dotted parameters
    (SI). :attr:`problem` is what :func:`optimize` solves."""

    name: str = text(doc="label used in reports and in optimum.yaml (default: the file name)")
    base: Vehicle = custom(
        doc="the vehicle the variables modify: a vehicle file (relative to this file) or inline",
        key="vehicle",
        example="path or mapping",
    )
    variables: tuple[Variable, ...] = custom(
        doc="dotted paths into the vehicle (as in sweeps), each with low and high in the path's unit",
        example="mapping: path -> {low, high}",
    )
    objective: Objective | None = custom(
        None,
        doc="the metric to optimise; required unless pareto is given (then its first objective)",
        example="{minimize: METRIC} or {maximize: METRIC}",
    )
    constraints: tuple[Constraint, ...] = spec_list(
        Constraint, doc="min and/or max on metrics (one entry per metric)"
    )
    method: Literal["auto", "slsqp", "differential_evolution"] = choice(
        _problem_default("method"),
        doc="auto: slsqp when every metric involved is a smooth closed form, else differential_evolution",
    )
    seed: int = integer(
        _problem_default("seed"),
        doc="seeds the multi-start designs and the global method",
        ge=0,
        le=2**32 - 1,
    )
    starts: int = integer(
        _problem_default("starts"),
        doc="starts of the gradient method; 0: max(4, 2 x variables)",
        ge=0,
        le=1000,
    )
    max_iterations: int = integer(
        _problem_default("max_iterations"),
        doc="iterations per gradient start, generations of the global method",
        ge=1,
        le=100_000,
    )
    pareto: Pareto | None = nested(
        Pareto, doc="trace the trade-off front between two objectives (epsilon constraint)", optional=True
    )
    mission: object | None = custom(
        None,
        doc="a mission flown with every design, for the fly_* metrics (a file, or inline)",
        key="fly",
        example="path or mapping",
    )
    description: str = text("", doc="free text, kept in the manifest")

    @property
    def metric_groups(self) -> tuple[str, ...]:
        """The sweep metrics evaluated per design: every closed-form one of the registry, and
        ``fly`` when a mission is given."""
        return closed_form_metrics() + (("fly",) if self.mission is not None else ())

    @property
    def problem(self) -> OptimizeProblem:
        return OptimizeProblem(
            variables=self.variables,
            objective=self.objective,
            constraints=self.constraints,
            method=self.method,
            seed=self.seed,
            name=self.name,
            starts=self.starts,
            max_iterations=self.max_iterations,
            pareto=self.pareto,
        )

    def evaluator(self) -> SweepEvaluator:
        return SweepEvaluator(self.base, self.metric_groups, self.mission)

    def check(self) -> list[tuple[str, str]]:
        out = []
        if self.objective is None and self.pareto is None:
            out.append(("objective", "missing required key (or give a pareto front)"))
        if (
            self.objective is not None
            and self.pareto is not None
            and self.objective != self.pareto.objectives[0]
        ):
            out.append(
                (
                    "objective",
                    "with pareto, the objective is the front's first objective; leave objective out",
                )
            )
        seen = set()
        for i, c in enumerate(self.constraints):
            if c.metric in seen:
                out.append(
                    (
                        f"constraints[{i}].metric",
                        f"{c.metric} is constrained twice; give min and max in one entry",
                    )
                )
            seen.add(c.metric)
        return out


def closed_form_metrics() -> tuple[str, ...]:
    """The registered sweep metrics that are evaluated as one batch (no flight)."""
    from .metrics import METRICS

    return tuple(name for name, m in METRICS.items() if not m.per_design)


#: Metric columns of a design's row that are not numbers (bookkeeping and names).
_NON_NUMERIC = frozenset(
    {"design_index", "design_id", "status", "reason", "traceback", "fly_status", "fly_reason"}
)


def metric_names(groups: Sequence[str] = ("derivatives", "rank", "power")) -> tuple[str, ...]:
    """The numeric metric columns the sweep metrics ``groups`` give a design (what an
    objective or a constraint may name). The names do not depend on the design: the closed
    forms are probed on the paper vehicle; ``fly`` gives its fixed columns."""
    return _metric_names(tuple(groups))


@functools.cache
def _metric_names(groups: tuple[str, ...]) -> tuple[str, ...]:
    from ..vehicle import paper_vehicle
    from .metrics import METRICS
    from .sweep import evaluate_batch

    closed = tuple(g for g in groups if not METRICS[g].per_design)
    row = evaluate_batch(paper_vehicle(), [(0, {})], closed)[0] if closed else {}
    names = [
        k
        for k, v in row.items()
        if k not in _NON_NUMERIC and isinstance(v, (int, float, np.number)) and not isinstance(v, bool)
    ]
    for g in groups:
        names += [c for c in METRICS[g].fixed_columns if c not in _NON_NUMERIC and c not in names]
    return tuple(names)


# --------------------------------------------------------------------------- result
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

    def to_dict(self) -> dict:
        """The summary contract: ``status``, ``objective`` {metric, value}, ``variables``
        (path -> SI value), ``constraints`` (metric -> {value, min, max, active}),
        ``active_bounds`` (path -> low | high), ``evaluations``, ``no_effect`` (paths whose
        value is arbitrary), and for an infeasible result ``minimised`` (what the reported
        design minimises, :data:`RESTORATION_MEASURE`)."""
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
        return d

    def to_summary(self) -> dict:
        """:meth:`to_dict` plus the details a report keeps (name, method, message, sense,
        tolerances, the full metric row, starts, Pareto front)."""
        d = self.to_dict()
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
        return d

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


# --------------------------------------------------------------------------- engine
def _as_float(v) -> float:
    try:
        f = float(v)
    except (TypeError, ValueError):
        return math.nan
    return f


def _evaluate_chunk(evaluate: Evaluate, designs: list[dict]) -> list[dict]:
    """One evaluator call where a Dask worker runs it."""
    return list(evaluate(designs))


class _Engine:
    """Scaled views of the problem over a cached, recorded evaluator."""

    def __init__(
        self, problem: OptimizeProblem, evaluate: Evaluate, workers: int = 1, dask_address: str | None = None
    ):
        self.p = problem
        self.evaluate = evaluate
        self.workers = int(workers)
        self.dask_address = dask_address
        self._client = None
        self._remote = None
        self.lo, self.hi = problem.lower, problem.upper
        self.D = len(problem.variables)
        self.cache: dict[tuple, dict] = {}
        self.history: list[dict] = []
        self.convergence: list[dict] = []
        self.phase = "start"
        self.f_scale = 1.0
        self.objective = problem.objective
        self.set_constraints(problem.constraints)
        self._pool = None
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
        if self.dask_address is not None:
            parts = self._dask_map(chunks)
        elif self.workers <= 1 or (len(designs) < 2 * self.workers and not self._flies()):
            parts = [self.evaluate(c) for c in chunks]
        else:
            from ..procs import safe_path_children
            from .sweep import local_pool

            with safe_path_children():  # workers start (at submit) without the working folder
                if self._pool is None:
                    self._pool = local_pool(self.workers, self._flies())
                parts = list(self._pool.map(self.evaluate, chunks))
        out = []
        for part in parts:
            out.extend(part)
        return out

    def _dask_map(self, chunks: list[list[dict]]) -> list:
        """The chunks on the Dask scheduler at ``dask_address`` (the evaluator sent once)."""
        from .sweep import connect_dask

        if self._client is None:
            self._client = connect_dask(self.dask_address)
            self._remote = self._client.scatter(self.evaluate, broadcast=True)
        futs = [self._client.submit(_evaluate_chunk, self._remote, c, pure=False) for c in chunks]
        return self._client.gather(futs)

    def close(self, abort: bool = False):
        if self._pool is not None:
            if abort:
                from .sweep import stop_pool

                stop_pool(self._pool)
            else:
                self._pool.shutdown()
            self._pool = None
        if self._client is not None:
            self._client.close()
            self._client = None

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


# --------------------------------------------------------------------------- solvers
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
    from .parameters import PARAMETER_KINDS, apply_parameters

    if not all(p in PARAMETER_KINDS for p in x):
        return None
    return apply_parameters(base, x)


def _strip(outcomes):
    return tuple({k: v for k, v in o.items() if k != "u"} for o in outcomes)


def _check_optimize_arguments(problem, base_vehicle, evaluate, workers, landscape_points, progress) -> None:
    """The arguments of :func:`optimize`: TypeError or ValueError naming the wrong one; with the
    default evaluator every metric the problem reads must be one it computes."""
    from .. import checks

    if not isinstance(problem, (OptimizeProblem, OptimizeSpec)):
        raise TypeError(
            "problem: expected an OptimizeProblem or an OptimizeSpec (flapcli.load_optimize(path)), "
            f"got {type(problem).__name__}"
        )
    checks.optional_spec(base_vehicle, Vehicle, "base_vehicle")
    if isinstance(problem, OptimizeSpec):
        checks.spec_argument(problem.base, Vehicle, "problem.base")
    if evaluate is not None and not callable(evaluate):
        raise TypeError(f"evaluate: expected a function of a list of designs, got {type(evaluate).__name__}")
    checks.integer(workers, "workers", ge=1, le=1024)
    if landscape_points is not None:
        checks.integer(landscape_points, "landscape_points", ge=0, le=1001)
    checks.callable_or_none(progress, "progress")
    prob = problem.problem if isinstance(problem, OptimizeSpec) else problem
    groups = None
    if isinstance(evaluate, SweepEvaluator):
        groups = evaluate.metrics
    elif evaluate is None:
        groups = problem.metric_groups if isinstance(problem, OptimizeSpec) else SweepEvaluator.metrics
    if groups is not None:
        known = metric_names(groups)
        unknown = [m for m in prob.metrics if m not in known]
        if unknown:
            raise ValueError(
                f"problem: unknown metric {unknown[0]!r}; the evaluator computes "
                f"{', '.join(known[:4])}, ... (flapcli.study.optimize.metric_names() lists them)"
            )


def optimize(
    problem: OptimizeProblem | OptimizeSpec,
    base_vehicle: Vehicle | None = None,
    evaluate: Evaluate | None = None,
    workers: int = 1,
    smooth_metrics=None,
    landscape_points: int | None = None,
    progress: Callable[[int], None] | None = None,
    dask_address: str | None = None,
) -> OptimizeResult:
    """Solve an optimisation problem (see the module docstring).

    Parameters
    ----------
    problem : OptimizeProblem or OptimizeSpec
        The problem; an :class:`OptimizeSpec` (:func:`flapcli.config.load_optimize`) brings
        its own base vehicle and evaluator (its mission, if any).
    base_vehicle : Vehicle, optional
        The vehicle the variables modify; required with the default evaluator.
    evaluate : callable, optional
        Batch evaluator: list of {path: SI value} -> list of metric dicts. Default
        ``SweepEvaluator(base_vehicle)``.
    workers : int
        Processes over which each batch is split (1: this process). Worth it only for costly
        evaluators (flights); closed forms evaluate thousands of designs per second here.
    smooth_metrics : collection of str, optional
        Metrics the ``auto`` method may treat as smooth; default the evaluator's
        ``smooth_metrics`` attribute, else :data:`SMOOTH_METRICS`.
    landscape_points : int, optional
        Grid points per axis of the result's :class:`Landscape` (0: none). Default 41, or 0
        when a flight metric is involved.
    progress : callable, optional
        Called with the number of designs evaluated so far after every new batch.
    dask_address : str, optional
        A Dask scheduler (``tcp://host:8786``) whose workers evaluate the batches instead
        (``workers`` then only splits closed-form batches). A flown design is one task wherever
        it runs, so the result does not depend on ``workers`` or the cluster.

    Returns
    -------
    OptimizeResult
        With ``pareto`` filled when the problem asks for a front (the main design is then the
        first objective's optimum).
    """
    _check_optimize_arguments(problem, base_vehicle, evaluate, workers, landscape_points, progress)
    if isinstance(problem, OptimizeSpec):
        base_vehicle = problem.base if base_vehicle is None else base_vehicle
        evaluate = problem.evaluator() if evaluate is None else evaluate
        problem = problem.problem
    if evaluate is None:
        if base_vehicle is None:
            raise ValueError("optimize needs a base vehicle or an evaluator")
        evaluate = SweepEvaluator(base_vehicle)
    if smooth_metrics is None:
        smooth_metrics = getattr(evaluate, "smooth_metrics", SMOOTH_METRICS)
    method = choose_method(problem, smooth_metrics)
    if landscape_points is None:
        landscape_points = 0 if any(m.startswith("fly_") for m in problem.metrics) else 41
    engine = _Engine(problem, evaluate, workers, dask_address)
    engine.progress = progress
    finished = False
    try:
        starts = _lhs(engine.D, problem.n_starts, problem.seed)
        engine.calibrate(starts)
        if problem.pareto is not None:
            result = _pareto(engine, problem, method, base_vehicle, landscape_points)
        else:
            outcomes, u, status, message = _solve(
                engine, method, problem.seed, problem.max_iterations, problem.n_starts
            )
            result = _result(
                engine, problem, method, outcomes, u, status, message, base_vehicle, landscape_points
            )
        finished = True
        return result
    finally:
        engine.close(abort=not finished)  # interrupted or failing: do not wait for running flights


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


# --------------------------------------------------------------------------- pareto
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
