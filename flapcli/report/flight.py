"""Exporters and figures of :class:`flapcli.sim.FlightResult`."""

from __future__ import annotations

from pathlib import Path

from .io import atomic_savefig, atomic_write_csv, atomic_write_json


def flight_summary(res) -> dict:
    """The JSON object of ``flapcli fly --json`` (:meth:`FlightResult.summary`)."""
    return res.summary()


def write_flight(folder: Path, res, timings: dict | None = None) -> dict:
    """timeseries.csv, controls.csv, summary.json and figures; returns the summary.
    ``timings`` (a dict) receives the seconds spent writing the tables and drawing figures."""
    import time

    t0 = time.perf_counter()
    atomic_write_csv(folder / "timeseries.csv", res.to_pandas())
    atomic_write_csv(folder / "controls.csv", res.controls_to_pandas())
    summary = flight_summary(res)
    atomic_write_json(folder / "summary.json", summary)
    t1 = time.perf_counter()
    from .figures import close
    from .flight_figures import flight_figures

    for name, fig in flight_figures(res):
        atomic_savefig(folder / f"{name}.png", fig)
        close(fig)
    if timings is not None:
        timings.update(writing=t1 - t0, figures=time.perf_counter() - t1)
    return summary
