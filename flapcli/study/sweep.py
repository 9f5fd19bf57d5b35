"""Running a design study: batched evaluation, executors, resume, and the summary tables.

The designs come from :mod:`flapcli.study.designs` (each with its stable ``design_id``, so a
resumed or re-run sweep recognises the designs it has done). Evaluation of the closed-form
metrics is vectorised over a batch of designs; the executors of :mod:`flapcli.study.executors`
run batches in this process, in local processes or on a Dask cluster, and every finished batch
is handed back at once, so nothing finished is lost when a sweep is interrupted.
"""

from __future__ import annotations

import gc
import itertools
import math
import os
import time
import traceback
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import Any

import numpy as np

from ..result import jsonable, short_repr
from ..vehicle import Vehicle
from .designs import design_id, generate_designs
from .executors import (  # noqa: F401 - connect_dask and dask_address_problem are read from here too
    DASK_CONNECT_TIMEOUT_S,
    DASK_SCHEMES,
    connect_dask,
    dask_address_problem,
    executor,
    shared,
)
from .parameters import MISSION_PARAMETERS, PARAMETER_KINDS, design_problems, vehicle_parameters
from .specs import SweepSpec


# --------------------------------------------------------------------------- evaluation
def evaluate_columns(
    base: Vehicle, batch: list[tuple[int, dict]], metrics: tuple, spec=None, controller=None
) -> dict[str, list]:
    """Evaluate designs with the metrics of :data:`flapcli.study.metrics.METRICS`: the results table
    of the batch as columns (one entry per design, in order). Every design gets a ``status``
    (``ok``, ``invalid`` or ``failed``) and a ``reason``; ``spec`` (the sweep spec) carries what
    the metrics need beyond the vehicle (the mission of ``fly``); ``controller`` is the nominal
    controller every design flies (``fly_design: nominal``; :func:`nominal_controller`); ``base``
    and ``controller`` may stand for the ones this worker process was given when it started
    (:func:`flapcli.study.executors.shared`)."""
    from ..schemes import vehicle_values
    from .metrics import METRICS, BatchContext

    base, controller = shared(base), shared(controller)  # sent to a local worker once

    n = len(batch)
    paths = list(dict.fromkeys(p for _, d in batch for p in d))  # a sweep's designs share them
    unknown = [p for p in paths if p not in PARAMETER_KINDS and p not in MISSION_PARAMETERS]
    if unknown:
        raise ValueError(f"not a vehicle parameter: {', '.join(unknown)}")
    at_base = vehicle_values([base])
    params = {}
    for p in paths:
        b = 0.0 if p in MISSION_PARAMETERS else float(at_base(p)[0])
        params[p] = np.array([d.get(p, b) for _, d in batch], dtype=float)
    out: dict[str, list] = {
        "design_index": [i for i, _ in batch],
        "design_id": [design_id(d) for _, d in batch],
        **{p: c.tolist() for p, c in params.items()},
    }
    status, reason = ["ok"] * n, [""] * n
    for i, pr in enumerate(design_problems(base, vehicle_parameters(params), n)):
        if pr:
            status[i], reason[i] = "invalid", "; ".join(pr)
    valid = [i for i in range(n) if status[i] == "ok"]
    values: dict[str, list] = {}

    def put(rows_idx: list[int], cols: dict) -> None:
        bad = np.zeros(len(rows_idx), dtype=bool)
        for k, v in cols.items():
            if isinstance(v, np.ndarray) and v.dtype.kind == "f":
                bad |= ~np.isfinite(v)
            col = values.setdefault(k, [None] * n)
            vals = v.tolist() if isinstance(v, np.ndarray) else list(v)
            if len(rows_idx) == n:
                values[k] = vals
                continue
            for j, i in enumerate(rows_idx):
                col[i] = vals[j]
        for j in np.flatnonzero(bad):
            i = rows_idx[j]
            if status[i] == "ok":
                status[i], reason[i] = "failed", "non-finite metric"

    def context(idx: list[int]) -> BatchContext:
        return BatchContext(base, {p: c[idx] for p, c in params.items()}, len(idx), controller=controller)

    chosen = [METRICS[m] for m in metrics]
    batch_metrics = [m for m in chosen if not m.per_design]
    if batch_metrics and valid:
        try:
            ctx = context(valid)
            cols: dict = {}
            for m in batch_metrics:
                cols.update(m.evaluate(ctx, spec))
            put(valid, cols)
        except Exception:  # noqa: BLE001 - isolate the failing designs one by one
            for i in valid:
                try:
                    cols = {}
                    for m in batch_metrics:
                        cols.update(m.evaluate(context([i]), spec))
                    put([i], cols)
                except Exception as exc:  # noqa: BLE001
                    status[i], reason[i] = "failed", f"{type(exc).__name__}: {exc}"
    for metric in (m for m in chosen if m.per_design):
        for i in valid:
            if status[i] != "ok":
                continue
            try:
                put([i], metric.evaluate(context([i]), spec))
            except Exception as exc:  # noqa: BLE001
                status[i], reason[i] = "failed", f"{type(exc).__name__}: {exc}"
                values.setdefault("traceback", [None] * n)[i] = traceback.format_exc(limit=3).replace(
                    "\n", " | "
                )
    out["status"], out["reason"] = status, reason
    out.update(values)
    return out


