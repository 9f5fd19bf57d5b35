"""``flapcli derivatives`` as a job: the vehicle, the run folder, the analyses, the outputs."""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..analysis import input_output_scales
from ..averaging import control_derivatives
from ..control.trim import hover_trim
from ..power import hover_power_report
from .derivatives import derivatives_summary, write_derivatives
from .rank_job import vehicle_run


@dataclass
class DerivativesOutcome:
    """What ``flapcli derivatives`` computed and wrote (``summary``: its ``--json``)."""

    vehicle: Any
    folder: Path
    result: Any
    power: Any
    stability: Any
    scales: Any
    trim: Any
    summary: dict


def run_derivatives_job(
    path: Path, out: Path | None, *, timing: str, stability: bool, force: bool, formats: tuple[str, ...]
) -> DerivativesOutcome:
    """The control derivatives of the vehicle file at ``path`` (and, with ``stability``, the truth
    model's stability derivatives), written to a run folder (``out``, or a new one under
    reports/): derivatives.csv, summary.json, the B_A1 figure(s), stability.csv."""
    with vehicle_run(path, out, "derivatives", force, {"timing": timing}) as (veh, folder, manifest):
        t0 = time.time()
        res = control_derivatives(veh)
        power = hover_power_report(veh)
        stab = None
        if stability:
            from ..stability import stability_derivatives

            stab = stability_derivatives(veh)
        scales = input_output_scales(veh)
        trim = hover_trim(veh)
        manifest.data["timings_s"]["compute"] = time.time() - t0
        write_derivatives(folder, res, timing, stab, scales, power, formats, veh, trim)
        manifest.finish("complete")
    summary = derivatives_summary(res, timing, stab, power, scales, veh, trim)
    return DerivativesOutcome(veh, folder, res, power, stab, scales, trim, summary)
