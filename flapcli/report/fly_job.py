"""A flight as a job on disk: the run folder, the controller design, the flight, the outputs.

The CLI hands a loaded mission and a folder to :func:`run_fly_job`. A stop request (Ctrl-C,
SIGTERM) during the flight ends it as ``interrupted`` with its partial history written; one
that arrives while a finished flight is being written does not cut the writing short (the
outcome says it arrived). The manifest is closed on every path.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from ..errors import StopFlag
from .io import run_folder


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
) -> FlightOutcome:
    """Design the controller, fly the mission and write its outputs into ``folder``."""
    from ..missions import build_controller, fly
    from .flight import flight_power_summary, write_flight

    stop = stop if stop is not None else StopFlag()
    with run_folder(folder, "fly", resolved, force=force, inputs=inputs, notes=notes) as manifest:
        t0 = time.perf_counter()
        _stage(manifest, "designing the controller")
        try:
            controller = build_controller(mission)
        except KeyboardInterrupt:  # a second Ctrl-C, or the identification flights were stopped
            stop.set(stop.signal or 2)
            controller = None
        manifest.data["timings_s"]["controller_design"] = time.perf_counter() - t0
        if stop:
            manifest.finish("interrupted", partial=True, reason="interrupted before the flight began")
            return FlightOutcome(
                "not_started", folder, None, {"status": "interrupted", "out_dir": str(folder)}
            )
        _stage(manifest, "flying")
        res = fly(mission, progress=progress, controller=controller, should_stop=stop)
        _stage(manifest, "writing")
        stopped_in_flight = res.status == "interrupted"
        manifest.data["timings_s"]["flight_loop"] = res.wall_time
        manifest.data["timings_s"].update({f"flight_{k}": v for k, v in res.timings.items()})
        t1 = time.perf_counter()
        power = flight_power_summary(mission.vehicle, res)
        manifest.data["timings_s"]["aero_power"] = time.perf_counter() - t1
        summary = write_flight(folder, res, manifest.data["timings_s"], power, mission, formats)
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
