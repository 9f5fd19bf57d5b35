"""The flight loop: free fall, damping, continuity, desynchronised wings, convergence."""

import math

import numpy as np
import pytest

from flapcli.averaging import hover_frequency
from flapcli.control.open_loop import OpenLoop
from flapcli.dynamics import quat_from_euler, quat_to_euler
from flapcli.sim import InitialConditions, SimulationSettings, simulate


def test_free_fall_with_wings_stopped(paper):
    """Issue 3: X = -g t^2 / 2 to 1e-9 (RK4 is exact on a quadratic)."""
    ctl = OpenLoop((0.0,), (0.0,))
    res = simulate(
        paper, ctl, 0.2, InitialConditions(on_orbit=False), SimulationSettings(model="quasi_steady")
    )
    expect = -0.5 * paper.gravity * res.t**2
    assert res.status == "ok"
    assert np.max(np.abs(res.position[:, 0] - expect)) < 1e-9
    assert np.max(np.abs(res.position[:, 1:])) < 1e-12


def test_euler_roundtrip():
    rng = np.random.default_rng(1)
    for _ in range(20):
        e = rng.uniform([-3, -1.4, -3], [3, 1.4, 3])
        np.testing.assert_allclose(quat_to_euler(quat_from_euler(*e)), e, atol=1e-12)


def test_roll_rate_is_damped_by_flapping_counter_torque(paper):
    """docs/theory/model.md: dMx/dp = -4.8643e-8 N m s, roll damped at 89 1/s for the box inertia."""
    w0 = hover_frequency(paper)
    p0 = 5.0
    res = simulate(
        paper,
        OpenLoop((w0,), (w0,)),
        12 * 2 * math.pi / w0,
        InitialConditions(rates=(p0, 0, 0), on_orbit=False),
    )
    cyc = [c for c in res.cycles if c.side == 1 and c.mean_state is not None]
    p_mean = np.array([c.mean_state[10] for c in cyc])
    t_mid = np.array([c.t_start for c in cyc]) + math.pi / w0
    assert p_mean[0] > 0 and np.all(np.diff(p_mean) < 0)
    # exponential decay rate from the cycle means, against -dMx/dp / Ixx = 89 1/s
    rate = -np.polyfit(t_mid[:6], np.log(p_mean[:6]), 1)[0]
    assert rate == pytest.approx(4.8643e-8 / paper.inertia_diag[0], rel=0.1)


def test_wing_position_continuous_with_changing_bias(paper):
    w0 = hover_frequency(paper)
    etas = tuple(np.deg2rad([0, 3, -2, 5, 5, -4, 1, 0]))
    res = simulate(
        paper,
        OpenLoop((w0,), (w0,), eta_R=etas, eta_L=etas[::-1]),
        8 * 2 * math.pi / w0,
        settings=SimulationSettings(record_every=1),
    )
    for side in (1, -1):
        cyc = [c for c in res.cycles if c.side == side]
        for a, b in zip(cyc[:-1], cyc[1:], strict=True):
            assert b.offset == pytest.approx(a.offset + a.dA, abs=1e-15)
            assert b.offset == pytest.approx(a.eta, abs=1e-15)
    # no jump in the recorded stroke angle beyond what its rate allows in one step
    dphi = np.abs(np.diff(res.wing_phi, axis=0))
    dt = np.diff(res.t)[:, None]
    assert np.all(dphi <= 1.3 * 1.2 * w0 * dt + 1e-12)


def test_desynchronised_wings_keep_their_own_periods(paper):
    w0 = hover_frequency(paper)
    wr, wl = w0 + 5.0, w0 - 5.0  # docs/theory/model.md: +-5 rad/s
    dur = 0.1
    res = simulate(paper, OpenLoop((wr,), (wl,)), dur, settings=SimulationSettings(record_every=1))
    for side, w in ((1, wr), (-1, wl)):
        starts = np.array([c.t_start for c in res.cycles if c.side == side])
        np.testing.assert_allclose(np.diff(starts), 2 * math.pi / w, rtol=1e-12)
        assert len(starts) == math.ceil(dur * w / (2 * math.pi) - 1e-9)
    # every recorded interval has one segment per wing: the stroke angle is smooth inside
    assert res.status == "ok"


def _final(paper, **kw):
    w0 = hover_frequency(paper)
    res = simulate(
        paper,
        OpenLoop((w0,), (w0,)),
        30 * 2 * math.pi / w0,
        InitialConditions(on_orbit=False),
        SimulationSettings(**kw),
    )
    return res.position[-1]


