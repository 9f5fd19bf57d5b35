"""A flight as a job on disk: the run folder, the controller design, the flight, the outputs.

The CLI hands a loaded mission and a folder to :func:`run_fly_job`. A stop request (Ctrl-C,
SIGTERM) during the flight ends it as ``interrupted`` with its partial history written; one
that arrives while a finished flight is being written does not cut the writing short (the
outcome says it arrived). The manifest is closed on every path.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from ..config import mission_to_dict
from ..errors import StopFlag, stop_requests
from ..procs import fork_is_safe, start_numba_without_scipy
from .io import run_folder
from .tables import TABLE_FORMATS


def _stage(manifest, stage: str) -> None:
    """Say in the manifest what the run is doing (a watcher sees the flight begin)."""
    manifest.data["stage"] = stage
    manifest.write()


@dataclass
class FlightOutcome:
    """How a flight job ended.

    Attributes
    ----------
    status : str
        The flight's status (``ok``, ``degraded``, ``diverged``, ``interrupted``), or
        ``not_started`` when the stop came before the flight began.
    folder : Path
    result : FlightResult or None
    summary : dict
        What ``flapcli fly --json`` prints (``out_dir`` included).
    stop_while_writing : bool
        A stop request arrived after the flight, while its outputs were written (they were
        completed).
    """

    status: str
    folder: Path
    result: object | None
    summary: dict
    stop_while_writing: bool = False


#: A flight expected to record more rows than this streams its history to disk as it goes
#: and keeps about :data:`KEEP_ROWS` of them in memory (for the summary's figures).
STREAM_ROWS = 65536
KEEP_ROWS = 40000


def expected_rows(mission) -> int:
    """Rows a mission's flight records (its duration at the hover wingbeat)."""
    from ..averaging import hover_frequency

    s = mission.settings
    wingbeats = mission.duration * hover_frequency(mission.vehicle) / (2 * math.pi)
    return int(wingbeats * s.steps_per_cycle / s.record_every) + 2


