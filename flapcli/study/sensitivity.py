"""Variance-based (Sobol') sensitivity indices of design metrics to the swept parameters.

Sampling is SALib's (Saltelli's scheme on a scrambled Sobol' sequence); the estimators are
Saltelli's (2010) for the first-order index S1 and Jansen's for the total index ST, as in
SALib (:func:`replicate_variances`).
Parameters are the sweep's :class:`flapcli.study.specs.ParameterSpec`: uniform on
``low/high``, normal with ``mean/std``, or equally likely ``values``. The unit hypercube is
sampled and each column is mapped through the parameter's own inverse distribution
(:meth:`ParameterSpec.from_unit`, the same mapping as the sweep's LHS and random designs);
Sobol' indices are defined by the input distributions, so this is exact.

Confidence intervals: independent randomised replicates
----------------------------------------------------------
A bootstrap that resamples the rows of one scrambled Sobol' design treats them as independent
draws, which they are not (the points are balanced against each other, which is why the
estimates converge faster than 1 / sqrt(N)): its intervals came out 20-60 times too wide. So
the ``samples: N`` base samples are split into ``R`` = :func:`sobol_replicates` independent
replicates of ``N / R`` each, every one a Saltelli design on its own independent scramble of
the Sobol' sequence (randomised quasi-Monte Carlo). Each replicate r gives unbiased partial
variances V_r (first-order or total, per parameter) and the output variance W_r; the index is
the ratio of their sums, and its interval is Student's t with R - 1 degrees of freedom on the
jackknife over replicates (leave one replicate out, :func:`ratio_interval`):

    index = sum_r V_r / sum_r W_r,   half-width = t_{R-1, (1 + level) / 2} * se_jackknife.

The replicates are independent by construction, so the interval is valid for the design; the
test suite checks its calibration (coverage of exact indices over 20 seeds, and the width
against the spread between seeds). With R = 8 the t quantile is 2.36 (1.96 for a normal). The ratio of sums is
less biased than the mean of the replicates' ratios when the replicates are small.

Cost. Only S1 and ST are computed (no second-order terms), so ``samples: N`` costs
``N * (D + 2)`` evaluations for D parameters (:func:`sobol_evaluations`). N must be a power
of two (each replicate's Sobol' points are balanced only then): the sweep file's reader rounds
another count up with a warning. The half-widths shrink at least like 1 / sqrt(N).

Result table: one row per (metric, parameter) with columns exactly :data:`SOBOL_COLUMNS`.
Metrics that do not vary over the sample (within a relative :data:`CONSTANT_RTOL`, e.g. a
rank that is 6 for every design) have no variance to apportion: their indices are reported as
0 with half-width 0, and they are listed in :attr:`SobolResult.constant_metrics`. Metrics with
a non-finite value for some design (an invalid or failed design, an infinite condition
number) cannot be analysed: their rows are NaN and they are listed in
:attr:`SobolResult.undefined_metrics`.

No I/O, no plotting.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..result import jsonable, short_repr

if TYPE_CHECKING:  # annotations only (designs imports this module for Saltelli's design)
    from .specs import ParameterSpec

#: The key design metrics: shown first (when present and not constant) by the bar chart and
#: :meth:`SobolResult.summary`.
BAR_METRICS = (
    "hover_power_W",
    "hover_frequency_hz",
    "power_loading_N_per_W",
    "reynolds_number",
    "dMy_deta_persistent",
    "attainable_My_Nm",
    "condition_number_scaled_bias",
    "fly_max_position_error_m",
)
SOBOL_COLUMNS = ("metric", "parameter", "S1", "S1_conf", "ST", "ST_conf")
#: A metric whose range over the sample is at most this times its largest magnitude is constant.
CONSTANT_RTOL = 1e-12
#: Columns of a sweep's results that are bookkeeping, not metrics.
NON_METRIC_COLUMNS = frozenset({"design_index", "design_id", "status", "reason", "traceback"})


def sobol_evaluations(samples: int, n_parameters: int) -> int:
    """Evaluations that ``samples`` base samples cost for ``n_parameters`` parameters:
    ``samples * (n_parameters + 2)`` (first-order and total indices, no second order)."""
    return int(samples) * (int(n_parameters) + 2)


#: Independent replicates a Sobol' study is split into (fewer for very small samples).
SOBOL_REPLICATES = 8


def sobol_replicates(samples: int) -> int:
    """Independent scrambled replicates ``R`` of a study of ``samples`` base samples:
    :data:`SOBOL_REPLICATES`, or ``samples // 2`` when smaller (each replicate needs two base
    samples at least); 1 (no interval) for a single sample."""
    return max(1, min(SOBOL_REPLICATES, int(samples) // 2))


def is_power_of_two(n: int) -> bool:
    return n >= 1 and (n & (n - 1)) == 0


def next_power_of_two(n: int) -> int:
    """The least power of two at or above ``n`` (>= 1)."""
    return 1 << max(0, int(n) - 1).bit_length()


def _salib_problem(n: int) -> dict:
    return {"num_vars": n, "names": [f"p{i}" for i in range(n)], "bounds": [[0.0, 1.0]] * n}


def _replicate_seed(seed: int, r: int) -> int:
    """The scramble seed of replicate ``r``: independent streams from one study seed."""
    return int(np.random.SeedSequence([int(seed), int(r)]).generate_state(1)[0])


def sobol_unit_samples(n_parameters: int, samples: int, seed: int = 1) -> np.ndarray:
    """Saltelli's design in the unit hypercube, shape ``(samples * (D + 2), D)``, in the order
    :func:`sobol_indices` expects: :func:`sobol_replicates` blocks one after the other, each
    a design of ``samples / R`` base samples on its own scramble (deterministic from
    ``seed``)."""
    from SALib.sample import sobol as sobol_sample

    R = sobol_replicates(samples)
    sizes = [int(samples) // R + (1 if r < int(samples) % R else 0) for r in range(R)]
    blocks = []
    with warnings.catch_warnings():
        # the reader rounds a sweep file's count up to a power of two; the Python API may
        # pass any count (the balance is then weaker, the intervals stay valid)
        warnings.filterwarnings("ignore", message=".*power of 2.*")
        for r, n in enumerate(sizes):
            u = sobol_sample.sample(
                _salib_problem(n_parameters),
                n,
                calc_second_order=False,
                scramble=True,
                seed=_replicate_seed(seed, r),
            )
            blocks.append(np.asarray(u, dtype=float))
    return np.concatenate(blocks, axis=0)


def sobol_designs(parameters: Sequence[ParameterSpec], samples: int, seed: int = 1) -> list[dict]:
    """The designs (dotted path -> SI value) of a Sobol' study, in analysis order."""
    u = sobol_unit_samples(len(parameters), samples, seed)
    cols = [p.from_unit(u[:, j]) for j, p in enumerate(parameters)]
    paths = [p.path for p in parameters]
    return [{paths[j]: float(cols[j][i]) for j in range(len(paths))} for i in range(u.shape[0])]


