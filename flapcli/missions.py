"""Flying a mission: the controller it asks for (with what must be identified by flying),
then the flight. The flight floor: it may fly the truth model to identify controller inputs."""

from __future__ import annotations

from collections.abc import Callable

from .control.specs import controller_class
from .mission import Mission
from .sim import FlightResult, simulate


def _phase_wrench(mission: Mission):
    from .identify import phase_wrench_derivative

    return phase_wrench_derivative(mission.vehicle, settings=mission.settings)


#: Quantities a controller spec may ask for (``identify``), measured by flying.
IDENTIFIERS: dict[str, Callable[[Mission], object]] = {"phase_wrench": _phase_wrench}


def build_controller(mission: Mission):
    """The controller a mission asks for (``controller.type``), built from its spec with the
    quantities it needs identified on the mission's own aerodynamic model."""
    spec = mission.controller
    identified = {name: IDENTIFIERS[name](mission) for name in spec.identify}
    return controller_class(spec).from_spec(spec, mission, identified)


def fly(
    mission: Mission,
    progress: Callable[[float], None] | None = None,
    controller=None,
    should_stop: Callable[[], bool] | None = None,
) -> FlightResult:
    """Fly a mission: build its controller, simulate, and attach the controller's summary.

    Parameters
    ----------
    mission : Mission
        From :func:`flapcli.load_mission` (or built in Python).
    progress : callable, optional
        Called with the simulated time (s) as the flight goes.
    controller : optional
        A controller already built for this mission (default: :func:`build_controller`).
    should_stop : callable, optional
        Polled as the flight goes; true ends it as ``interrupted``.

    Returns
    -------
    FlightResult
        With ``controller_summary`` (tracking errors ...) and ``commanded`` filled in;
        ``result.summary()`` gives everything ``flapcli fly --json`` prints.

    Examples
    --------
    >>> from flapcli import fly, load_mission
    >>> result = fly(load_mission("configs/hover_short.yaml"))  # doctest: +SKIP
    >>> result.summary()["status"]  # doctest: +SKIP
    'ok'
    """
    controller = controller or build_controller(mission)
    result = simulate(
        mission.vehicle,
        controller,
        mission.duration,
        mission.initial,
        mission.settings,
        progress,
        should_stop,
    )
    result.controller_summary = dict(controller.summary(result) or {})
    return result
