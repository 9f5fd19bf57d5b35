"""The names of the figures every flight draws and how they are shared out among figure
processes: a module of its own, importing nothing, so that listing them and starting the
children that draw them (:mod:`flapcli.report.figure_worker`) loads neither matplotlib nor
numpy, and :mod:`flapcli.report.flight` names them without importing the worker."""

from __future__ import annotations

#: the figures every flight draws (:data:`flapcli.report.flight_figures.FIGURES`, named here
#: so that listing them, and starting the children that draw them, imports neither matplotlib
#: nor numpy)
FLIGHT_FIGURE_NAMES = ("trajectory", "position", "attitude", "controls", "wing_forces")
#: relative cost of drawing each (measured on the paper mission), to share them out
_FIGURE_COST = {"trajectory": 0.38, "position": 0.36, "attitude": 0.33, "controls": 0.5, "wing_forces": 0.5}


def figure_groups(n: int) -> tuple[tuple[str, ...], ...]:
    """The flight figures shared out into ``n`` groups (1 to 5) of nearly equal drawing cost,
    each in the order the figures are listed (largest cost first into the cheapest group)."""
    n = max(1, min(int(n), len(FLIGHT_FIGURE_NAMES)))
    groups: list[list[str]] = [[] for _ in range(n)]
    load = [0.0] * n
    for name in sorted(FLIGHT_FIGURE_NAMES, key=lambda k: -_FIGURE_COST[k]):
        i = load.index(min(load))
        groups[i].append(name)
        load[i] += _FIGURE_COST[name]
    order = {k: i for i, k in enumerate(FLIGHT_FIGURE_NAMES)}
    return tuple(tuple(sorted(g, key=order.__getitem__)) for g in groups)