def run_fly_job(
    mission,
    resolved: dict,
    inputs: dict,
    folder: Path,
    *,
    force: bool = False,
    stop: StopFlag | None = None,
    progress: Callable[[float], None] | None = None,
    notes: list[str] | None = None,
    formats: tuple[str, ...] = ("png",),
    table_format: str = "csv",
    figures_in_parallel: bool = True,
    figure_processes: int | None = None,
    figure_pool=None,
    timings: dict | None = None,
) -> FlightOutcome:
    """Design the controller, fly the mission and write its outputs into ``folder``.

    The figures are drawn by ``figure_processes`` child processes (default: one per usable
    CPU, at most five; 0, or ``figures_in_parallel`` False: in this process) started first
    (they load the plotting stack while the controller is designed and the mission flown), in
    parallel with the tables; ``figure_pool``: such children started earlier still
    (:func:`~flapcli.report.figure_worker.start_figure_pool`), which the job then owns;
    ``timings``: seconds spent before the job (its manifest's ``timings_s`` starts with them). A
    flight that records more than :data:`STREAM_ROWS`
    rows streams its history to ``timeseries`` as it goes and keeps about :data:`KEEP_ROWS`
    rows in memory.
    """
    from ..fly_mission import build_controller, fly
    from .figure_worker import start_figure_pool
    from .flight import flight_power_summary, history_sink, write_flight

    stop = stop if stop is not None else StopFlag()
    seeds = {}
    env = getattr(mission, "environment", None)
    if env is not None and env.turbulence is not None:
        seeds["turbulence"] = env.turbulence.seed
    if getattr(mission, "sensors", None) is not None:
        seeds["sensors"] = mission.sensors.seed
    with run_folder(
        folder, "fly", resolved, force=force, inputs=inputs, notes=notes, seeds=seeds or None
    ) as manifest:
        t0 = time.perf_counter()
        manifest.data["timings_s"].update(timings or {})
        # one child per core (the parent writes the tables meanwhile, then waits)
        worker = figure_pool
        if worker is None and figures_in_parallel:
            worker = start_figure_pool(formats, figure_processes)
        writer = None
        try:
            _stage(manifest, "designing the controller")
            try:
                with stop_requests(stop):  # its identification flights poll the stop request
                    controller = build_controller(mission)
            except KeyboardInterrupt:  # a second Ctrl-C, or the identification flights were stopped
                stop.set(stop.signal or 2)
                controller = None
            manifest.data["timings_s"]["controller_design"] = time.perf_counter() - t0
            from .. import sim

            # (of it, numba's compiled kernels loaded from its cache, or compiled: the first flight's)
            manifest.data["timings_s"]["kernels_load"] = sum(getattr(sim, "_COMPILE_TIME", ()))
            if stop:
                manifest.finish("interrupted", partial=True, reason="interrupted before the flight began")
                return FlightOutcome(
                    "not_started", folder, None, {"status": "interrupted", "out_dir": str(folder)}
                )
            rows = expected_rows(mission)
            sink, keep_every = None, 1
            if rows > STREAM_ROWS:
                suffix = TABLE_FORMATS[table_format]
                writer, sink = history_sink(folder / f"timeseries{suffix}", table_format, controller)
                keep_every = max(1, math.ceil(rows / KEEP_ROWS))
                manifest.data["history"] = {
                    "streamed": True,
                    "rows_expected": rows,
                    "kept_every": keep_every,
                }
            elif table_format == "csv" and fork_is_safe():
                # a forked process formats the history as it is recorded, beside the flight
                # (on a CPU the figure children leave idle), instead of this one after it: the
                # same file, the same rows kept in memory
                path = folder / "timeseries.csv"
                writer, sink = history_sink(path, "csv", controller, partial=False, fork=True)
            _stage(manifest, "flying")
            res = fly(
                mission,
                progress=progress,
                controller=controller,
                should_stop=stop,
                sink=sink,
                keep_every=keep_every,
            )
            _stage(manifest, "writing")
            stopped_in_flight = res.status == "interrupted"
            manifest.data["timings_s"]["flight_loop"] = res.wall_time
            manifest.data["timings_s"].update({f"flight_{k}": v for k, v in res.timings.items()})
            t1 = time.perf_counter()
            power = flight_power_summary(mission.vehicle, res)
            manifest.data["timings_s"]["aero_power"] = time.perf_counter() - t1
            summary = write_flight(
                folder,
                res,
                manifest.data["timings_s"],
                power,
                mission,
                formats,
                table_format,
                history=writer is None,
                figures=worker,
                streamed=writer,
            )
            if "history" in manifest.data:
                manifest.data["history"]["rows_written"] = writer.rows
        except BaseException:
            if writer is not None:  # keep the streamed history as timeseries.*.partial
                writer.abort(keep=True)
            raise
        finally:
            if worker is not None:
                worker.cancel()
        summary["out_dir"] = str(folder)
        late = bool(stop) and not stopped_in_flight
        if late:
            manifest.data["notes"].append(
                "a stop request arrived while the outputs were written; they were completed"
            )
        status = {"ok": "complete"}.get(res.status, res.status)
        manifest.data["warnings"] = list(res.warnings)
        manifest.finish(status, partial=res.partial, reason=res.reason)
        return FlightOutcome(res.status, folder, res, summary, late)


def fly_file_job(mission, path: Path, folder: Path, **options) -> FlightOutcome:
    """:func:`run_fly_job` for a mission read from the file at ``path``: numba started (without
    scipy's BLAS), the manifest's inputs and its note when the vehicle file lies outside the
    mission's folder; ``options`` as :func:`run_fly_job` takes them."""
    t0 = time.perf_counter()
    start_numba_without_scipy()
    timings = {"numba_setup": time.perf_counter() - t0}
    inputs = {
        "mission": str(path),
        "vehicle": mission.vehicle_source,
        "vehicle_path_escapes": mission.vehicle_path_escapes,
    }
    notes = []
    if mission.vehicle_path_escapes:
        notes.append(
            f"vehicle file {mission.vehicle_source} lies outside the mission's folder ('..' or a symlink)"
        )
    return run_fly_job(
        mission, mission_to_dict(mission), inputs, folder, notes=notes, timings=timings, **options
    )
