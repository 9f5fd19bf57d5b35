"""Controller pieces: reference trajectory, allocation, the dead-beat pitfall of Eq. 69."""

import math

import numpy as np
import pytest

from flapcli.averaging import control_derivatives
from flapcli.config import Waypoint
from flapcli.control.allocation import Allocator, persistent_matrix
from flapcli.control.reference import Trajectory
from flapcli.vehicle import paper_vehicle

WPS = (
    Waypoint(0.0, (0, 0, 0)),
    Waypoint(3.0, (0, 0.04, 0)),
    Waypoint(6.0, (0.02, 0.04, 0.04)),
    Waypoint(8.0, (0.02, 0.04, 0.08)),
)


def test_minimum_jerk_reaches_waypoints_at_rest():
    tr = Trajectory.from_waypoints(WPS)
    for w in WPS:
        p, v, a = tr.state(w.time)
        np.testing.assert_allclose(p, w.position, atol=1e-15)
        np.testing.assert_allclose(v, 0, atol=1e-15)
        np.testing.assert_allclose(a, 0, atol=1e-12)
    # velocity is the derivative of position (central difference, h = 1e-5 s)
    for t in (0.7, 4.2, 7.1):
        h = 1e-5
        fd = (tr.state(t + h)[0] - tr.state(t - h)[0]) / (2 * h)
        np.testing.assert_allclose(tr.state(t)[1], fd, rtol=1e-6, atol=1e-12)
    p, v, _ = tr.state(20.0)  # after the last waypoint: hold
    np.testing.assert_allclose(p, WPS[-1].position)


def test_heading_faces_the_leg():
    """Body z (fore/aft) points along the leg: +Y needs a -90 deg turn about X."""
    tr = Trajectory.from_waypoints(WPS)
    assert tr.heading(3.0)[0] == pytest.approx(-math.pi / 2)
    assert tr.heading(6.0)[0] == pytest.approx(0.0)
    # the rotation about X by the heading maps body z onto the leg direction
    psi = tr.heading(2.9)[0]
    z_body = np.array([0.0, -math.sin(psi), math.cos(psi)])
    np.testing.assert_allclose(z_body, [0, 1, 0], atol=1e-12)


def _allocator():
    r = control_derivatives(paper_vehicle(), numerical=False)
    P = persistent_matrix(r.B_A1["realizable"]["closed_form"], r.B_A2["realizable"]["closed_form"])
    lo = np.array([-113.0, -113.0, -226.0, -226.0, -0.17, -0.17])
    return Allocator(P, lo, -lo), P


def test_allocation_reproduces_feasible_wrench():
    a, P = _allocator()
    w = np.array([1e-5, 0.0, -2e-6, 3e-8, 1e-7, -2e-8])
    u, s1, s2 = a.allocate(w)
    assert s1 == 1.0 and s2 == 1.0
    np.testing.assert_allclose((P @ u)[[0, 2, 3, 4, 5]], w[[0, 2, 3, 4, 5]], rtol=1e-9, atol=1e-20)


def test_saturation_keeps_altitude_and_attitude_first():
    a, P = _allocator()
    w = np.array([1e-5, 0.0, -5e-4, 3e-8, 1e-7, -2e-8])  # Fz far beyond the split-cycle range
    u, s1, s2 = a.allocate(w)
    assert np.all(u <= a.upper + 1e-12) and np.all(u >= a.lower - 1e-12)
    got = P @ u
    assert s1 == 1.0 and 0 < s2 < 1
    np.testing.assert_allclose(got[[0, 3, 5]], w[[0, 3, 5]], rtol=1e-6, atol=1e-20)


def test_eq69_dead_beat_bias_alternates_in_the_realizable_timing():
    """docs/theory/model.md: with Eq. 69's cancellation of the previous bias, eta_i ~ k eta_(i-1) with
    k ~ -1.87 (realizable; alternating and growing) against +0.26 (paper timing): the pitch
    row alone (-1.8721, +0.2583). With the 5-DOF pseudoinverse of the closed forms: k = -2.10
    and +0.24 (docs/theory/model.md, section 12, lists both)."""
    r = control_derivatives(paper_vehicle(), numerical=False)
    rows = [0, 2, 3, 4, 5]
    k = {}
    for timing in ("paper", "realizable"):
        B1 = r.B_A1[timing]["closed_form"][rows]
        B2 = r.B_A2[timing]["closed_form"][rows]
        ev = np.linalg.eigvals((-np.linalg.pinv(B1) @ B2)[4:6])
        k[timing] = ev[np.argmax(np.abs(ev - 1.0))]  # the other eigenvalue is 1 (eta sum)
    assert k["realizable"].real < -1.5
    assert 0 < k["paper"].real < 0.5


def test_heading_turn_stretched_to_the_rate_limit():
    """A 90 deg turn over 40 % of a 3 s leg peaks at 1.875 x (pi/2) / 1.2 s = 2.45 rad/s; with a
    1 rad/s limit it takes 1.875 x (pi/2) / 1 = 2.95 s, and never longer than the leg."""
    fast = Trajectory.from_waypoints(WPS)
    slow = Trajectory.from_waypoints(WPS, max_heading_rate=1.0)
    ts = np.linspace(0, 3, 3001)
    peak = max(abs(fast.heading(t)[1]) for t in ts)
    assert peak == pytest.approx(1.875 * (math.pi / 2) / 1.2, rel=1e-4)
    assert max(abs(slow.heading(t)[1]) for t in ts) == pytest.approx(1.0, rel=1e-4)
    assert slow.heading(2.9)[0] != pytest.approx(-math.pi / 2, abs=1e-6)  # still turning
    assert slow.heading(3.0)[0] == pytest.approx(-math.pi / 2)
    crawl = Trajectory.from_waypoints(WPS, max_heading_rate=0.1)  # capped at the leg: 3 s
    assert crawl.heading(3.0)[0] == pytest.approx(-math.pi / 2)
