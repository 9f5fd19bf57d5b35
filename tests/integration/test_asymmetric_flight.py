"""Asymmetric vehicles in flight (issue 19 item 2): the truth model with each wing's own
planform and root, and the per-wingbeat controller trimmed with differential inputs."""

import math
from dataclasses import replace

import numpy as np

from flapcli.aero.quasi_steady import hover_frequency
from flapcli.config import load_mission
from flapcli.control.open_loop import OpenLoop
from flapcli.control.wingbeat import attitude_error
from flapcli.fly_mission import build_controller, fly
from flapcli.sim import InitialConditions, simulate
from flapcli.vehicle import WingOverride

from ..conftest import CONFIGS

KICK = InitialConditions(attitude_deg=(0.4, 0.3, -0.5), rates=(0.5, -0.3, 0.4))  # asymmetric


def test_left_wing_spelled_out_as_the_mirror_flies_the_same(paper):
    """A truth-model flight (open loop, asymmetric kick) of the vehicle with wing_left equal to
    wing, the mirrored left root and cg 0 is the symmetric vehicle's, bit for bit: the kernels
    get the same numbers per wing."""
    w = paper.wing
    m = paper.replace(
        wing_left=WingOverride(chord=w.chord, taper_start=w.taper_start, length=w.length, alpha=w.alpha),
        wing_root_left=(paper.wing_root[0], -paper.wing_root[1], paper.wing_root[2]),
        cg=(0.0, 0.0, 0.0),
    )
    w0 = hover_frequency(paper)
    dur = 4 * 2 * math.pi / w0
    a = simulate(paper, OpenLoop((w0 + 3.0,), (w0 - 2.0,), (5.0,), (-4.0,), (0.02,), (-0.01,)), dur, KICK)
    b = simulate(m, OpenLoop((w0 + 3.0,), (w0 - 2.0,), (5.0,), (-4.0,), (0.02,), (-0.01,)), dur, KICK)
    np.testing.assert_array_equal(a.states, b.states)


def test_cg_offset_along_z_hovers_on_the_truth_model(paper):
    """CG 0.2 mm along body z: the trim holds the pitching moment (-cg.z m g) with a bias of
    1.45 deg per wing, and the per-wingbeat controller holds the kicked hover."""
    mission = load_mission(CONFIGS / "hover_short.yaml")
    v = paper.replace(name="cg-z", cg=(0.0, 0.0, 0.2e-3))
    res = fly(replace(mission, vehicle=v, duration=0.5, initial=KICK))
    s = res.to_dict()
    assert s["status"] == "ok", s["warnings"]
    assert s["max_position_error_m"] < 1e-3  # the mission allows 10 mm
    assert s["max_attitude_error_deg"] < 1.0  # the kick itself is 0.7 deg


def test_unequal_wings_hover_kicked_on_the_truth_model(paper):
    """Left chord -3 % and CG 0.2 mm along z. The closed-form trim flaps the left wing 11.6 rad/s
    faster (the closed forms' only persistent moment about body z); the controller holds the
    wings instead at their mean frequency and at the phase whose yaw moment (identified on the
    truth model) does that job, so that they do not slip through antiphase. The kicked hover
    is ok within the mission's tolerances (10 mm, 5 deg)."""
    mission = load_mission(CONFIGS / "hover_short.yaml")
    v = paper.replace(name="asym", wing_left=WingOverride(chord=3.88e-3), cg=(0.0, 0.0, 0.2e-3))
    res = fly(replace(mission, vehicle=v, duration=0.6, initial=KICK))
    s = res.to_dict()
    assert s["status"] == "ok", s["warnings"]
    assert s["max_position_error_m"] < 10e-3
    assert s["max_attitude_error_deg"] < 5.0
    ctl_phase = [c for c in res.cycles if c.side == 1]
    assert len(ctl_phase) > 60  # the whole 0.6 s flown


def test_nominal_design_integrates_out_an_unknown_heading_moment(paper):
    """The controller designed for the symmetric paper vehicle flies one whose left chord is
    3 % short. The wings settle at the phase whose yaw moment holds the unequal lift, and that
    leaves a steady moment about body x (the heading) no trim of the design vehicle contains:
    without heading integral action on the nominal design the cycle-mean heading error settled
    at 7.8 deg (paper mission, before). With it, the error is integrated out: after 1.2 s (the
    integral's time is 0.5 x 45 ms, about 27 such times) the cycle-mean error about body x is
    below 1 deg: the design for a symmetric vehicle integrates only the error beyond 0.5 deg,
    and the rest of the tolerance is room for what the transient has not settled yet (the
    wingbeat rocking averages out in the cycle mean)."""
    mission = load_mission(CONFIGS / "hover_short.yaml")
    flown = paper.replace(name="short-left-chord", wing_left=WingOverride(chord=3.88e-3))
    m = replace(mission, vehicle=flown, duration=1.5, initial=KICK)
    m = replace(m, controller=replace(m.controller, design_vehicle=paper))
    controller = build_controller(m)
    assert controller.vehicle.symmetric  # designed for the paper vehicle, not the flown one
    res = fly(m, controller=controller)
    ref = controller.reference
    late = [c for c in res.cycles if c.side == 1 and c.mean_state is not None and c.t_start > 1.2]
    assert len(late) > 20
    for c in late:
        q = c.mean_state[6:10] / np.linalg.norm(c.mean_state[6:10])
        e = attitude_error(q, ref(c.t_start + 0.5 * c.period)[3])
        assert abs(math.degrees(e[0])) < 1.0
