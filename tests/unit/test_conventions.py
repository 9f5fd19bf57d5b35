"""The conventions the vehicles-and-missions guide writes down (frames, Z-Y-X Euler angles,
heading) are the code's, and its mission example's heading does what its comment says."""

import math
import re

import numpy as np
import pytest

from flapcli.config import make_mission
from flapcli.control.reference import Trajectory
from flapcli.dynamics import quat_from_euler, quat_to_matrix
from flapcli.mission import Waypoint

from ..conftest import CONFIGS, ROOT

README = (ROOT / "docs" / "guides" / "vehicles-and-missions.md").read_text()  # the conventions
AXES = {"X": 0, "Y": 1, "Z": 2}


def _unit(sign: str, axis: str) -> np.ndarray:
    v = np.zeros(3)
    v[AXES[axis]] = 1.0 if sign == "+" else -1.0
    return v


def _body_z(heading_rad: float) -> np.ndarray:
    return quat_to_matrix(quat_from_euler(heading_rad, 0.0, 0.0)) @ np.array([0.0, 0.0, 1.0])


def _example():
    """The guide's mission example's leg and the heading its comment gives, with the direction
    the comment says it faces."""
    line = next(ln for ln in README.splitlines() if "`heading:" in ln and "faces" in ln and "position:" in ln)
    pos = re.search(r"position: \[([^\]]*)\]", line).group(1)
    target = np.array([float(x.split()[0]) for x in pos.split(",")]) * 1e-3
    m = re.search(r"`heading: (-?\d+(?:\.\d+)?) deg` \(faces ([+-])([XYZ])\)", line)
    assert m, line
    return target, math.radians(float(m.group(1))), _unit(m.group(2), m.group(3))


def test_the_example_heading_faces_where_its_comment_says():
    target, heading, faces = _example()
    assert np.allclose(_body_z(heading), faces, atol=1e-12)
    # and it is the heading flapcli chooses by itself for that leg
    auto = Trajectory.from_waypoints([Waypoint(0.0, (0.0, 0.0, 0.0)), Waypoint(3.0, tuple(target))])
    assert math.isclose(auto.headings[1], heading, abs_tol=1e-12)


def test_the_example_leg_is_flown_facing_forward():
    """Flown with the guide's heading: at the end of the leg body z points along the leg, and
    all the way the vehicle moves along +body z (forward), not backwards."""
    from flapcli.fly_mission import fly

    target, heading, faces = _example()
    deg = math.degrees(heading)
    m = make_mission(
        {
            "vehicle": "paper_vehicle.yaml",
            "duration": "3.2 s",
            "waypoints": [
                {"time": "0 s", "position": [0, 0, 0]},
                {"time": "3 s", "position": list(target), "heading": f"{deg} deg"},
            ],
        },
        base=CONFIGS,
    )
    res = fly(m)
    assert res.status == "ok"
    R = quat_to_matrix(res.quaternion)
    z_body = R[:, :, 2]
    assert z_body[-1] @ faces > 0.999
    # cycle means: within a wingbeat the body swings +-17 mm/s fore/aft whatever it does
    cyc = [c for c in res.wing_cycles() if c.mean_state is not None]
    uvw = np.array([c.mean_state[3:6] for c in cyc])
    t = np.array([c.t_start for c in cyc])
    speed = np.linalg.norm(uvw, axis=1)
    moving = speed > 5e-3
    assert moving.sum() > 100
    assert np.all(uvw[moving, 2] > 0)  # never backwards (with heading +90 deg it would be all the way)
    turned = moving & (t > 0.4 * 3.0)  # the heading turns over the first 40 % of the leg
    assert np.all(uvw[turned, 2] > 0.99 * speed[turned])  # then along +body z: forward


@pytest.mark.parametrize(
    "row", re.findall(r"^\s*\| ([+-][XYZ]) \| (-?\d+) deg \| ([+-][XYZ]) \|$", README, re.M)
)
def test_the_heading_table(row):
    leg, heading_deg, body_z = row
    heading = math.radians(float(heading_deg))
    d = _unit(leg[0], leg[1]) * 0.01
    t = Trajectory.from_waypoints([Waypoint(0.0, (0.0, 0.0, 0.0)), Waypoint(1.0, tuple(d))])
    got = math.degrees(t.headings[1])
    assert math.isclose((got - float(heading_deg) + 180) % 360 - 180, 0.0, abs_tol=1e-9)
    assert np.allclose(_body_z(heading), _unit(body_z[0], body_z[1]), atol=1e-12)


def test_the_table_is_there():
    rows = re.findall(r"^\s*\| ([+-][XYZ]) \| (-?\d+) deg \| ([+-][XYZ]) \|$", README, re.M)
    assert {r[0] for r in rows} == {"+Z", "+Y", "-Z", "-Y"}


def test_z_y_x_euler_and_what_each_angle_does():
    roll, pitch, yaw = 0.3, -0.2, 0.1

    def Rx(a):
        return np.array([[1, 0, 0], [0, math.cos(a), -math.sin(a)], [0, math.sin(a), math.cos(a)]])

    def Ry(a):
        return np.array([[math.cos(a), 0, math.sin(a)], [0, 1, 0], [-math.sin(a), 0, math.cos(a)]])

    def Rz(a):
        return np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])

    assert np.allclose(quat_to_matrix(quat_from_euler(roll, pitch, yaw)), Rz(yaw) @ Ry(pitch) @ Rx(roll))
    x = np.array([1.0, 0.0, 0.0])
    assert np.allclose(quat_to_matrix(quat_from_euler(0.4, 0, 0)) @ x, x)  # roll keeps body x up: a heading
    assert abs((quat_to_matrix(quat_from_euler(0, 0.1, 0)) @ x)[2]) > 0.09  # pitch tilts x toward Z
    assert abs((quat_to_matrix(quat_from_euler(0, 0, 0.1)) @ x)[1]) > 0.09  # yaw tilts x toward Y
    # heading: positive turns body z from +Z toward -Y
    assert _body_z(math.radians(10))[1] < 0
