"""A sweep as a job on disk: resume bookkeeping, the manifest, results.csv, summary, figures.

The CLI hands a loaded :class:`flapcli.study.specs.SweepSpec` and an output folder to
:func:`run_sweep_job`; evaluation itself is :func:`flapcli.study.sweep.execute_sweep`.
"""

from __future__ import annotations

import contextlib
import hashlib
import math
import os
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from ..config import ConfigError, Problem, sweep_to_dict
from ..errors import OutputError, RunError, StopFlag
from ..procs import load_blas_alone, usable_cpus
from ..result import jsonable
from ..study.designs import design_id, design_sequence
from ..study.sweep import SweepResult, evaluate_batch, execute_sweep
from . import sweep as sweep_report
from .io import (
    Manifest,
    RunLock,
    atomic_write_csv,
    atomic_write_json,
    clear_run,
    read_manifest,
    to_json,
)
from .sweep import ResultsCSV, plotted_metrics, save_sweep_figures, sweep_figure_plan
from .sweep_figure_workers import SweepFigureWorkers


class SweepMismatch(Exception):
    """--resume on a folder made by a different sweep configuration."""


@dataclass
class SweepOutcome:
    """How a sweep job ended: ``complete`` (with its summary) or ``interrupted``."""

    status: str
    folder: Path
    results: Path
    evaluated: int
    pending: int
    summary: dict | None = None
    #: when every design is invalid (inadmissible): the first one's reason
    all_invalid: str | None = None


def result_columns(spec) -> list[str]:
    """The fixed columns of results.csv: the metrics' own fixed columns, or those of the base
    design (closed forms, evaluated once to find them)."""
    from ..study.metrics import METRICS

    cols = ["design_index", "design_id", *spec.paths, "status", "reason"]
    probed = tuple(m for m in spec.metrics if not METRICS[m].fixed_columns)
    if probed:
        probe = evaluate_batch(spec.base, [(0, {})], probed, spec)[0]
        cols += [k for k in probe if k not in cols]
    for m in spec.metrics:
        cols += [c for c in METRICS[m].fixed_columns if c not in cols]
    return cols


class DesignIds:
    """The ``design_id`` of each design index of a sweep, computed when asked for (what
    :meth:`ResultsCSV.done_designs` checks a resumed row against), without a table of them."""

    def __init__(self, designs):
        self.designs = designs

    def __len__(self) -> int:
        return len(self.designs)

    def get(self, index: int, default=None):
        return design_id(self.designs[index]) if 0 <= index < len(self.designs) else default


