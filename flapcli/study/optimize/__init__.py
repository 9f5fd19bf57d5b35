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

The package: :mod:`.problem` (the problem and the shared tolerances), :mod:`.spec` (the
optimisation file and the default evaluator), :mod:`.result`, :mod:`.engine` (scaling, cache,
workers), :mod:`.solvers`, :mod:`.assemble` (the reported design's checks and the result),
:mod:`.pareto` and :mod:`.run` (:func:`optimize`); every public name is importable from here.
"""

from .problem import (
    ACTIVE_TOL,
    FD_STEP,
    FEASIBILITY_TOL,
    METHODS,
    NO_EFFECT_TOL,
    OBJECTIVE_TIE_TOL,
    RESTORATION_MEASURE,
    SENSES,
    SMOOTH_METRICS,
    Constraint,
    Evaluate,
    Objective,
    OptimizeProblem,
    Pareto,
    Variable,
    choose_method,
)
from .result import ConstraintState, Landscape, OptimizeResult, ParetoResult
from .run import optimize
from .spec import OptimizeSpec, SweepEvaluator, VariableRange, closed_form_metrics, metric_names

__all__ = [
    "ACTIVE_TOL",
    "FD_STEP",
    "FEASIBILITY_TOL",
    "METHODS",
    "NO_EFFECT_TOL",
    "OBJECTIVE_TIE_TOL",
    "RESTORATION_MEASURE",
    "SENSES",
    "SMOOTH_METRICS",
    "Constraint",
    "ConstraintState",
    "Evaluate",
    "Landscape",
    "Objective",
    "OptimizeProblem",
    "OptimizeResult",
    "OptimizeSpec",
    "Pareto",
    "ParetoResult",
    "SweepEvaluator",
    "Variable",
    "VariableRange",
    "choose_method",
    "closed_form_metrics",
    "metric_names",
    "optimize",
]
