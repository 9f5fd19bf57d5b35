""":func:`optimize`: check the arguments, pick the method, solve (or trace the front) on an
engine, and close its workers however the run ends."""

from __future__ import annotations

from collections.abc import Callable

from ...vehicle import Vehicle
from .assemble import _result
from .engine import _Engine
from .pareto import _pareto
from .problem import Evaluate, OptimizeProblem, choose_method
from .result import OptimizeResult
from .solvers import _lhs, _solve
from .spec import OptimizeSpec, SweepEvaluator, metric_names


def _check_optimize_arguments(problem, base_vehicle, evaluate, workers, landscape_points, progress) -> None:
    """The arguments of :func:`optimize`: TypeError or ValueError naming the wrong one; with the
    default evaluator every metric the problem reads must be one it computes."""
    from ... import checks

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
        ``smooth_metrics`` attribute, else the columns the metric registry declares smooth.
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
        smooth_metrics = getattr(evaluate, "smooth_metrics", None)  # None: the metric registry's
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
