"""The linear design of the wingbeat controller (flapcli.control.design): one wingbeat's
operators, the exact reconstruction, the implemented loop, the allocation of the differential
frequency, the vehicle-scaled weights, and the diagnosis of the alternating yaw mode."""

import math
from dataclasses import replace

import numpy as np
import pytest
from scipy import integrate

from flapcli.analysis import StabilityDerivatives
from flapcli.control import design as lin
from flapcli.control.allocation import Allocator, command_matrix
from flapcli.control.wingbeat import hover_trim
from flapcli.vehicle import Body, Vehicle, Wing, paper_vehicle


def _random_system(seed=3, n=5, m=2):
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(n, n)) - 2 * np.eye(n)
    B = rng.normal(size=(n, m))
    return A, B


def test_wingbeat_operators_against_quadrature():
    """ZOH step and cycle-mean operators against numerical integration (rtol 1e-8: the
    quadrature's tolerance)."""
    A, B = _random_system()
    T = 0.37
    beat = lin.wingbeat(A, B, T)
    x0, u = np.arange(1.0, 6.0), np.array([0.3, -1.2])

    def rhs(t, x):
        return A @ x + B @ u

    sol = integrate.solve_ivp(rhs, (0, T), x0, rtol=1e-11, atol=1e-13, dense_output=True)
    np.testing.assert_allclose(beat.Ad @ x0 + beat.Bd @ u, sol.y[:, -1], rtol=1e-8)
    mean = integrate.quad_vec(lambda t: sol.sol(t), 0, T, epsabs=1e-13)[0] / T
    np.testing.assert_allclose(beat.M0 @ x0 + beat.M1 @ u, mean, rtol=1e-8)


def _paper_design(weights=None, phase_yaw=8.7e-7):
    v = paper_vehicle()
    hp = hover_trim(v)
    S = np.zeros((6, 6))
    pw = np.zeros(6)
    pw[5] = phase_yaw
    A, B = lin.continuous_model(v, StabilityDerivatives(S), pw)
    N = Allocator(command_matrix(hp.P), hp.lower - hp.u, hp.upper - hp.u)._P
    T = 2 * math.pi / hp.omega0
    auth = lin.moment_authority(hp.P, hp.u, hp.lower, hp.upper)
    w = lin.default_weights(v, hp.omega0, auth, S)
    w.update(weights or {})
    d = lin.design(A, B, T, hp.B1, hp.B2, N, w, integral=True, with_phase=True)
    return d, hp, A, B, N, T


def test_reconstruction_is_exact_on_the_linear_model():
    """From the cycle mean and the last input, Rm, Rv give the state at the end of the cycle
    to round-off (the model the controller designs on)."""
    d, _, _, _, _, _ = _paper_design()
    rng = np.random.default_rng(0)
    z0 = rng.normal(size=lin.N_Z) * 1e-3
    v = rng.normal(size=lin.N_V) * 1e-6
    v[6] = 0.7  # rad/s of differential frequency: the phase moves over the cycle
    z1 = d.beat.Ad @ z0 + d.beat.Bd @ v
    ybar = (d.beat.M0 @ z0 + d.beat.M1 @ v)[lin.MEAN_STATES]
    y1 = d.Rm @ ybar + d.Rv @ v
    np.testing.assert_allclose(y1, z1[lin.MEAN_STATES], rtol=1e-9, atol=1e-15)


def test_implemented_loop_equals_the_designed_loop_when_the_models_agree():
    """Plant = design model: the loop as implemented (mean measurement, reconstruction, bias
    delay) has the designed closed-loop eigenvalues, and zeros for its memory states."""
    d, hp, A, B, N, T = _paper_design()
    loop = lin.implemented_loop(lin.wingbeat(A, B, T), d, hp.B1, hp.B1, hp.B2, N)
    assert lin.spectral_radius(loop) == pytest.approx(d.designed_radius, rel=1e-9)
    assert d.designed_radius < 1.0