def run_sweep_job(
    spec,
    resolved: dict,
    inputs: dict,
    folder: Path,
    *,
    workers: int,
    dask: str | None = None,
    resume: bool = False,
    force: bool = False,
    progress: Callable[[int], contextlib.AbstractContextManager] | None = None,
    stop: StopFlag | None = None,
    formats: tuple[str, ...] = ("png",),
    figure_processes: int | None = None,
) -> SweepOutcome:
    """Run (or resume) a sweep into ``folder`` (chosen by :func:`flapcli.report.io.plan_output`).

    The folder is locked for the run. ``--resume`` trusts only rows it can check (header,
    fields, design ids of this sweep); ``--force`` removes the previous run's own files first.
    ``progress(total)`` returns a context manager yielding ``update(n_done)``. When ``stop``
    is set (Ctrl-C, SIGTERM) the job ends as ``interrupted``: the rows finished so far stay in
    results.csv and the manifest says partial. On any failure the manifest is closed as
    ``failed`` before the error propagates. ``figure_processes``: processes drawing the
    figures (:mod:`flapcli.report.sweep_figure_workers`; default one per usable CPU; 0: drawn
    in this process).
    """
    stop = stop if stop is not None else StopFlag()
    spec_hash = hashlib.sha1(to_json(resolved, indent=None).encode()).hexdigest()[:16]
    results = folder / "results.csv"
    from ..study.sweep import connect_dask

    client = connect_dask(dask) if dask else None  # before the folder: no scheduler, nothing written
    with contextlib.closing(client) if client else contextlib.nullcontext(), RunLock(folder):
        old = read_manifest(folder)
        if resume and old is not None and old.get("sweep_hash") not in (None, spec_hash):
            raise SweepMismatch(
                f"{folder} holds results of a different sweep configuration; refusing to resume"
            )
        if force and old is not None and not resume:
            clear_run(folder)
            # a killed run's manifest lists no files, and rows are appended: start results.csv anew
            results.unlink(missing_ok=True)
        designs = design_sequence(spec)  # compact: a grid's designs are made from their index
        n_designs = len(designs)
        cols = result_columns(spec)
        done: set[int] = set()
        if resume and results.exists():
            done = ResultsCSV.done_designs(results, cols, DesignIds(designs), should_stop=stop)
        # by index: designs may repeat (a Sobol' sample of discrete values, a grid listing a
        # value twice), so an id alone does not say which of them is done
        pending = ((i, d) for i, d in enumerate(designs) if i not in done)  # made as they are run
        n_pending = n_designs - len(done)
        manifest = Manifest(
            folder,
            "sweep",
            resolved,
            seeds={"design": spec.seed},
            inputs={**inputs, "workers": workers, "dask": dask, "resume": resume},
        )
        manifest.data.update(
            sweep_hash=spec_hash,
            designs_total=n_designs,
            designs_skipped_on_resume=len(done),
        )
        manifest.start()
        n = usable_cpus() if figure_processes is None else figure_processes
        # forked now: it loads the plotting stack while the sweep runs
        drawers = SweepFigureWorkers(n, spec, write_report)
        try:
            return _run(
                spec,
                folder,
                results,
                cols,
                (pending, n_pending),
                manifest,
                workers,
                dask,
                progress,
                stop,
                client,
                formats,
                drawers,
            )
        except BaseException as exc:
            manifest.close_quietly("failed", f"{type(exc).__name__}: {exc}"[:300])
            raise
        finally:
            drawers.cancel()  # nothing left running (a no-op once it has reported)


def preload_reporting() -> None:
    """Import what the summary and figures need (pandas, matplotlib: 0.6 s) in a background
    thread while the workers fly, which leaves the parent idle. Only once the local workers
    have started (they are forked: a fork while a thread holds the import lock could deadlock
    a child)."""
    import threading

    def load() -> None:
        try:
            import pandas  # noqa: F401

            from . import figures  # noqa: F401 - matplotlib
        except Exception:  # noqa: BLE001 - only a head start; the real import reports errors
            pass

    threading.Thread(target=load, name="flapcli-preload", daemon=True).start()


def _run(
    spec, folder, results, cols, pending, manifest, workers, dask, progress, stop, client, formats, drawers
) -> SweepOutcome:
    pending, n_pending = pending
    csvw = ResultsCSV(results, cols)
    # a flight sweep's parent preloads the reporting stack while the flights run: at once in
    # this process, else once the first result says the (forked) workers have all started;
    # not when the figure process writes the report (it has the stack loaded)
    preload = "fly" in spec.metrics and not dask and not drawers.alive
    if preload and workers <= 1:
        preload_reporting()
        preload = False
    t0 = time.time()
    done = [0]
    bar = progress(n_pending) if progress else contextlib.nullcontext(lambda n: None)
    with bar as update:

        def count(n):
            nonlocal preload
            if preload:
                preload_reporting()
                preload = False
            done[0] += n
            update(done[0])

        try:
            finished = execute_sweep(
                spec,
                pending,
                csvw.append_text,
                workers=workers,
                dask_client=client,
                progress=count,
                columns=cols,
                should_stop=stop,
                timings=manifest.data["timings_s"],
                total=n_pending,
                freeze_design=True,  # this process ends with the sweep
            )
        except BaseException:
            with contextlib.suppress(OutputError):
                csvw.sync()  # the rows finished before the failure reach the disk
            raise
    elapsed = time.time() - t0
    manifest.data["timings_s"]["evaluation"] = elapsed
    manifest.data["designs_evaluated_this_run"] = done[0]
    if not finished:
        csvw.sync()
        manifest.finish("interrupted", partial=True, reason="interrupted (Ctrl-C or SIGTERM)")
        return SweepOutcome("interrupted", folder, results, done[0], n_pending)
    csvw.finalize_sorted()
    run = {
        "elapsed": elapsed,
        "workers": workers,
        "dask": dask,
        "evaluated": done[0],
        "total": manifest.data["designs_total"],
        "timings": dict(manifest.data["timings_s"]),
    }
    # the figure process reads the results and writes the tables and figures (it has pandas
    # and matplotlib loaded); else this process does
    t_report = time.perf_counter()
    report = drawers.report(spec, folder, results, run, formats)
    if report is None:
        report = write_report(spec, folder, results, run, formats)
    manifest.data["timings_s"]["report"] = time.perf_counter() - t_report
    manifest.data["notes"].extend(report["notes"])
    manifest.finish("complete")
    all_invalid = report["all_invalid"]
    if report["invalid_note"]:
        manifest.data["notes"].append(report["invalid_note"])
        manifest.write()
    return SweepOutcome("complete", folder, results, done[0], n_pending, report["summary"], all_invalid)


