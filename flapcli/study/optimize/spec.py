"""An optimisation file (:class:`OptimizeSpec`) and the default evaluator
(:class:`SweepEvaluator`, the sweep's batch metrics): what an objective or a constraint may name."""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from ...spec import choice, custom, integer, nested, spec_list, text
from ...vehicle import Vehicle
from .problem import Constraint, Objective, OptimizeProblem, Pareto, Variable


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
        """The metric columns the registry declares smooth."""
        from ..metrics import smooth_columns

        return smooth_columns()

    def __call__(self, designs: list[dict[str, float]]) -> list[dict[str, Any]]:
        from types import SimpleNamespace

        from ..parameters import sweepable_parameters
        from ..sweep import evaluate_batch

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
    from ..metrics import METRICS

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
    from ...vehicle import paper_vehicle
    from ..metrics import METRICS
    from ..sweep import evaluate_batch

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