def test_advancing_the_sampled_phase_makes_the_alternating_yaw_mode():
    """The diagnosis (issue 10): reading the phase at the start of the cycle and then
    advancing it again by half a cycle of the last differential frequency, as the earlier
    prediction did, feeds T/2 times the last command back into the phase. With a phase loop
    gain K_theta T beyond about 1.1 that makes an eigenvalue beyond -1; the reconstruction from
    the phase's cycle mean has none. Tolerance: the radius is compared with 1 by 5 %."""
    d, hp, A, B, N, T = _paper_design(weights={"nu": 6.0})  # ~ the default scale (6.002)
    k_theta_T = d.K[4, lin.I_PHASE] * T
    assert k_theta_T > 1.1
    plant = lin.wingbeat(A, B, T)
    good = lin.implemented_loop(plant, d, hp.B1, hp.B1, hp.B2, N)
    Rv = d.Rv.copy()
    Rv[len(lin.MEAN_STATES) - 1, 6] += 0.5 * T  # the phase advanced once more by T/2 nu
    bad = lin.implemented_loop(plant, replace(d, Rv=Rv), hp.B1, hp.B1, hp.B2, N)
    ev = np.linalg.eigvals(bad)
    worst = ev[np.argmax(np.abs(ev))]
    assert lin.spectral_radius(good) < 1.0
    assert worst.real < -1.05  # alternating from one wingbeat to the next, and growing


def test_weights_are_the_same_in_wingbeats_for_vehicles_of_different_frequency():
    """The 80.6 Hz vehicle of issue 10 (chord 5, taper 4, length 18 mm) and a 59.7 Hz one
    (chord 6, taper 6, length 20 mm) get the same attitude and position time scales in
    wingbeats (neither authority nor the 45 ms floor binds), where weights in absolute units
    gave the slower vehicle 1.3 times more per wingbeat."""
    per_beat = []
    for length, chord, taper in ((18e-3, 5e-3, 4e-3), (20e-3, 6e-3, 6e-3)):
        v = Vehicle(
            "v", 90e-6, Body(14e-3, 8e-3, 3e-3), Wing(chord, taper, length, math.radians(45)), (2e-3, 4e-3, 0)
        )
        hp = hover_trim(v)
        T = 2 * math.pi / hp.omega0
        w = lin.default_weights(v, hp.omega0, lin.moment_authority(hp.P, hp.u, hp.lower, hp.upper))
        per_beat.append(
            (w["tilt"] / w["rate"] / T, w["position"] / w["velocity"] / T, w["phase"] / w["nu"] / T)
        )
    np.testing.assert_allclose(per_beat[0], per_beat[1], rtol=1e-12)
    # attitude 4 wingbeats (the rate scale a share 0.4 of tilt over it), position 8, phase 1
    d = lin.DESIGN_DEFAULTS
    np.testing.assert_allclose(per_beat[0], (4.0 / d["rate_fraction"], 8.0, d["phase_wingbeats"]), rtol=1e-12)


def test_default_weights_follow_the_wingbeat_and_the_authority():
    """Attitude time scales of four wingbeats or 45 ms, unless the moment authority needs
    longer; moments include the damping. (Table 2: 4 T = 33 ms, so 45 ms.)"""
    v = paper_vehicle()
    hp = hover_trim(v)
    T = 0.045 / 4
    auth = lin.moment_authority(hp.P, hp.u, hp.lower, hp.upper)
    w = lin.default_weights(v, hp.omega0, auth)
    th = math.radians(3.0)
    assert w["rate"] == pytest.approx(lin.DESIGN_DEFAULTS["rate_fraction"] * th / (4 * T), rel=1e-12)
    assert w["My"] == pytest.approx(v.inertia_diag[1] * th / (4 * T) ** 2, rel=1e-12)
    weak = lin.default_weights(v, hp.omega0, {"Mx": auth["Mx"], "My": 1e-3 * auth["My"]})
    assert weak["rate"] < w["rate"] and weak["My"] < w["My"]
    S = np.zeros((6, 6))
    S[3, 3] = -1e-7
    damped = lin.default_weights(v, hp.omega0, auth, S)
    assert damped["Mx"] == pytest.approx(w["Mx"] + th * 1e-7 / (4 * T), rel=1e-9)


def test_command_matrix_allocates_the_differential_frequency_as_such():
    """The fifth command is omega_R - omega_L itself; Fx, Fz, Mx, My never move it (a yaw row
    would use it to cancel direct yaw side effects, which the phase then integrates)."""
    hp = hover_trim(paper_vehicle())
    P = hp.P.copy()
    P[5, 0], P[5, 1] = -9e-9, 9e-9  # a split-cycle yaw side effect (as on a rocking orbit)
    alloc = Allocator(command_matrix(P), hp.lower - hp.u, hp.upper - hp.u)
    du, _, _ = alloc.allocate(np.array([1e-5, 0.0, -2e-6, 3e-8, 1e-8, 0.0]))
    assert du[2] - du[3] == pytest.approx(0.0, abs=1e-12)
    du, _, _ = alloc.allocate(np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.8]))
    assert du[2] - du[3] == pytest.approx(0.8, rel=1e-9)
