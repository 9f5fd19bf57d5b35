"""Misuse of the Python API (issue 22): each bad argument raises TypeError or ValueError
naming it, before anything is computed; none returns a result."""

import dataclasses
import math

import pytest

from flapcli.control.open_loop import OpenLoop
from flapcli.mission import InitialConditions, SimulationSettings
from flapcli.sim import simulate
from flapcli.vehicle import paper_vehicle


def _hover(v):
    from flapcli.aero.quasi_steady import hover_frequency

    w0 = hover_frequency(v)
    return OpenLoop((w0,), (w0,))


V = paper_vehicle()


@pytest.mark.parametrize(
    "kwargs, error, words",
    [
        ({"duration": math.nan}, ValueError, "duration"),
        ({"duration": -1.0}, ValueError, "duration"),
        ({"duration": 0.0}, ValueError, "duration"),
        ({"duration": math.inf}, ValueError, "duration"),
        ({"duration": 1e6}, ValueError, "duration"),
        ({"duration": "1 s"}, TypeError, "duration"),
        ({"duration": True}, TypeError, "duration"),
        ({"initial": InitialConditions(position=(1.0,))}, ValueError, "initial.position"),
        ({"initial": InitialConditions(velocity=(0.0, math.nan, 0.0))}, ValueError, "initial.velocity"),
        ({"initial": InitialConditions(rates=("a", "b", "c"))}, (TypeError, ValueError), "initial.rates"),
        ({"initial": (0.0, 0.0, 0.0)}, TypeError, "initial"),
        ({"settings": SimulationSettings(blade_elements=12.0)}, TypeError, "blade_elements"),
        ({"settings": SimulationSettings(blade_elements=1)}, ValueError, "blade_elements"),
        ({"settings": SimulationSettings(steps_per_cycle=0)}, ValueError, "steps_per_cycle"),
        ({"settings": {"model": "truth"}}, TypeError, "settings"),
        ({"vehicle": dataclasses.replace(V, mass=-90e-6)}, ValueError, "vehicle.mass"),
        ({"vehicle": dataclasses.replace(V, mass=math.nan)}, ValueError, "vehicle.mass"),
        ({"vehicle": dataclasses.replace(V, gravity=0.0)}, ValueError, "vehicle.gravity"),
        ({"vehicle": "paper.yaml"}, TypeError, "vehicle"),
    ],
)
def test_simulate_refuses_bad_arguments_naming_them(kwargs, error, words):
    args = {"vehicle": V, "duration": 0.01, **kwargs}
    v = args.pop("vehicle")
    ctrl = _hover(V)
    with pytest.raises(error, match=words.replace(".", r"\.")):
        simulate(v, ctrl, **args)