def write_report(spec, folder: Path, results: Path, run: dict, formats=("png",), figures=None) -> dict:
    """What follows a finished evaluation: results.csv read (in chunks for a large sweep),
    statistics.csv, summary.json, the Sobol' report and the figures written into ``folder``.
    ``run``: the evaluation's ``elapsed`` seconds, ``workers``, ``dask``, designs ``evaluated``,
    their ``total`` and its ``timings``. ``figures(df, stats)``, when given, starts drawing the
    figures elsewhere and returns a function that waits for them (default: drawn here, last).

    Returns
    -------
    dict
        ``summary`` (summary.json's content), ``notes`` for the manifest, ``all_invalid`` (the
        first design's reason when every design is invalid) and ``invalid_note`` (the note
        that says so, added once the manifest is finished).
    """
    elapsed, workers, dask, evaluated = run["elapsed"], run["workers"], run["dask"], run["evaluated"]
    large, notes = None, []
    if run["total"] > sweep_report.LARGE_RESULTS_ROWS and spec.design != "sobol":
        # read in chunks: the summary over every design, figures and statistics of a subsample
        sub, rows, counts, best_worst, first_reason = sweep_report.large_results(results, spec, run["total"])
        res = SweepResult(spec, sub, elapsed, workers, dask, evaluated)
        large = {
            "designs": rows,
            "status_counts": counts,
            "best_worst": jsonable(best_worst),
            "subsample": {"designs": len(sub), "seed": 0, "used_for": "figures and statistics"},
        }
        notes.append(
            f"{rows:,} designs: figures and statistics from a random subsample of {len(sub):,} (seed 0); "
            "smallest and largest over every design"
        )
    else:
        res = SweepResult(spec, ResultsCSV.read(results), elapsed, workers, dask, evaluated)
    df = res.table
    plotted, constant = plotted_metrics(spec, df)
    stats = res.statistics
    if figures is None:

        def figures(df, stats):
            return lambda: save_sweep_figures(folder, sweep_figure_plan(df, spec, stats), formats)

    finish = figures(df, stats)  # the figure processes draw while this one writes the tables
    flights = flight_summary(spec, df, evaluated, elapsed, run["timings"]) if "fly" in spec.metrics else {}
    if stats is not None:
        if flights:
            stats = _with_fractions(stats, flights["fly_status_fractions"], flights["flights"])
        atomic_write_csv(folder / "statistics.csv", stats)
    summary = {
        **res.to_dict(),
        "plotted_metrics": plotted,
        "constant_metrics": constant,
        "results": str(results),
    }
    summary.update(flights)
    if large is not None:
        summary.update(large)
    if stats is not None:
        summary["statistics"] = stats.to_dict(orient="records")
    if spec.design == "sobol":
        summary["sensitivity"] = _sensitivity(res, folder, formats)
    atomic_write_json(folder / "summary.json", summary)
    finish()
    all_invalid = invalid_note = None
    if large is not None:
        if set(large["status_counts"]) == {"invalid"}:
            all_invalid = str(first_reason)
    elif len(df) and bool((df["status"] == "invalid").all()):
        all_invalid = str(df["reason"].iloc[0])
        invalid_note = f"every design is invalid (the first: {all_invalid})"[:300]
    return {"summary": summary, "notes": notes, "all_invalid": all_invalid, "invalid_note": invalid_note}


#: fly_status values whose share of the flights a flight sweep reports (others are counted too)
FLY_STATUSES = ("ok", "degraded", "diverged")
#: percentiles of the flights' tracking errors in a flight sweep's summary
TRACKING_PERCENTILES = (5, 50, 95, 99)


