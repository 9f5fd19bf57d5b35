"""Issue 19 item 5 across the design space: the controller designed on the simplified model
(``design_model: quasi_steady``; ``averaged`` makes the same design) flying the truth model of
every vehicle of the test fleet (tests/acceptance/test_envelope.py: the corners of the design
box, Table 2, issue 10's vehicle and two drawn at random), each hover from the suite's small
asymmetric kick, so that a mirror-symmetric simulation cannot hide an unstable loop.

What the design may use: the simplified model alone (closed forms, and the same model on a free
body: its wing-phase loads and its moment derivatives, flapcli.rocking). The truth model is
identified here only to judge the design (the loop's spectral radius as implemented).

Where it cannot hold: on the rocking corner (41 Hz, 10 mm body, alpha 60 deg) the simplified
model itself rocks the body 15 deg peak to peak within a wingbeat; the design's loop is stable on
the identified truth model, but the flight diverges (docs/guides/controller-design-models.md).
The design says so with a warning, and that flight is not ``ok``.
"""

import copy
import functools
import math
import warnings
from dataclasses import replace

import numpy as np
import pytest

from flapcli.config import load_mission
from flapcli.control.reference import Trajectory
from flapcli.control.wingbeat import DesignModel, WingbeatController
from flapcli.errors import PlausibilityWarning
from flapcli.fly_mission import build_controller
from flapcli.identify import aero_model

from ..conftest import CONFIGS, kicked
from .test_envelope import FLEET, HOVER, _fly, box_vehicle

#: the fleet's vehicle the simplified model cannot be trusted on (it says so itself)
ROCKING = "rocking_corner_41Hz"


@functools.cache
def _simplified(name) -> DesignModel:
    """DesignModel.simplified("quasi_steady") of a fleet vehicle, made once for the module (its
    free-body rocking derivatives cost 0.1-0.2 s); callers take :func:`_simplified_copy`."""
    return DesignModel.simplified("quasi_steady", box_vehicle(name, *FLEET[name]))


def _simplified_copy(name) -> DesignModel:
    return copy.deepcopy(_simplified(name))


def _hover(name, design_model="quasi_steady", duration=3.0):
    base = load_mission(CONFIGS / "hover.yaml")
    spec = replace(base.controller, design_model=design_model)
    v = box_vehicle(name, *FLEET[name])
    return replace(
        base, vehicle=v, waypoints=HOVER, duration=duration, initial=kicked(base.initial), controller=spec
    )


@pytest.mark.parametrize("name", list(FLEET))
def test_the_simplified_design_is_stable_on_every_fleet_vehicle(name):
    """The loop as implemented (one map per wingbeat: the cycle-mean measurement, the
    reconstruction with the design model, the gains, the allocation, the bias delay), designed
    on the simplified model and flown on the truth model identified on its orbit, has a
    spectral radius below 1 (before the free-body moment derivatives and the margins of the
    simplified design: 1.21, 1.59, 1.029 and 1.0038 on the 39, 41, 72 and 229 Hz corners). The
    derived loads are the simplified model's: its vertical and pitch-rate columns (which only
    the flow's angle gives) are zero, whatever the truth model says."""
    m = _hover(name)
    v = m.vehicle
    dm = _simplified_copy(name)  # DesignModel.simplified("quasi_steady", v)
    assert np.all(dm.stability[:3] == 0.0)  # the force rows are left out
    assert np.all(dm.stability[:, 0] == 0.0)  # the velocity normal to the stroke plane
    truth = aero_model(v, m.settings)
    hover = Trajectory(np.zeros(1), np.zeros((1, 3)), np.zeros(1))
    ctl = WingbeatController(v, hover, design_model=dm, plant=truth, design_choice="quasi_steady")
    assert ctl.closed_loop_radius < 1.0
    # the averaged design is the same design (the same closed forms)
    avg = WingbeatController(
        v, hover, design_model=replace(dm, name="averaged"), plant=truth, design_choice="averaged"
    )
    assert np.array_equal(avg.K, ctl.K)


def test_only_the_rocking_corner_rocks_beyond_the_tolerance():
    """The simplified model's own rocking within a wingbeat (peak to peak, the largest axis:
    pitch) is beyond the default rocking tolerance (5 deg) on the rocking corner alone: 14.9
    deg against at most 3.6 deg on the others (the truth model: 17 deg there). Tolerance: the
    threshold itself, with the fleet's values far on either side of it."""
    tol = math.radians(5.0)
    for name in FLEET:
        rock = _simplified_copy(name).rocking  # DesignModel.simplified("quasi_steady", vehicle)
        assert (rock > tol) == (name == ROCKING), (name, math.degrees(rock))


@pytest.mark.slow
@pytest.mark.parametrize("name", [n for n in FLEET if n != ROCKING])
def test_the_simplified_design_hovers_every_fleet_vehicle_from_a_kick(name):
    """3 s of hover from the kick on the truth model, designed on the simplified model: ok
    (within the mission's tolerances, the wings in phase), within 3 mm (the closed-form trim
    misses the lift the truth model's rocking takes on the low-frequency corners, which the
    position integrals then take: 2.1 mm at 39 Hz; the flown design's test allows 2 mm) and
    5 deg; the design warns of nothing."""
    m = _hover(name)
    with warnings.catch_warnings():
        warnings.simplefilter("error", PlausibilityWarning)
        ctl = build_controller(m)
    s = _fly(ctl, m)
    assert s["status"] == "ok", s["warnings"]
    assert s["max_position_error_m"] <= 3e-3
    assert s["max_attitude_error_deg"] <= 5.0
    assert s["max_phase_difference_rad"] <= 0.3


@pytest.mark.slow
def test_the_rocking_corner_is_said_not_to_hold_and_does_not():
    """On the rocking corner the design warns (the simplified model's own rocking, beyond the
    rocking tolerance), and the warning is honest: the 3 s hover is not ok."""
    m = _hover(ROCKING)
    with pytest.warns(PlausibilityWarning, match="rocks this vehicle 14.9 deg peak to peak"):
        ctl = build_controller(m)
    s = _fly(ctl, m)
    assert s["status"] != "ok"
