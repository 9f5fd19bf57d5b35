"""``flapcli optimize`` as a job: the run folder, the optimisation, the report.

A stop request (Ctrl-C, SIGTERM) is honoured after the batch of designs in hand: the job ends
as ``interrupted``, with the manifest closed as interrupted and no results written.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..config import optimize_to_dict
from ..errors import StopFlag
from ..study import optimize as optimization  # optimize looked up on call (a test replaces it)
from .io import run_folder
from .optimize import write_optimize_report
from .sweep_job import preload_reporting


@dataclass
class OptimizeOutcome:
    """How an optimisation job ended: ``complete`` (``result``, the files written and
    ``summary``, what ``--json`` prints) or ``interrupted`` (nothing but the manifest)."""

    status: str
    spec: Any
    folder: Path
    result: Any = None
    names: list[str] | None = None
    summary: dict | None = None


def optimize_summary(spec, result) -> dict:
    """What ``flapcli optimize --json`` prints (SI)."""
    data = {**result.to_dict(), "name": spec.name, "method": result.method, "message": result.message}
    if result.pareto is not None:
        data["pareto"] = list(result.pareto.points)
    return data


def run_optimize_job(
    spec,
    spec_file: Path,
    folder: Path,
    workers: int = 1,
    dask: str | None = None,
    *,
    force: bool = False,
    formats: tuple[str, ...] = ("png",),
    stop: StopFlag | None = None,
    progress: Callable[[int], None] | None = None,
) -> OptimizeOutcome:
    """Optimise ``spec`` (read from ``spec_file``) on ``workers`` processes or a Dask scheduler
    and write its report into ``folder`` (chosen by :func:`flapcli.report.io.plan_output`)."""
    inputs = {"optimize": str(spec_file), "workers": workers, **({"dask": dask} if dask else {})}
    try:
        with run_folder(
            folder,
            "optimize",
            optimize_to_dict(spec),
            force=force,
            seeds={"optimize": spec.seed},
            inputs=inputs,
        ) as manifest:
            # a flown problem's parent waits while its local workers fly: it imports the report's
            # stack (pandas, matplotlib) meanwhile, once the first batch says they have started
            # (they are forked: no thread may run at a fork)
            preload = [workers > 1 and not dask and "fly" in spec.metric_groups]

            def update(n: int) -> None:  # after every batch: the place to honour a stop request
                if preload[0]:
                    preload[0] = False
                    preload_reporting()
                if progress is not None:
                    progress(n)
                if stop:
                    raise KeyboardInterrupt

            t0 = time.time()
            result = optimization.optimize(spec, workers=workers, progress=update, dask_address=dask)
            manifest.data["timings_s"]["optimize"] = time.time() - t0
            names = write_optimize_report(folder, result, formats=formats)
            manifest.data.update(
                optimize_status=result.status, method=result.method, evaluations=result.evaluations
            )
            manifest.finish("complete" if result.feasible else result.status)
    except KeyboardInterrupt:
        return OptimizeOutcome("interrupted", spec, folder)
    return OptimizeOutcome("complete", spec, folder, result, names, optimize_summary(spec, result))
