"""Exporters and figures of :class:`flapcli.sim.FlightResult`."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .io import atomic_savefig, atomic_write_csv, atomic_write_json


def flight_summary(res, extra: dict | None = None) -> dict:
    """The JSON object of ``flapcli fly --json``."""
    pos = res.position[-1]
    out = {
        "status": res.status,
        "reason": res.reason,
        "partial": res.partial,
        "model": res.settings.model,
        "simulated_time_s": res.simulated_time,
        "wall_time_s": res.wall_time,
        "real_time_factor": res.simulated_time / res.wall_time if res.wall_time > 0 else None,
        "cycles": res.n_cycles(),
        "cycles_left": res.n_cycles(-1),
        "final_position_m": pos,
        "final_attitude_deg": np.rad2deg(res.euler[-1]),
        "max_abs_bias_deg": max((abs(math.degrees(c["eta"])) for c in res.cycles), default=0.0),
    }
    if extra:
        out.update(extra)
    return out


def write_flight(folder: Path, res, extra: dict | None = None) -> dict:
    """timeseries.csv, controls.csv, summary.json and figures; returns the summary."""
    from .figures import close
    from .flight_figures import flight_figures

    atomic_write_csv(folder / "timeseries.csv", res.to_pandas())
    atomic_write_csv(folder / "controls.csv", res.controls_to_pandas())
    summary = flight_summary(res, extra)
    atomic_write_json(folder / "summary.json", summary)
    for name, fig in flight_figures(res):
        atomic_savefig(folder / f"{name}.png", fig)
        close(fig)
    return summary
