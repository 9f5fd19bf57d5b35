"""Acceptance (issue 19): the disturbance observer of the wingbeat controller
(``controller.feedback.disturbance_observer``) tells an unknown moment from an unknown force.

A centre of mass moved along body z by dz puts the lift's line of action off it: a pitching
moment of -m g dz about body y and no net force. A steady wind the controller is not told
pushes the vehicle downwind: a force along the wind and only a small moment. Every hover
starts with the suite's asymmetric kick.
"""

import shutil
from dataclasses import replace

import numpy as np
import pytest

from flapcli.config import load_mission
from flapcli.control.sensors import Sensors
from flapcli.environment import Environment
from flapcli.fly_mission import build_controller, fly

from ..conftest import CONFIGS, KICK_YAML


def _mission(tmp_path, observer: bool | None):
    shutil.copy(CONFIGS / "paper_vehicle.yaml", tmp_path / "veh.yaml")
    f = tmp_path / f"hover_{observer}.yaml"
    f.write_text(
        "vehicle: veh.yaml\nduration: 0.4 s\n"
        "waypoints:\n  - {time: 0 s, position: [0, 0, 0]}\n"
        "controller: {type: wingbeat, feedback: {wind_trim: false"
        + ("" if observer is None else f", disturbance_observer: {str(observer).lower()}")
        + "}}\n"
        f"{KICK_YAML}"
    )
    return load_mission(f)


def _fly(mission, flown):
    ctl = build_controller(mission)  # designed for the paper vehicle in still air
    res = fly(flown, controller=ctl)
    return ctl, res.to_dict()


def test_a_centre_of_mass_offset_is_read_as_its_moment(tmp_path):
    m = _mission(tmp_path, True)
    dz = 0.2e-3
    v = m.vehicle
    ctl, s = _fly(m, replace(m, vehicle=replace(v, cg=(0.0, 0.0, dz))))
    expected = -v.mass * v.gravity * dz  # the weight's lever arm about the moved centre of mass
    # 5 %: the lift acts along the wings' span, not through the roots alone, and the wings'
    # drag has a moment of its own about the moved centre; a force read as a moment (or the
    # reverse) would be off by far more
    assert ctl.moment_estimate[1] == pytest.approx(expected, rel=0.05)
    assert abs(ctl.moment_estimate[0]) < 0.1 * abs(expected)
    assert np.linalg.norm(ctl.force_estimate) < 0.02 * v.weight
    _, off = _fly(_mission(tmp_path, False), replace(m, vehicle=replace(v, cg=(0.0, 0.0, dz))))
    assert s["max_attitude_error_deg"] < 0.7 * off["max_attitude_error_deg"]


def test_an_unknown_wind_is_read_as_a_force_and_leaned_against(tmp_path):
    m = _mission(tmp_path, True)
    windy = replace(m, environment=Environment(wind=(0.0, 0.3, 0.0)))
    ctl, s = _fly(m, windy)
    F = ctl.force_estimate
    assert F[1] > 0.02 * m.vehicle.weight  # downwind (+Y)
    assert abs(F[2]) < 0.2 * F[1] and abs(F[0]) < 0.5 * F[1]
    # the attitude error is measured against the leaning reference: below what an upright
    # reference reads
    still = _mission(tmp_path, False)
    _, off = _fly(still, replace(still, environment=windy.environment))
    assert s["status"] == "ok"
    assert s["max_attitude_error_deg"] < off["max_attitude_error_deg"]


def test_the_moment_estimate_about_z_holds_still_behind_noisy_sensors(tmp_path):
    """Behind issue 19's sensor noise (0.1 mm, 0.2 deg, 5 deg/s) a hover of the paper vehicle,
    which has no moment about z to find, keeps the phase-reference offset of its moment
    estimate small and nearly still: the noise does not walk it towards the 0.19 rad that a left
    wing 3 % short in chord needs, nor jitter it from one wingbeat to the next (the earlier
    estimator, a share of up to a half of each residual, made the differential frequency jitter
    past the limit-cycle check)."""
    m = _mission(tmp_path, None)
    m = replace(
        m,
        duration=1.0,
        sensors=Sensors(
            position_noise=0.1e-3, attitude_noise=np.radians(0.2), rate_noise=np.radians(5.0), seed=1
        ),
    )
    ctl = build_controller(m)  # reads through the sensors (SensedController), observer on by default
    assert ctl.observer
    offsets = []
    inner = ctl.inner
    command = inner.command

    def logged(ctx):  # the offset after each wingbeat's observer step (one force_log entry each)
        n = len(inner.force_log)
        out = command(ctx)
        if len(inner.force_log) > n:
            offsets.append(inner.theta_dist)
        return out

    inner.command = logged
    s = fly(m, controller=ctl).to_dict()
    assert s["status"] == "ok", s["warnings"]
    th = np.array(offsets)
    # One reading's rate noise (5 deg/s) through the first residual, taken whole, moves the
    # offset by 0.025 rad (one standard deviation, for the paper vehicle's observer): the offset
    # stays within three of them, and the noise does not walk it further. Each later wingbeat
    # adds 0.05 of a residual, about 0.0012 rad of noise: the steps stay within twice that,
    # a hundredth of the 0.19 rad the chord case needs.
    assert np.max(np.abs(th)) < 3 * 0.025
    assert np.max(np.abs(th[len(th) // 2 :])) < 0.025
    assert np.sqrt(np.mean(np.diff(th[2:]) ** 2)) < 2 * 0.0012
