"""The figures of a result, for a notebook: the ones the commands write, drawn by the same code.

Each helper takes a result and returns its figures as a dict, figure name (the file name the
command writes, without its suffix) -> matplotlib Figure. Nothing is written unless ``folder``
is given; then each figure is saved there as ``<name>.png`` (or every format of ``formats``),
as the command saves it. Close figures you no longer need (``matplotlib.pyplot.close``).

=========================  =================================================  ==================
helper                     result                                             the command's
=========================  =================================================  ==================
:func:`derivatives`        :func:`flapcli.control_derivatives`                ``derivatives``
:func:`rank`               :func:`flapcli.rank_analysis`                      ``rank``
:func:`flight`             :func:`flapcli.fly` (or :func:`flapcli.simulate`)  ``fly``
:func:`sweep`              :func:`flapcli.run_sweep`                          ``sweep``
:func:`sobol`              :func:`flapcli.sobol_indices`                      ``sweep`` (sobol)
:func:`optimize`           :func:`flapcli.optimize`                           ``optimize``
=========================  =================================================  ==================

Examples
--------
>>> import flapcli
>>> from flapcli import plot
>>> figs = plot.derivatives(flapcli.control_derivatives(flapcli.paper_vehicle(), numerical=False))
>>> list(figs)
['B_A1']
>>> import matplotlib.pyplot as plt
>>> plt.close("all")
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path
from typing import Any

from .averaging import DEFAULT_TIMING, Timing


def _pyplot() -> None:
    """Import pyplot under the user's backend (a notebook's inline one) before flapcli's
    figure code would choose Agg; an unusable ``MPLBACKEND`` leaves the choice to it."""
    try:
        import matplotlib.pyplot  # noqa: F401
    except (ImportError, ValueError):
        pass


def _collect(named: Iterable[tuple[str, Any]], folder, formats, tight: bool = True) -> dict[str, Any]:
    """The (name, figure) pairs as a dict, each saved into ``folder`` when one is given."""
    figs = {name: fig for name, fig in named if fig is not None}
    if folder is not None:
        from .report.io import atomic_savefig

        folder = Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        for name, fig in figs.items():
            atomic_savefig(folder / f"{name}.png", fig, formats, tight=tight)
    return figs


def derivatives(
    result, timing: Timing = DEFAULT_TIMING, *, folder=None, formats: tuple[str, ...] = ("png",)
) -> dict[str, Any]:
    """``B_A1``: the heat maps of B_A1 and B_A2 that ``flapcli derivatives`` draws, each entry
    coloured by the share of its output's scale the input's admissible range produces.

    ``result`` is a :class:`~flapcli.averaging.DerivativesResult` of
    :func:`~flapcli.averaging.control_derivatives` (it carries the vehicle whose input ranges
    scale the entries)."""
    _pyplot()
    from .analysis import input_output_scales
    from .report.derivatives import derivatives_figure

    if result.vehicle is None:
        raise ValueError(
            "the result carries no vehicle: compute it with flapcli.control_derivatives(vehicle)"
        )
    fig = derivatives_figure(result, timing, input_output_scales(result.vehicle))
    return _collect([("B_A1", fig)], folder, formats)


def rank(result, *, folder=None, formats: tuple[str, ...] = ("png",)) -> dict[str, Any]:
    """``singular_values``: what ``flapcli rank`` draws (the scaled singular values per scheme
    and the attainable wrench about hover) for a :class:`~flapcli.analysis.RankResult`."""
    _pyplot()
    from .report.rank import singular_value_figure

    return _collect([("singular_values", singular_value_figure(result))], folder, formats)


def flight(
    result,
    mission=None,
    *,
    names: tuple[str, ...] | None = None,
    folder=None,
    formats: tuple[str, ...] = ("png",),
) -> dict[str, Any]:
    """The five figures of ``flapcli fly`` (``trajectory``, ``position``, ``attitude``,
    ``controls``, ``wing_forces``; or those in ``names``) of a
    :class:`~flapcli.sim.FlightResult`.

    ``mission`` (default: the one :func:`flapcli.fly` flew, ``result.mission``) gives the
    figures their title, waypoints, actuator limits and the loads' close-up."""
    _pyplot()
    from .report.flight import figure_data
    from .report.flight_figures import flight_figures

    data = figure_data(result, mission if mission is not None else getattr(result, "mission", None))
    return _collect(flight_figures(data, None, names), folder, formats, tight=False)


def sweep(result, *, folder=None, formats: tuple[str, ...] = ("png",)) -> dict[str, Any]:
    """The figures ``flapcli sweep`` draws of a :class:`~flapcli.study.sweep.SweepResult`
    (:func:`flapcli.run_sweep`): by design, histograms, correlations and scatter plots of a
    sampled sweep, line plots or heat maps of a grid, and for a sobol sweep the metrics against
    each parameter with the Sobol' indices' figures (:func:`sobol`)."""
    _pyplot()
    from .report.sweep import sweep_figures

    figs = _collect(sweep_figures(result.table, result.spec, result.statistics), folder, formats)
    sensitivity = result.sensitivity()
    if sensitivity is not None:
        figs.update(sobol(sensitivity, folder=folder, formats=formats))
    return figs


def sobol(result, *, folder=None, formats: tuple[str, ...] = ("png",)) -> dict[str, Any]:
    """``sensitivity_bars`` (first-order and total indices with their intervals) and
    ``sensitivity_total`` (every metric's total indices) of a
    :class:`~flapcli.study.sensitivity.SobolResult`: what a sobol sweep draws. A figure with
    nothing to draw (every metric constant) is left out."""
    _pyplot()
    from .report.sensitivity import sobol_bar_chart, sobol_heatmap

    pairs = [("sensitivity_bars", sobol_bar_chart(result)), ("sensitivity_total", sobol_heatmap(result))]
    return _collect(pairs, folder, formats)


def optimize(result, *, folder=None, formats: tuple[str, ...] = ("png",)) -> dict[str, Any]:
    """``convergence``, ``landscape`` and ``pareto`` (those the result supports) of an
    :class:`~flapcli.study.optimize.OptimizeResult`: what ``flapcli optimize`` draws."""
    _pyplot()
    from .report.optimize import optimize_figures

    return _collect(optimize_figures(result), folder, formats)
