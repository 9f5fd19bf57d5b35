"""Flying a mission: the controller it asks for (with what must be identified by flying),
then the flight. The flight floor: it may fly the truth model to identify controller inputs."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

from .control.health import assess
from .control.sensors import SensedController
from .control.specs import controller_builder
from .mission import Mission
from .sim import FlightResult, simulate


def _check_mission(mission) -> None:
    """A mission argument, its vehicle included: TypeError or ValueError naming the field."""
    from . import checks
    from .vehicle import Vehicle

    if not isinstance(mission, Mission):
        checks.spec_argument(mission, Mission, "mission", checks.MISSION_HINT)  # the TypeError
    checks.spec_argument(mission.vehicle, Vehicle, "mission.vehicle")  # first: the mission's checks use it
    checks.spec_argument(mission, Mission, "mission")


def build_controller(mission: Mission):
    """The controller a mission asks for (``controller.type``), built by its spec's builder:
    the wingbeat controller is designed on ``controller.design_model``, with the flown model
    identified by flying it on its periodic orbit (:func:`flapcli.identify.design_wingbeat`).

    With ``controller.design_vehicle`` the controller is designed for that vehicle (its gains,
    trim, allocation and identification flights), not for the mission's vehicle, which is the
    one flown: a controller designed for the nominal vehicle flying a real one. With
    ``sensors:`` the controller reads the state through them
    (:class:`flapcli.control.sensors.SensedController`)."""
    _check_mission(mission)
    spec = mission.controller
    design_vehicle = getattr(spec, "design_vehicle", None)
    design_mission = mission if design_vehicle is None else replace(mission, vehicle=design_vehicle)
    controller = controller_builder(spec)(spec, design_mission)
    if mission.sensors is not None:
        controller = SensedController(controller, mission.sensors)
    return controller


def fly(
    mission: Mission,
    progress: Callable[[float], None] | None = None,
    controller=None,
    should_stop: Callable[[], bool] | None = None,
    sink: Callable | None = None,
    keep_every: int = 1,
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
    sink : callable, optional
        Receives the recorded rows in chunks as the flight goes (a long flight streams them
        to disk: :class:`flapcli.sim.Recorder`).
    keep_every : int
        With a sink, the result keeps every n-th recorded row (and the last).

    Returns
    -------
    FlightResult
        With ``controller_summary`` (tracking errors ...) and ``commanded`` filled in, and the
        flight assessed (:func:`flapcli.control.health.assess`): ``status`` ``degraded`` with
        one ``warnings`` line per cause when it finished but limit-cycled, sat at a limit, or
        tracked worse than the mission allows; ``result.to_dict()`` gives what
        ``flapcli fly --json`` prints (less the power), ``result.summary()`` a few lines of text.

    Examples
    --------
    >>> from flapcli import fly, load_mission
    >>> result = fly(load_mission("configs/hover_short.yaml"))  # doctest: +SKIP
    >>> result.to_dict()["status"]  # doctest: +SKIP
    'ok'
    """
    _check_mission(mission)
    controller = controller or build_controller(mission)
    result = simulate(
        mission.vehicle,
        controller,
        mission.duration,
        mission.initial,
        mission.settings,
        progress,
        should_stop,
        sink=sink,
        keep_every=keep_every,
        environment=mission.environment,
    )
    summary = dict(controller.summary(result) or {})
    health = assess(result, summary)
    result.status = health.pop("status")
    result.warnings = health.pop("warnings")
    result.controller_summary = {**summary, **health}
    if isinstance(controller, SensedController):
        result.extra_summary["sensors"] = controller.sensors_summary()
    result.mission = mission
    return result
