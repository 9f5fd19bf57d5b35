"""Exporters and figures of :class:`flapcli.sim.FlightResult`."""

from __future__ import annotations

from pathlib import Path

from .io import atomic_savefig, atomic_write_csv, atomic_write_json


def flight_summary(res, power: dict | None = None) -> dict:
    """The JSON object of ``flapcli fly --json`` (:meth:`FlightResult.summary`), with the
    flight's aerodynamic power (:func:`flight_power_summary`) when given."""
    out = res.summary()
    # "cycles_left" reads as "cycles remaining": the same number under a name that says which wing
    out["cycles_right_wing"], out["cycles_left_wing"] = out["cycles"], out["cycles_left"]
    if power:
        out.update(power)
    return out


def flight_power_summary(vehicle, res) -> dict:
    """The flight's mean aerodynamic power and energy by the truth model, after the fact
    (:func:`flapcli.power.flight_power`): ``mean_aero_power_W`` (what the flapping supplies on
    average), ``aero_energy_J``, ``mean_aero_power_into_air_W`` and ``aero_power_model``; a
    note says so when the flight flew another model."""
    from ..power import flight_power

    if not res.simulated_time > 0 or not res.cycles:
        return {}
    fp = flight_power(vehicle, res)
    out = {
        "mean_aero_power_W": fp.mean_power_W,
        "aero_energy_J": fp.energy_J,
        "mean_aero_power_into_air_W": fp.mean_air_power_W,
        "aero_power_model": "truth",
    }
    if res.settings.model != "truth":
        out["aero_power_note"] = (
            f"the flight flew the {res.settings.model} model; its power is the truth model's "
            "(blade elements) along the flown strokes and body motion"
        )
    return out


def write_flight(
    folder: Path,
    res,
    timings: dict | None = None,
    power: dict | None = None,
    mission=None,
    formats: tuple[str, ...] = ("png",),
) -> dict:
    """timeseries.csv, controls.csv, summary.json and figures; returns the summary.
    ``timings`` (a dict) receives the seconds spent writing the tables and drawing figures;
    ``power`` (:func:`flight_power_summary`) joins the summary; ``mission`` gives the figures
    their name, waypoints, limits and the loads' close-up; ``formats`` the figure formats."""
    import time

    t0 = time.perf_counter()
    atomic_write_csv(folder / "timeseries.csv", res.to_pandas())
    atomic_write_csv(folder / "controls.csv", res.controls_to_pandas())
    summary = flight_summary(res, power)
    atomic_write_json(folder / "summary.json", summary)
    t1 = time.perf_counter()
    from .figures import close
    from .flight_figures import flight_figures

    for name, fig in flight_figures(res, mission):
        atomic_savefig(folder / f"{name}.png", fig, formats)
        close(fig)
    if timings is not None:
        timings.update(writing=t1 - t0, figures=time.perf_counter() - t1)
    return summary