def evaluate_batch(
    base: Vehicle, batch: list[tuple[int, dict]], metrics: tuple, spec=None, controller=None
) -> list[dict]:
    """:func:`evaluate_columns` as one dict per design (``None`` where a metric has no value)."""
    cols = evaluate_columns(base, batch, metrics, spec, controller)
    keys = list(cols)
    return [
        {k: cols[k][i] for k in keys if cols[k][i] is not None or k in _ALWAYS} for i in range(len(batch))
    ]


_ALWAYS = {"design_index", "design_id", "status", "reason"}


def _fmt(v) -> str:
    t = type(v)
    if t is float:
        return repr(v) if math.isfinite(v) else ("inf" if v > 0 else "-inf" if v < 0 else "nan")
    if t is int or t is str:
        return str(v)
    if v is None:
        return ""
    if isinstance(v, (float, np.floating)):
        return _fmt(float(v))
    if isinstance(v, (np.integer,)):
        return str(int(v))
    return str(v)


def _csv_cell(v) -> str:
    s = _fmt(v)
    if type(v) is str and any(c in s for c in ',"\r\n'):
        return '"' + s.replace('"', '""') + '"'
    return s


def format_columns(cols: dict[str, list], columns: list[str], n: int) -> str:
    """CSV lines of a column table in a fixed column order (floats as repr: exact round trip)."""
    text_cols = []
    for c in columns:
        col = cols.get(c)
        if col is None:
            text_cols.append([""] * n)
        elif (
            n
            and type(col[0]) is float
            and None not in col
            and all(type(x) is float for x in col[:: max(1, n // 8)])
        ):
            text_cols.append(list(map(repr, col)))  # nan, inf and -inf print as such
        else:
            text_cols.append([_csv_cell(x) for x in col])
    return "".join(",".join(r) + "\n" for r in zip(*text_cols, strict=True))


def format_rows(rows: list[dict], columns: list[str]) -> str:
    """CSV lines of rows in a fixed column order (floats as repr: exact round trip)."""
    return format_columns({c: [r.get(c) for r in rows] for c in columns}, columns, len(rows))


# --------------------------------------------------------------------------- execution
def batches(designs: list[tuple[int, dict]], size: int) -> list[list[tuple[int, dict]]]:
    return [designs[i : i + size] for i in range(0, len(designs), size)]


def iter_batches(designs: Iterable[tuple[int, dict]], size: int) -> Iterator[list[tuple[int, dict]]]:
    """:func:`batches` of a lazy iterable, one batch made at a time."""
    it = iter(designs)
    while chunk := list(itertools.islice(it, size)):
        yield chunk


#: batches submitted and not yet handed back, per worker (the rest are made when there is room)
BATCHES_IN_FLIGHT_PER_WORKER = 3


def auto_batch_size(spec: SweepSpec, n_designs: int, workers: int) -> int:
    if spec.batch_size:
        return spec.batch_size
    if "fly" in spec.metrics:
        return 1
    # a few batches per worker keep them busy; large enough to amortise the task overhead
    return int(min(4096, max(64, math.ceil(n_designs / (4 * max(1, workers))))))


def evaluate_batch_csv(base, batch, metrics, spec, columns, controller=None) -> tuple[int, str]:
    """:func:`evaluate_columns`, formatted as CSV lines where it runs (in the worker)."""
    cols = evaluate_columns(base, batch, metrics, spec, controller)
    return len(batch), format_columns(cols, columns, len(batch))


def nominal_controller(spec: SweepSpec):
    """The controller of ``fly_design: nominal``: the flown mission's controller designed once,
    for the sweep's base vehicle (or the mission's ``controller.design_vehicle``); every design
    flies a fresh copy of it. An identification that fails is a :class:`flapcli.errors.RunError`
    naming the base vehicle."""
    from ..errors import RunError
    from ..fly_mission import build_controller

    try:
        return build_controller(replace(spec.mission, vehicle=spec.base))
    except RunError as exc:
        raise RunError(
            f"fly_design: nominal: the controller design for the base vehicle failed: {exc}"
        ) from None


def execute_sweep(
    spec: SweepSpec,
    pending: Iterable[tuple[int, dict]],
    on_rows: Callable,
    workers: int = 1,
    dask_address: str | None = None,
    dask_client=None,
    progress: Callable[[int], None] | None = None,
    columns: list | None = None,
    should_stop: Callable[[], bool] | None = None,
    timings: dict | None = None,
    total: int | None = None,
    freeze_design: bool = False,
) -> bool:
    """Evaluate ``pending`` designs, calling ``on_rows`` with each finished batch.

    ``pending`` may be a lazy iterable of ``(index, design)`` with ``total`` its length: batches
    are made from it as the workers take them, at most :data:`BATCHES_IN_FLIGHT_PER_WORKER` per
    worker at a time, so memory does not grow with the number of designs.

    ``on_rows`` receives the batch's CSV text when ``columns`` is given (formatted in the
    worker), else its list of row dicts. ``workers`` local processes (1: in this process), or a
    Dask scheduler at ``dask_address`` (or an existing ``dask_client``). The rows depend on
    neither. ``should_stop`` is polled between results; when it turns true the pending work is
    cancelled (local workers are terminated) and the function returns False. Returns True when
    every design was evaluated.

    With ``fly_design: nominal`` the controller is designed here, once (its seconds go to
    ``timings["nominal_design_s"]``), and sent to each local worker once, when it starts (to a
    Dask cluster once, scattered to every worker); each design flies a fresh copy of it, so
    the rows do not depend on where they ran. ``freeze_design`` (the command line's sweep):
    the cyclic garbage collector is paused while the nominal controller is designed and what
    exists then is frozen after it (:func:`gc.freeze`) until the sweep ends: numba's set-up
    makes some 100,000 lasting objects, which the collector scanned again and again (0.1 s of
    CPU). Not where something is frozen already (it would be unfrozen at the end too).
    """
    stop = should_stop if should_stop is not None else (lambda: False)
    n_pending = total if total is not None else len(pending)  # type: ignore[arg-type]
    size = auto_batch_size(spec, n_pending, workers)
    todo = iter_batches(pending, size)
    if columns is not None:
        fn, args = evaluate_batch_csv, (spec.metrics, spec, columns)
    else:
        fn, args = evaluate_batch, (spec.metrics, spec)
    controller = None
    designs = bool(spec.nominal_design and n_pending)
    # (only where nothing is frozen yet: what it freezes it unfreezes when the sweep ends)
    frozen = designs and freeze_design and gc.isenabled() and not gc.get_freeze_count()
    if designs:
        from ..errors import stop_requests

        t0 = time.perf_counter()
        if frozen:
            gc.disable()
        try:
            with stop_requests(stop):  # its identification flights poll the stop request
                controller = nominal_controller(spec)
        except KeyboardInterrupt:
            if stop():
                return False
            raise
        finally:
            if frozen:
                if controller is not None:  # numba's objects and the design's last as long as the sweep
                    gc.freeze()
                gc.enable()
        if timings is not None:
            timings["nominal_design_s"] = time.perf_counter() - t0

    def handle(result):
        n = result[0] if columns is not None else len(result)
        on_rows(result[1] if columns is not None else result)
        if progress:
            progress(n)

    try:
        ex = executor(workers, dask_address, dask_client, flies="fly" in spec.metrics)
        with ex:  # waits for the workers when every design is done, terminates them otherwise
            base = ex.share(spec.base)
            ctl = None if controller is None else ex.share(controller)
            w = ex.workers if ex.workers else max(8, workers)  # a Dask cluster's size is its own
            cap = BATCHES_IN_FLIGHT_PER_WORKER * max(1, w) + 1
            return ex.run(fn, ((base, b, *args, ctl) for b in todo), handle, stop, max_in_flight=cap)
    finally:
        if frozen:
            gc.unfreeze()  # a longer-lived process (a test's, a notebook's) collects them again


def run_sweep(spec: SweepSpec, workers: int = 1, dask_address: str | None = None):
    """Evaluate every design of a sweep in memory and return the results table.

    Parameters
    ----------
    spec : SweepSpec
        From :func:`flapcli.load_sweep` (or built in Python).
    workers : int
        Local worker processes (1: in this process).
    dask_address : str, optional
        A Dask scheduler (``tcp://host:8786``) to run on instead.

    Returns
    -------
    SweepResult
        Its ``table`` (``to_pandas()``): one row per design in design order, with the columns
        of ``results.csv`` (SI).

    Examples
    --------
    >>> from flapcli import load_sweep, run_sweep
    >>> res = run_sweep(load_sweep("configs/sweep_wing.yaml"))
    >>> df = res.to_pandas()
    >>> len(df), f"{df['hover_frequency_hz'].max():.1f} Hz"  # 10 mm wings with a 3 mm chord
    (231, '239.0 Hz')
    >>> res.to_dict()["status_counts"]
    {'ok': 231}
    """
    import pandas as pd

    from .. import checks

    checks.spec_argument(spec, SweepSpec, "spec", "flapcli.load_sweep(path) reads a sweep file")
    checks.spec_argument(spec.base, Vehicle, "spec.base")
    checks.integer(workers, "workers", ge=1, le=4 * (os.cpu_count() or 1))
    if dask_address is not None and not isinstance(dask_address, str):
        raise TypeError(
            f"dask_address: expected a str (tcp://host:port) or None, got {type(dask_address).__name__}"
        )
    rows: list[dict] = []
    designs = list(enumerate(generate_designs(spec)))
    t0 = time.perf_counter()
    execute_sweep(spec, designs, rows.extend, workers=workers, dask_address=dask_address)
    elapsed = time.perf_counter() - t0
    table = pd.DataFrame(sorted(rows, key=lambda r: r["design_index"]))
    return SweepResult(spec, table, elapsed, None if dask_address else workers, dask_address, len(rows))


# --------------------------------------------------------------------------- result
#: Columns of a results table that are not metrics (bookkeeping and the design's parameters
#: come first in every table).
_FIXED_COLUMNS = ("design_index", "design_id", "status", "reason")


@dataclass(frozen=True)
class SweepResult:
    """What :func:`run_sweep` returns: the results table of a sweep, with its spec.

    Attributes
    ----------
    spec : SweepSpec
    table : pandas.DataFrame
        One row per design in design order, the columns of ``results.csv`` (SI).
    elapsed_s : float
        Seconds the evaluation took.
    workers : int or None
        Local worker processes (None when the sweep ran on Dask).
    dask : str or None
        The Dask scheduler it ran on.
    evaluated : int or None
        Designs this run evaluated (None: every design of the table).
    """

    spec: SweepSpec
    table: Any = field(repr=False)
    elapsed_s: float = 0.0
    workers: int | None = 1
    dask: str | None = None
    evaluated: int | None = None

    @property
    def metric_columns(self) -> list[str]:
        """The numeric metric columns of the table, in its order."""
        fixed = {*_FIXED_COLUMNS, *self.spec.paths}
        return [c for c in self.table.columns if c not in fixed and self.table[c].dtype.kind in "fi"]

    @cached_property
    def statistics(self):
        """:func:`sample_statistics` of a sampled sweep (lhs, random; every metric with a value),
        None for another design."""
        if not self.spec.sampled:
            return None
        metrics = [c for c in self.metric_columns if self.table[c].notna().any()]
        return sample_statistics(self.table, list(self.spec.paths), metrics)

    def sensitivity(self):
        """The Sobol' indices (:class:`~flapcli.study.sensitivity.SobolResult`) of every metric
        with a value, for a sweep of design ``sobol`` (None for another design)."""
        if self.spec.design != "sobol":
            return None
        from .sensitivity import sobol_indices

        # an all-empty column is no metric
        cols = [c for c in self.metric_columns if self.table[c].notna().any()]
        table = self.table.sort_values("design_index")[["design_index", *self.spec.paths, *cols]]
        return sobol_indices(list(self.spec.paths), table, self.spec.samples, self.spec.seed)

    def to_dict(self) -> dict:
        """What ``flapcli sweep --json`` prints of the table itself: ``designs``,
        ``status_counts``, ``elapsed_s``, ``designs_per_second``, ``workers``, ``dask``,
        ``best_worst`` (:func:`summarize`) and, for a sampled sweep, ``statistics`` (one record
        per row of :attr:`statistics`), SI."""
        done = len(self.table) if self.evaluated is None else self.evaluated
        out = {
            "designs": len(self.table),
            "status_counts": self.table["status"].value_counts().to_dict(),
            "elapsed_s": self.elapsed_s,
            "designs_per_second": done / self.elapsed_s if self.elapsed_s > 0 else None,
            "workers": self.workers if not self.dask else None,
            "dask": self.dask,
            "best_worst": summarize(self.table, self.metric_columns, list(self.spec.paths)),
        }
        if self.statistics is not None:
            out["statistics"] = self.statistics.to_dict(orient="records")
        return jsonable(out)

    def to_pandas(self):
        """The results table (:attr:`table`)."""
        return self.table

    def summary(self) -> str:
        """A few lines: the designs by status, the time, and the range of up to four metrics."""
        counts = self.table["status"].value_counts().to_dict()
        tally = ", ".join(f"{v} {k}" for k, v in counts.items())
        lines = [f"{self.spec.name}: {len(self.table)} designs ({tally}) in {self.elapsed_s:.3g} s"]
        from .metrics import METRICS

        wanted = self.spec.plots or [c for m in self.spec.metrics for c in METRICS[m].key_columns]
        shown = [c for c in dict.fromkeys(wanted) if c in self.metric_columns] or self.metric_columns
        for row in summarize(self.table, shown[:4]):
            lines.append(f"  {row['metric']}: {row['min']:.6g} to {row['max']:.6g}")
        return "\n".join(lines)

    def __repr__(self) -> str:
        ok = int((self.table["status"] == "ok").sum())
        return short_repr(
            self,
            name=self.spec.name,
            design=self.spec.design,
            designs=len(self.table),
            ok=ok,
            elapsed_s=self.elapsed_s,
        )


def summarize(df, metrics_cols: list[str], params: list[str] | None = None) -> list[dict]:
    """The smallest and the largest value of each numeric metric (among status ok) of a results
    table, with the design that has it: its id and, given ``params``, its parameter values (SI).
    (Smallest and largest, not best and worst: which is better depends on the metric.) Designs
    that tie for an extreme (equal to 1e-12 of its size) are represented by the one with the
    lowest parameter values (compared in the order of ``params``, then by design id), and
    ``min_ties`` / ``max_ties`` count the designs that share it (1: no tie)."""
    ok = df[df["status"] == "ok"]
    ids = ok["design_id"].to_numpy()
    values = {p: ok[p].to_numpy() for p in params or []}
    rank: list = []  # each design's place in the order that breaks ties, made when first needed

    def first(tied: np.ndarray) -> int:
        if not rank:
            keys = [k for k in [*(params or []), "design_id"] if k in ok.columns]
            order = ok.reset_index(drop=True).sort_values(by=keys, kind="stable").index.to_numpy()
            r = np.empty(len(order), dtype=np.int64)
            r[order] = np.arange(len(order))
            rank.append(r)
        return int(tied[np.argmin(rank[0][tied])])

    out = []
    for c in metrics_cols:
        v = ok[c].to_numpy(dtype=float, na_value=np.nan)
        fin = np.isfinite(v)
        if not fin.any():
            continue
        row: dict = {"metric": c}
        for side, value in (("min", v[fin].min()), ("max", v[fin].max())):
            tied = np.flatnonzero(fin & (np.abs(v - value) <= 1e-12 * max(abs(value), 1e-300)))
            i = int(tied[0]) if len(tied) == 1 else first(tied)
            row[side] = float(v[i])
            row[f"{side}_design"] = str(ids[i])
            row[f"{side}_ties"] = len(tied)
            if params:
                row[f"{side}_parameters"] = {p: float(values[p][i]) for p in params}
        out.append(
            {k: row[k] for k in ("metric", "min", "min_design", "max", "max_design", "min_ties", "max_ties")}
            | {k: row[k] for k in ("min_parameters", "max_parameters") if k in row}
        )
    return out


def is_constant(values, rtol: float = 1e-9) -> bool:
    """Whether finite ``values`` vary by no more than ``rtol`` of their size (a metric constant
    to round-off, 1e-17 say, is constant: there is nothing to draw or correlate)."""
    v = np.asarray(values, float)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return True
    return bool(np.ptp(v) <= rtol * max(float(np.max(np.abs(v))), 1e-300))


#: Columns of ``statistics.csv`` before the correlations (``corr_<path>``, one per parameter).
STATISTICS_COLUMNS = ("quantity", "kind", "n", "mean", "std", "min", "p5", "p50", "p95", "max")


def sample_statistics(df, params: list[str], metrics: list[str]):
    """Statistics of a sampled sweep (lhs, random: the designs are a sample of the parameters'
    distributions), over the designs with status ok, in SI: for each parameter and each metric
    its count, mean, standard deviation (n - 1), extremes and 5/50/95 percentiles, and its
    Pearson correlation with every parameter (``corr_<path>``; empty for a constant quantity).

    Returns
    -------
    pandas.DataFrame
        One row per quantity, the columns :data:`STATISTICS_COLUMNS` then ``corr_<path>``.
    """
    import pandas as pd

    ok = df[df["status"] == "ok"]
    P = {p: ok[p].to_numpy(float) for p in params}
    rows = []
    for kind, names in (("parameter", params), ("metric", metrics)):
        for q in names:
            v = pd.to_numeric(ok[q], errors="coerce").to_numpy(float)
            fin = np.isfinite(v)
            x = v[fin]
            row: dict = {"quantity": q, "kind": kind, "n": int(x.size)}
            if x.size:
                p5, p50, p95 = np.percentile(x, [5, 50, 95])
                row.update(
                    mean=float(np.mean(x)),
                    std=float(np.std(x, ddof=1)) if x.size > 1 else math.nan,
                    min=float(np.min(x)),
                    p5=float(p5),
                    p50=float(p50),
                    p95=float(p95),
                    max=float(np.max(x)),
                )
            for p in params:
                a, b = v[fin], P[p][fin]
                ok_corr = x.size > 2 and not is_constant(a) and not is_constant(b)
                row[f"corr_{p}"] = float(np.corrcoef(a, b)[0, 1]) if ok_corr else math.nan
            rows.append(row)
    cols = [*STATISTICS_COLUMNS, *(f"corr_{p}" for p in params)]
    return pd.DataFrame(rows).reindex(columns=cols)