def replicate_variances(y: np.ndarray, samples: int, n_parameters: int):
    """Partial variances of every replicate from the outputs ``y`` of a design in the order of
    :func:`sobol_unit_samples`: first-order ``V1`` (R, D), total ``VT`` (R, D) and the output
    variance ``V`` (R,) of the replicate's A and B rows.

    The numerators are Saltelli's (2010) ``mean(B (AB_j - A))`` and Jansen's
    ``mean((A - AB_j)^2) / 2``, as SALib's estimators (outputs centred on the study's mean,
    which changes no expectation and removes noise).
    """
    R = sobol_replicates(samples)
    D = int(n_parameters)
    step = D + 2
    sizes = [int(samples) // R + (1 if r < int(samples) % R else 0) for r in range(R)]
    y = np.asarray(y, dtype=float)
    bounds = np.cumsum([0] + [n * step for n in sizes])
    centre = y.mean()
    v1, vt, v = np.zeros((R, D)), np.zeros((R, D)), np.zeros(R)
    for r in range(R):
        block = y[bounds[r] : bounds[r + 1]] - centre
        A, B = block[0::step], block[step - 1 :: step]
        v[r] = np.r_[A, B].var()
        for j in range(D):
            AB = block[j + 1 :: step]
            v1[r, j] = np.mean(B * (AB - A))
            vt[r, j] = 0.5 * np.mean((A - AB) ** 2)
    return v1, vt, v


def ratio_interval(num: np.ndarray, den: np.ndarray, conf_level: float = 0.95):
    """Index and Student-t half-width of ``sum_r num_r / sum_r den_r`` over R independent
    replicates (first axis), by the jackknife over replicates (leave one replicate out),
    which carries the correlation between a replicate's numerator and its variance. The
    half-width is NaN with a single replicate."""
    from scipy.stats import t

    num = np.asarray(num, dtype=float)
    den = np.asarray(den, dtype=float).reshape((-1,) + (1,) * (num.ndim - 1))
    R = num.shape[0]
    est = num.sum(axis=0) / den.sum(axis=0)
    if R < 2:
        return est, np.full(est.shape, math.nan)
    loo = (num.sum(axis=0) - num) / (den.sum(axis=0) - den)
    se = np.sqrt((R - 1) / R * np.sum((loo - loo.mean(axis=0)) ** 2, axis=0))
    return est, float(t.ppf(0.5 + conf_level / 2, R - 1)) * se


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
        Seed of the sample (each replicate's scramble derives from it).
    rows : tuple of dict
        One per (metric, parameter), keys :data:`SOBOL_COLUMNS`.
    constant_metrics : tuple of str
        Metrics with no variance over the sample (indices reported as 0).
    undefined_metrics : tuple of str
        Metrics with non-finite values for some design (indices NaN).
    conf_level : float
    replicates : int
        Independent scrambled replicates the intervals come from (:func:`sobol_replicates`).
    """

    parameters: tuple[str, ...]
    samples: int
    seed: int
    rows: tuple[dict, ...]
    constant_metrics: tuple[str, ...] = ()
    undefined_metrics: tuple[str, ...] = ()
    conf_level: float = 0.95
    replicates: int = 0

    @property
    def evaluations(self) -> int:
        return sobol_evaluations(self.samples, len(self.parameters))

    @property
    def metrics(self) -> tuple[str, ...]:
        return tuple(dict.fromkeys(r["metric"] for r in self.rows))

    @property
    def analysed(self) -> tuple[str, ...]:
        """The metrics with indices (neither constant nor undefined over the sample)."""
        skip = set(self.constant_metrics) | set(self.undefined_metrics)
        return tuple(m for m in self.metrics if m not in skip)

    def to_dict(self) -> dict:
        """What a sobol sweep's ``summary.json`` says under ``sensitivity`` (less the files
        written): sample size, evaluations, parameters, the constant and undefined metrics,
        the replicates, how the intervals were made and each metric's total indices."""
        return jsonable(
            {
                "samples": self.samples,
                "evaluations": self.evaluations,
                "parameters": list(self.parameters),
                "constant_metrics": list(self.constant_metrics),
                "undefined_metrics": list(self.undefined_metrics),
                "replicates": self.replicates,
                "intervals": f"{self.conf_level:.0%} Student t (jackknife) over {self.replicates} "
                "independent scrambled Sobol' replicates",
                "total_indices": {
                    m: {p: self.index(m, p)["ST"] for p in self.parameters} for m in self.analysed
                },
            }
        )

    def summary(self) -> str:
        """One line per metric: the parameters by total index, largest first."""
        lines = [
            f"Sobol' indices of {len(self.metrics)} metrics over {len(self.parameters)} parameters "
            f"({self.samples} base samples, {self.evaluations} evaluations)"
        ]
        shown = [m for m in BAR_METRICS if m in self.analysed][:4] or list(self.analysed[:4])
        for m in shown:
            st = sorted(((self.index(m, p)["ST"], p) for p in self.parameters), key=lambda x: -x[0])
            lines.append(f"  {m}: total " + ", ".join(f"{p} {v:.2f}" for v, p in st))
        if len(self.analysed) > len(shown):
            lines.append(f"  and {len(self.analysed) - len(shown)} more metrics (to_pandas() has them all)")
        if self.constant_metrics:
            lines.append(f"  {len(self.constant_metrics)} constant over the sample")
        if self.undefined_metrics:
            lines.append(f"  {len(self.undefined_metrics)} undefined (not finite) for some design")
        return "\n".join(lines)

    def __repr__(self) -> str:
        return short_repr(
            self,
            parameters=len(self.parameters),
            metrics=len(self.metrics),
            samples=self.samples,
            replicates=self.replicates,
        )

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
) -> SobolResult:
    """Sobol' indices of every numeric metric in ``results``, with Student-t intervals over
    independent scrambled replicates (see the module docstring).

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
        The seed the designs were generated with (recorded).
    conf_level : float
        Confidence level of the half-widths (0.95: 95 %).
    """
    from collections.abc import Mapping

    from .. import checks

    if isinstance(parameters, str) or not all(isinstance(p, str) for p in parameters):
        raise TypeError(f"parameters: expected a sequence of dotted paths, got {parameters!r:.60}")
    if len(parameters) < 1:
        raise ValueError("parameters: at least one dotted path")
    if not (isinstance(results, Mapping) or hasattr(results, "columns")):
        raise TypeError(
            f"results: expected a DataFrame or a mapping of columns, got {type(results).__name__}"
        )
    checks.integer(samples, "samples", ge=1)
    checks.integer(seed, "seed", ge=0)
    checks.real(conf_level, "conf_level", gt=0, lt=1)
    D = len(parameters)
    n_rows = sobol_evaluations(samples, D)
    cols = _metric_columns(results, parameters)
    rows, constant, undefined = [], [], []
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
            v1, vt, v = replicate_variances(y, samples, D)
            s1, s1c = ratio_interval(v1, v, conf_level)
            st, stc = ratio_interval(vt, v, conf_level)
            vals = [(float(s1[j]), float(s1c[j]), float(st[j]), float(stc[j])) for j in range(D)]
        for p, (s1v, s1cv, stv, stcv) in zip(parameters, vals, strict=True):
            rows.append(
                {"metric": metric, "parameter": p, "S1": s1v, "S1_conf": s1cv, "ST": stv, "ST_conf": stcv}
            )
    return SobolResult(
        parameters=tuple(parameters),
        samples=int(samples),
        seed=int(seed),
        rows=tuple(rows),
        constant_metrics=tuple(constant),
        undefined_metrics=tuple(undefined),
        conf_level=conf_level,
        replicates=sobol_replicates(samples),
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
