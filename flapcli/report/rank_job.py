"""``flapcli rank`` as a job: the vehicle, the run folder, the rank analysis, the outputs.

:func:`vehicle_run` holds the first steps ``rank`` and ``derivatives`` share (load the vehicle,
choose and lock the folder, start the manifest).
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .. import analysis  # rank_analysis looked up on call (a test replaces it)
from ..config import load_vehicle, vehicle_to_dict
from .io import plan_output, run_folder
from .rank import write_rank


@contextlib.contextmanager
def vehicle_run(path: Path, out: Path | None, command: str, force: bool, inputs: dict):
    """Load the vehicle file, choose and lock the output folder and start the manifest; yields
    (vehicle, folder, manifest)."""
    veh = load_vehicle(path)
    folder = plan_output(out, command, veh.name, force=force)
    config = {"vehicle": vehicle_to_dict(veh)}
    with run_folder(
        folder, command, config, force=force, inputs={"vehicle": str(path), **inputs}
    ) as manifest:
        yield veh, folder, manifest


@dataclass
class RankOutcome:
    """What ``flapcli rank`` computed and wrote (``summary``: its ``--json``)."""

    vehicle: Any
    folder: Path
    result: Any
    summary: dict


def run_rank_job(
    path: Path,
    out: Path | None,
    *,
    scheme: str,
    timing: str,
    rtol: float,
    force: bool,
    formats: tuple[str, ...],
) -> RankOutcome:
    """Ranks, conditions and controllability of ``scheme`` (or ``all``) for the vehicle file at
    ``path``, written to a run folder: rank.csv, summary.json, the singular_values figure(s)."""
    inputs = {"scheme": scheme, "timing": timing, "rtol": rtol}
    with vehicle_run(path, out, "rank", force, inputs) as (veh, folder, manifest):
        schemes = tuple(analysis.SCHEMES) if scheme == "all" else (scheme,)
        res = analysis.rank_analysis(veh, schemes, rtol=rtol, timing=timing)
        summary = write_rank(folder, res, formats)
        manifest.finish("complete")
    return RankOutcome(veh, folder, res, summary)
