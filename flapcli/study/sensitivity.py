"""Variance-based (Sobol') sensitivity indices of design metrics to the swept parameters.

Sampling and analysis are SALib's (Saltelli's scheme on a scrambled Sobol' sequence, Jansen's
total-index estimator, bootstrap confidence intervals). Parameters are the sweep's
:class:`flapcli.study.sweep.ParameterSpec`: uniform on ``low/high``, normal with ``mean/std``, or
equally likely ``values``. SALib samples the unit hypercube and each column is mapped through
the parameter's own inverse distribution (:meth:`ParameterSpec.from_unit`, the same mapping as
the sweep's LHS and random designs); Sobol' indices are defined by the input distributions, so
this is exact.

Cost. Only first-order (S1) and total (ST) indices are computed (no second-order terms), so
``samples: N`` costs ``N * (D + 2)`` evaluations for D parameters (:func:`sobol_evaluations`);
second-order indices would cost ``N * (2 D + 2)``. N should be a power of two (the Sobol'
sequence's balance properties hold only then; SALib warns otherwise). The 95 % confidence
half-widths shrink like 1 / sqrt(N).

Result table: one row per (metric, parameter) with columns exactly :data:`SOBOL_COLUMNS`.
Metrics that do not vary over the sample (within a relative :data:`CONSTANT_RTOL`, e.g. a
rank that is 6 for every design) have no variance to apportion: their indices are reported as
0 with half-width 0, and they are listed in :attr:`SobolResult.constant_metrics` (SALib would
divide by a zero variance and return NaN). Metrics with a non-finite value for some design
(an invalid or failed design, an infinite condition number) cannot be analysed: their rows
are NaN and they are listed in :attr:`SobolResult.undefined_metrics`.

No I/O, no plotting.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from .sweep import ParameterSpec

SOBOL_COLUMNS = ("metric", "parameter", "S1", "S1_conf", "ST", "ST_conf")
#: A metric whose range over the sample is at most this times its largest magnitude is constant.
CONSTANT_RTOL = 1e-12
#: Columns of a sweep's results that are bookkeeping, not metrics.
NON_METRIC_COLUMNS = frozenset({"design_index", "design_id", "status", "reason", "traceback"})


def sobol_evaluations(samples: int, n_parameters: int) -> int:
    """Evaluations that ``samples`` base samples cost for ``n_parameters`` parameters:
    ``samples * (n_parameters + 2)`` (first-order and total indices, no second order)."""
    return int(samples) * (int(n_parameters) + 2)


def _salib_problem(n: int) -> dict:
    return {"num_vars": n, "names": [f"p{i}" for i in range(n)], "bounds": [[0.0, 1.0]] * n}


def sobol_unit_samples(n_parameters: int, samples: int, seed: int = 1) -> np.ndarray:
    """Saltelli's design in the unit hypercube, shape ``(samples * (D + 2), D)``, in the order
    :func:`sobol_indices` expects (deterministic from ``seed``)."""
    from SALib.sample import sobol as sobol_sample

    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*power of 2.*")  # documented; not an error
        u = sobol_sample.sample(
            _salib_problem(n_parameters), int(samples), calc_second_order=False, scramble=True, seed=seed
        )
    return np.asarray(u, dtype=float)


def sobol_designs(parameters: Sequence[ParameterSpec], samples: int, seed: int = 1) -> list[dict]:
    """The designs (dotted path -> SI value) of a Sobol' study, in analysis order."""
    u = sobol_unit_samples(len(parameters), samples, seed)
    cols = [p.from_unit(u[:, j]) for j, p in enumerate(parameters)]
    paths = [p.path for p in parameters]
    return [{paths[j]: float(cols[j][i]) for j in range(len(paths))} for i in range(u.shape[0])]


@dataclass(frozen=True)
class SobolResult:
    """First-order and total Sobol' indices with their 95 % confidence half-widths.

    Attributes
    ----------
    parameters : tuple of str
        Dotted paths, in sampling order.
    samples : int
        Base sample size N.
    seed : int
        Seed of the sample and of the bootstrap.
    rows : tuple of dict
        One per (metric, parameter), keys :data:`SOBOL_COLUMNS`.
    constant_metrics : tuple of str
        Metrics with no variance over the sample (indices reported as 0).
    undefined_metrics : tuple of str
        Metrics with non-finite values for some design (indices NaN).
    conf_level : float
    """

    parameters: tuple[str, ...]
    samples: int
    seed: int
    rows: tuple[dict, ...]
    constant_metrics: tuple[str, ...] = ()
    undefined_metrics: tuple[str, ...] = ()
    conf_level: float = 0.95

    @property
    def evaluations(self) -> int:
        return sobol_evaluations(self.samples, len(self.parameters))

    @property
    def metrics(self) -> tuple[str, ...]:
        return tuple(dict.fromkeys(r["metric"] for r in self.rows))

    def to_pandas(self):
        """The tidy table, columns exactly :data:`SOBOL_COLUMNS`."""
        import pandas as pd

        return pd.DataFrame(list(self.rows), columns=list(SOBOL_COLUMNS))

    def index(self, metric: str, parameter: str) -> dict:
        """The row of one (metric, parameter)."""
        for r in self.rows:
            if r["metric"] == metric and r["parameter"] == parameter:
                return r
        raise KeyError((metric, parameter))