def test_default_fidelity_is_converged(paper):
    """Issue 3: 30 wingbeats of open-loop hover from rest; halving the step or doubling the
    blade elements moves the position by under 5 micrometres."""
    base = _final(paper)
    d_step = np.linalg.norm(_final(paper, steps_per_cycle=96) - base)
    d_elem = np.linalg.norm(_final(paper, blade_elements=24) - base)
    assert d_step < 5e-6
    assert d_elem < 5e-6


def test_on_orbit_start_removes_the_spurious_drift(paper):
    w0 = hover_frequency(paper)
    dur = 30 * 2 * math.pi / w0
    drift = {}
    for flag in (False, True):
        res = simulate(paper, OpenLoop((w0,), (w0,)), dur, InitialConditions(on_orbit=flag))
        drift[flag] = np.linalg.norm(res.position[-1])
    assert drift[False] > 5e-3  # docs/theory/model.md: about 11 mm in 30 wingbeats from rest
    assert drift[True] < 0.2 * drift[False]


def test_diverging_flight_reports_and_keeps_history(paper):
    w0 = hover_frequency(paper)
    res = simulate(
        paper,
        OpenLoop((w0,), (w0,), eta_R=(0.2,), eta_L=(0.2,)),
        1.0,
        settings=SimulationSettings(max_tilt_deg=20),
    )
    assert res.status == "diverged" and "tilted" in res.reason
    assert res.partial and 0 < res.simulated_time < 1.0
    assert len(res.t) > 10


def test_averaged_model_matches_closed_form_mean(paper):
    """With the averaged model the body feels the closed-form cycle mean: over one cycle of an
    above-trim frequency it climbs at (Fx/m - g) t^2 / 2 exactly."""
    from flapcli.aero.quasi_steady import QuasiSteadyConstants
    from flapcli.averaging import cycle_average_closed
    from flapcli.kinematics import StrokeCycle

    w = hover_frequency(paper) + 30
    T = 2 * math.pi / w
    res = simulate(
        paper,
        OpenLoop((w,), (w,)),
        T,
        InitialConditions(on_orbit=False),
        SimulationSettings(model="averaged"),
    )
    k = QuasiSteadyConstants.from_vehicle(paper)
    fx = sum(cycle_average_closed(k, s, StrokeCycle(w))[0] for s in (1, -1))
    a = fx / paper.mass - paper.gravity
    assert res.position[-1, 0] == pytest.approx(0.5 * a * T**2, rel=1e-9)


@pytest.mark.parametrize("record_every", [1, 4])
def test_loop_power_equals_power_after_the_fact(paper, record_every):
    """The energy the loop integrates at its RK4 stages against the after-the-fact route
    (Gauss quadrature per stroke segment, body motion interpolated linearly between recorded
    states), on a flight with a moving, rolling body and changing biases and frequencies. The
    routes share the aerodynamic law but not the code or the quadrature; they differ by the
    interpolation of the body's motion, which moves the power by a few percent of itself at
    most, so their difference stays far below 1e-3 (measured 6e-6 recording every step, 4e-5
    every 4th). The cycle means of a hover wingbeat equal
    the profile power (4.8095 mW, Table 2) to the accuracy of the body's rocking."""
    from flapcli import power

    w0 = hover_frequency(paper)
    etas = tuple(np.deg2rad([0, 3, -2, 5, 5, -4, 1, 0]))
    res = simulate(
        paper,
        OpenLoop((w0, 1.02 * w0), (0.98 * w0, w0), eta_R=etas, eta_L=etas[::-1]),
        8 * 2 * math.pi / w0,
        InitialConditions(velocity=(0.1, 0.05, -0.03), rates=(3.0, -2.0, 1.0)),
        SimulationSettings(record_every=record_every),
    )
    assert res.status == "ok" and res.aero_energy is not None
    after = power.flight_power(paper, res)
    assert res.aero_energy[0] == pytest.approx(after.energy_J, rel=1e-3)
    assert res.aero_energy[1] == pytest.approx(after.mean_air_power_W * res.simulated_time, rel=1e-3)
    # the flapping spends what the air takes plus the work on the body: the two differ
    assert res.aero_energy[0] != pytest.approx(res.aero_energy[1], rel=1e-6)
    hover = simulate(paper, OpenLoop((w0,), (w0,)), 4 * 2 * math.pi / w0)
    means = [c.mean_power for c in hover.wing_cycles(1)]
    assert len(means) >= 3
    for m in means:
        assert m[0] == pytest.approx(power.profile_power(paper), rel=2e-3)  # measured 7e-4


def test_other_models_leave_power_to_the_after_the_fact_route(paper):
    w0 = hover_frequency(paper)
    res = simulate(paper, OpenLoop((w0,), (w0,)), 0.05, settings=SimulationSettings(model="quasi_steady"))
    assert res.aero_energy is None
    assert all(c.mean_power is None for c in res.cycles)
