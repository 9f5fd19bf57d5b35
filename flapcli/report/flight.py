"""Exporters and figures of :class:`flapcli.sim.FlightResult`."""

from __future__ import annotations

from pathlib import Path

from ..aero.models import AERO_MODELS
from .flight_names import FLIGHT_FIGURE_NAMES, figure_groups  # noqa: F401 - named here too
from .io import atomic_savefig, atomic_write_json, atomic_write_records
from .tables import TABLE_FORMATS, records_to_columns, table_writer, write_table


def flight_output_names(table_format: str = "csv", formats: tuple[str, ...] = ("png",)) -> str:
    """The files a flight's folder receives, as one line (``timeseries.csv, controls.csv, ...``)."""
    suffix = TABLE_FORMATS[table_format]
    files = f"timeseries{suffix}, controls{suffix}, summary.json, columns.json, manifest.json"
    if not formats:
        return files + " (no figures)"
    return f"{files} and the figures {', '.join(FLIGHT_FIGURE_NAMES)} ({'/'.join(formats)})"


def flight_summary(res, power: dict | None = None) -> dict:
    """The JSON object of ``flapcli fly --json`` (:meth:`FlightResult.to_dict`), with the
    flight's aerodynamic power (:func:`flight_power_summary`) when given."""
    out = res.to_dict()
    if power:
        out.update(power)
    return out


def flight_power_summary(vehicle, res) -> dict:
    """The flight's mean aerodynamic power and energy by the reference model (truth):
    ``mean_aero_power_W`` (what the flapping supplies on average), ``aero_energy_J``,
    ``mean_aero_power_into_air_W``, ``aero_power_model`` and ``aero_power_integration``. A
    truth-model flight integrated them in its loop (:attr:`FlightResult.aero_energy`); for a
    flight on another model they are computed after the fact along the flown strokes and body
    motion (:func:`flapcli.power.flight_power`), and a note says so."""
    if not res.simulated_time > 0 or not res.cycles:
        return {}
    T = float(res.simulated_time)
    if res.aero_energy is not None:
        energy, air = (float(e) for e in res.aero_energy)
        how = "in the flight loop, at its RK4 stages"
    else:
        from ..power import flight_power

        fp = flight_power(vehicle, res)
        energy, air = fp.energy_J, fp.mean_air_power_W * T
        how = "after the flight, Gauss quadrature along the recorded strokes and body motion"
    reference = next(name for name, m in AERO_MODELS.items() if m.reference)
    out = {
        "mean_aero_power_W": energy / T,
        "aero_energy_J": energy,
        "mean_aero_power_into_air_W": air / T,
        "aero_power_model": reference,
        "aero_power_integration": how,
    }
    if not AERO_MODELS[res.settings.model].reference:
        out["aero_power_note"] = (
            f"the flight flew the {res.settings.model} model; its power is the {reference} model's "
            "(blade elements) along the flown strokes and body motion"
        )
    return out


def write_flight_tables(folder: Path, res, table_format: str = "csv", history: bool = True) -> None:
    """``timeseries`` and ``controls`` tables (CSV or Parquet) of a flight; ``history`` False
    when the time history was already streamed to its file as the flight went
    (:func:`history_sink`)."""
    suffix = TABLE_FORMATS[table_format]
    if history:
        write_table(folder / f"timeseries{suffix}", res.history_columns(), table_format)
    records = res.controls_records()
    if table_format == "csv":
        atomic_write_records(folder / "controls.csv", records)
    else:
        write_table(folder / "controls.parquet", records_to_columns(records), table_format)


def history_sink(
    path: Path, table_format: str, controller=None, partial: bool = True, fork: bool | None = None
):
    """A table writer for ``timeseries`` (:func:`~flapcli.report.tables.table_writer`: with
    ``fork``, by default where a fork is safe, a forked process formats and writes the rows
    beside the flight), and the sink that hands it the flight loop's recorded rows (the
    commanded flight beside them, when ``controller`` has ``commanded``), chunk by chunk as the
    flight goes. ``partial``: the file is written as ``<name>.partial`` until committed (kept
    if the run fails), else hidden."""
    from ..sim import rows_to_columns

    writer = table_writer(path, table_format, partial=partial, fork=fork)
    commanded = getattr(controller, "commanded", None)
    measured = getattr(controller, "measured", None)  # behind sensors: what it read

    def sink(rows) -> None:
        cols = rows_to_columns(rows)
        if commanded is not None:
            cols.update(commanded(rows[:, 0]))
        if measured is not None:
            cols.update(measured(rows[:, 0]))
        writer.write(cols)

    return writer, sink