def flight_summary(spec, df, flown: int, elapsed: float, timings: dict) -> dict:
    """What a flight sweep's summary adds: flights/s and seconds per flight (this run's,
    the nominal design included), the controller design mode, the share of the flights per
    ``fly_status`` and the percentiles of the tracking errors over the flights that finished
    (ok or degraded), with the mission's tolerances (SI)."""
    import numpy as np

    st = df["fly_status"].dropna().astype(str) if "fly_status" in df else df.iloc[0:0, 0]
    n = int(st.size)
    counts = st.value_counts().to_dict()
    fractions = {k: (counts.get(k, 0) / n if n else None) for k in FLY_STATUSES}
    fractions.update({str(k): v / n for k, v in counts.items() if k not in FLY_STATUSES})
    finished = df[df["fly_status"].isin(["ok", "degraded"])] if "fly_status" in df else df.iloc[0:0]
    pct = {}
    for col in ("fly_max_position_error_m", "fly_max_attitude_error_deg", "fly_rms_position_error_m"):
        if col in finished:
            v = finished[col].to_numpy(float)
            v = v[np.isfinite(v)]
            if v.size:
                pct[col] = {
                    f"p{q}": float(x)
                    for q, x in zip(TRACKING_PERCENTILES, np.percentile(v, TRACKING_PERCENTILES), strict=True)
                }
    ctl = getattr(spec.mission, "controller", None)
    tol = getattr(ctl, "tolerance", None)
    out = {
        "fly_design": spec.fly_design,
        "flights": n,
        "flights_per_second": flown / elapsed if elapsed > 0 and flown else None,
        "seconds_per_flight": elapsed / flown if flown else None,
        "nominal_design_s": timings.get("nominal_design_s"),
        "fly_status_counts": {str(k): int(v) for k, v in counts.items()},
        "fly_status_fractions": fractions,
        "tracking_percentiles": pct,
    }
    if tol is not None:
        out["tolerance"] = {"position_m": tol.position, "attitude_deg": math.degrees(tol.attitude)}
    return out


def _with_fractions(stats, fractions: dict, n: int):
    """statistics.csv with one row per flight status: quantity ``fly_fraction_<status>``, kind
    ``fraction``, n the flights, mean the share of them."""
    import pandas as pd

    rows = [
        {"quantity": f"fly_fraction_{k}", "kind": "fraction", "n": n, "mean": v}
        for k, v in fractions.items()
        if v is not None
    ]
    return pd.concat([stats, pd.DataFrame(rows)], ignore_index=True).reindex(columns=stats.columns)


def _sensitivity(res, folder: Path, formats=("png",)) -> dict:
    """Sobol' indices of every numeric metric of a complete sobol sweep
    (:meth:`~flapcli.study.sweep.SweepResult.sensitivity`): sensitivity.csv and its figures;
    what the summary says about them."""
    from .sensitivity import write_sensitivity_report

    sobol = res.sensitivity()
    files = write_sensitivity_report(folder, sobol, formats=formats)
    return {**sobol.to_dict(), "files": files}


def cpu_count() -> int:
    return os.cpu_count() or 1


def sweep_file_job(spec, path: Path, folder: Path, **options) -> SweepOutcome:
    """:func:`run_sweep_job` for a sweep read from the file at ``path`` (``options`` as it takes
    them); a ``--resume`` of a folder made by another sweep is bad input naming the file. A
    sweep that flies loads scipy's BLAS alone first (:func:`flapcli.procs.load_blas_alone`:
    numba's set-up then skips the rest of scipy.linalg)."""
    if "fly" in spec.metrics:
        load_blas_alone()
    try:
        res = run_sweep_job(spec, sweep_to_dict(spec), {"sweep": str(path)}, folder, **options)
    except SweepMismatch as exc:
        raise ConfigError([Problem(str(path), "", str(exc))]) from None
    if res.status != "interrupted" and res.all_invalid is not None:  # the sample or grid is wrong
        raise RunError(
            f"{path}: every one of the {res.summary['designs']} designs is invalid (the first: "
            f"{res.all_invalid}); check the parameters' ranges (rows in {res.results})"[:400]
        )
    return res