def _metric_columns(results, parameters: Sequence[str]) -> dict[str, np.ndarray]:
    """Numeric metric columns of a DataFrame or a mapping (bools and strings are not metrics)."""
    skip = set(parameters) | NON_METRIC_COLUMNS
    out = {}
    if hasattr(results, "columns"):
        for c in results.columns:
            if c in skip:
                continue
            kind = results[c].dtype.kind
            if kind in "iuf":
                out[str(c)] = results[c].to_numpy(dtype=float)
            elif kind == "O":  # a numeric column with empty cells reads as object
                vals = np.array([_num(x) for x in results[c]])
                if np.any(np.isfinite(vals)) and not any(isinstance(x, str) and x != "" for x in results[c]):
                    out[str(c)] = vals
        return out
    for k, v in results.items():
        if k in skip:
            continue
        arr = np.asarray(v)
        if arr.dtype.kind in "iuf":
            out[str(k)] = arr.astype(float)
    return out


def _num(x) -> float:
    if isinstance(x, bool) or x is None or (isinstance(x, str) and x == ""):
        return math.nan
    try:
        return float(x)
    except (TypeError, ValueError):
        return math.nan


def sobol_indices(
    parameters: Sequence[str],
    results,
    samples: int,
    seed: int = 1,
    conf_level: float = 0.95,
    num_resamples: int = 200,
) -> SobolResult:
    """Sobol' indices of every numeric metric in ``results``.

    Parameters
    ----------
    parameters : sequence of str
        Dotted paths in sampling order (as given to :func:`sobol_designs`).
    results : DataFrame or mapping
        One row per design in the order of :func:`sobol_designs` (a sweep's results sorted by
        ``design_index``), or metric name -> array in that order. Every numeric column other
        than the parameters and the bookkeeping columns is a metric.
    samples : int
        The base sample size N used to generate the designs.
    seed : int
        Seeds the bootstrap of the confidence intervals.
    conf_level : float
        Confidence level of the half-widths (0.95: 95 %).
    num_resamples : int
        Bootstrap resamples.
    """
    from SALib.analyze import sobol as sobol_analyze

    D = len(parameters)
    n_rows = sobol_evaluations(samples, D)
    cols = _metric_columns(results, parameters)
    rows, constant, undefined = [], [], []
    problem = _salib_problem(D)
    for metric, y in cols.items():
        if y.shape[0] != n_rows:
            raise ValueError(
                f"{metric}: {y.shape[0]} values, but samples = {samples} with {D} parameters makes {n_rows}"
            )
        if not np.all(np.isfinite(y)):
            undefined.append(metric)
            vals = [(math.nan,) * 4] * D
        elif np.ptp(y) <= CONSTANT_RTOL * np.max(np.abs(y)):
            constant.append(metric)
            vals = [(0.0, 0.0, 0.0, 0.0)] * D
        else:
            with np.errstate(all="ignore"):
                si = sobol_analyze.analyze(
                    problem,
                    y,
                    calc_second_order=False,
                    num_resamples=num_resamples,
                    conf_level=conf_level,
                    print_to_console=False,
                    seed=seed,
                )
            vals = [
                (float(si["S1"][j]), float(si["S1_conf"][j]), float(si["ST"][j]), float(si["ST_conf"][j]))
                for j in range(D)
            ]
        for p, (s1, s1c, st, stc) in zip(parameters, vals, strict=True):
            rows.append(
                {"metric": metric, "parameter": p, "S1": s1, "S1_conf": s1c, "ST": st, "ST_conf": stc}
            )
    return SobolResult(
        parameters=tuple(parameters),
        samples=int(samples),
        seed=int(seed),
        rows=tuple(rows),
        constant_metrics=tuple(constant),
        undefined_metrics=tuple(undefined),
        conf_level=conf_level,
    )


def sobol_analysis(
    parameters: Sequence[ParameterSpec],
    evaluate: Callable[[list[dict]], list[Mapping]],
    samples: int,
    seed: int = 1,
    **kwargs,
) -> SobolResult:
    """Sample, evaluate (one batch: list of designs -> list of metric dicts) and analyse."""
    import pandas as pd

    designs = sobol_designs(parameters, samples, seed)
    out = evaluate(designs)
    df = pd.DataFrame([dict(r) for r in out])
    return sobol_indices([p.path for p in parameters], df, samples, seed, **kwargs)