def figure_data(res, mission=None):
    """What the flight figures draw (:func:`flapcli.flightdata.flight_data`), its time histories
    reduced to their envelope (:meth:`~flapcli.flightdata.FlightData.decimated`)."""
    from ..flightdata import flight_data

    return flight_data(res, mission).decimated()


def draw_flight_figures(
    folder: Path,
    data,
    mission=None,
    formats: tuple[str, ...] = ("png",),
    names: tuple[str, ...] | None = None,
    seconds: dict | None = None,
) -> list[str]:
    """Draw the flight's figures (those in ``names``; default: all) into ``folder`` from
    ``data`` (:func:`figure_data`, or a FlightResult with its mission); returns their names.
    ``seconds`` (a dict) receives, per figure, the seconds spent making it (its artists and
    layout) and saving it (drawing and encoding its files)."""
    import time

    from .figures import close, text_layouts_once
    from .flight_figures import FIGURE_DPI, flight_figures

    drawn = []
    with text_layouts_once() as forget:
        figures = flight_figures(data, mission, names)
        while True:
            t0 = time.perf_counter()
            made = next(figures, None)
            if made is None:
                break
            name, fig = made
            t1 = time.perf_counter()
            atomic_savefig(folder / f"{name}.png", fig, formats, dpi=FIGURE_DPI, tight=False)
            close(fig)
            forget()
            drawn.append(name)
            if seconds is not None:
                seconds[name] = [t1 - t0, time.perf_counter() - t1]
    return drawn


def write_flight(
    folder: Path,
    res,
    timings: dict | None = None,
    power: dict | None = None,
    mission=None,
    formats: tuple[str, ...] = ("png",),
    table_format: str = "csv",
    history: bool = True,
    figures=None,
    streamed=None,
) -> dict:
    """Tables (:func:`write_flight_tables`), summary.json and figures; returns the summary.

    ``timings`` (a dict) receives the seconds spent writing the tables (``writing``) and on
    the figures (``figures``: drawing them, or waiting for ``figures``, a started
    :class:`~flapcli.report.figure_worker.FigureWorker` that draws them in parallel with the
    tables); ``power`` (:func:`flight_power_summary`) joins the summary; ``mission`` gives the
    figures their name and waypoints; ``formats`` the figure formats; ``streamed``: the writer
    the history streamed into during the flight (:func:`history_sink`), committed here after
    the other tables, while the figures are drawn.
    """
    import time

    t0 = time.perf_counter()
    data = figure_data(res, mission) if formats else None
    if timings is not None:
        timings["figure_data"] = time.perf_counter() - t0
    submitted = time.time()
    drawing = figures is not None and figures.submit(folder, data, None, formats)
    try:
        write_flight_tables(folder, res, table_format, history)
        summary = flight_summary(res, power)
        atomic_write_json(folder / "summary.json", summary)
        if streamed is not None:
            streamed.commit()
    except BaseException:
        if drawing:
            figures.cancel()
        raise
    t1 = time.perf_counter()
    each: dict = {}
    if drawing:
        report = figures.wait()
        each = report.get("each") or {}
        if timings is not None:
            timings["figures_drawing"] = report.get("seconds")
            if report.get("ready"):  # the figure processes' start-up against the flight's end
                timings["figures_ready_before_data"] = submitted - report["ready"]
                timings["figures_import"] = report["import"]
                timings["figures_prepare"] = report["prepare"]
    elif formats:
        draw_flight_figures(folder, data, None, formats, seconds=each)
    if timings is not None:
        for name, (make, save) in each.items():
            timings[f"figure_{name}_make"] = make
            timings[f"figure_{name}_save"] = save
    if timings is not None:
        timings.update(writing=t1 - t0, figures=time.perf_counter() - t1)
    return summary
