"""Exporters and figures of :class:`flapcli.sim.FlightResult`."""

from __future__ import annotations

from pathlib import Path

from .io import atomic_savefig, atomic_write_csv, atomic_write_json


def flight_summary(res) -> dict:
    """The JSON object of ``flapcli fly --json`` (:meth:`FlightResult.summary`)."""
    return res.summary()


def write_flight(folder: Path, res) -> dict:
    """timeseries.csv, controls.csv, summary.json and figures; returns the summary."""
    from .figures import close
    from .flight_figures import flight_figures

    atomic_write_csv(folder / "timeseries.csv", res.to_pandas())
    atomic_write_csv(folder / "controls.csv", res.controls_to_pandas())
    summary = flight_summary(res)
    atomic_write_json(folder / "summary.json", summary)
    for name, fig in flight_figures(res):
        atomic_savefig(folder / f"{name}.png", fig)
        close(fig)
    return summary
