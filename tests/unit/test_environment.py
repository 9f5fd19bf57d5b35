"""The wind field (flapcli.environment) and its way into the aerodynamic kernels.

Independent routes: closed forms of the gust shapes, the statistics of the Gauss-Markov
(Dryden longitudinal) process against the intensity and correlation time it claims, the
rotation R^T w by the numpy matrix of the quaternion, and the blade-element wrench in a wind
against the still-air wrench of the air-relative velocity.
"""

import math

import numpy as np
import pytest

from flapcli.dynamics import (
    air_relative_velocity,
    initial_state,
    kernel_args,
    quat_from_euler,
    quat_to_matrix,
    with_air,
    wrench_at,
)
from flapcli.environment import Environment, Gust, Turbulence, air_field, turbulence_table
from flapcli.vehicle import paper_vehicle


def test_steady_wind_and_gust_shapes():
    env = Environment(
        wind=(0.1, -0.2, 0.3),
        gusts=(
            Gust(start=1.0, duration=0.05, velocity=(0.0, 0.0, 0.5)),
            Gust(start=2.0, duration=0.1, velocity=(0.2, 0.0, 0.0), shape="step"),
        ),
    )
    f = air_field(env, 3.0)
    base = np.array(env.wind)
    np.testing.assert_array_equal(f.velocity(0.5), base)
    # 1 - cos: zero at the start, the peak at mid-gust, a quarter point at half the peak
    np.testing.assert_allclose(f.velocity(1.0), base, atol=1e-15)
    np.testing.assert_allclose(f.velocity(1.025), base + [0, 0, 0.5], atol=1e-15)
    np.testing.assert_allclose(f.velocity(1.0125), base + [0, 0, 0.25], atol=1e-15)
    np.testing.assert_array_equal(f.velocity(1.05), base)  # over at start + duration
    # step: held from the start for the duration
    np.testing.assert_allclose(f.velocity([2.0, 2.05, 2.0999]), np.tile(base + [0.2, 0, 0], (3, 1)))
    np.testing.assert_array_equal(f.velocity(2.1), base)


def test_no_environment_is_no_field():
    assert air_field(None, 1.0) is None
    k = kernel_args(paper_vehicle(), "truth", 6)
    assert with_air(k, None) is k


def test_turbulence_is_its_seed():
    tb = Turbulence(intensity=0.1, length_scale=0.05, seed=7)
    a, dt_a = turbulence_table(tb, 0.0, 2.0)
    b, dt_b = turbulence_table(tb, 0.0, 2.0)
    c, _ = turbulence_table(Turbulence(intensity=0.1, length_scale=0.05, seed=8), 0.0, 2.0)
    assert dt_a == dt_b
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)


def test_turbulence_variance_and_correlation_are_the_dryden_forms_it_claims():
    """A realisation of 4000 correlation times: the sample variance of each component against
    intensity^2, and the autocorrelation at lags of tau_c against exp(-lag / tau_c) (the Dryden
    longitudinal spectrum's). The samples are an AR(1) sequence with a = exp(-dt / tau_c), whose
    sample variance has relative standard deviation sqrt(2 (1 + a^2) / (n (1 - a^2))) (2.2 %
    here) and whose autocorrelation estimate at a lag of l tau_c about sqrt(tau_c / T) (1.6 %)
    times a factor that grows with the lag (1 + l, generous): the bounds are five of those."""
    sigma, L, wind = 0.2, 0.05, 0.5  # tau_c = L / max(|wind|, sigma) = 0.1 s
    tb = Turbulence(intensity=sigma, length_scale=L, seed=2024)
    tau = tb.correlation_time(wind)
    assert tau == pytest.approx(0.1)
    T = 4000 * tau
    x, dt = turbulence_table(tb, wind, T)
    n = x.shape[0]
    a = math.exp(-dt / tau)
    rel = math.sqrt(2 * (1 + a * a) / (n * (1 - a * a)))
    var = x.var(axis=0)
    assert np.all(np.abs(var / sigma**2 - 1) < 5 * rel), (var / sigma**2, rel)
    assert abs(var.mean() / sigma**2 - 1) < 5 * rel / math.sqrt(3)
    for lags_tau in (0.5, 1.0, 2.0):
        k = int(round(lags_tau * tau / dt))
        rho = np.mean(x[:-k] * x[k:], axis=0) / var
        expected = math.exp(-k * dt / tau)
        assert np.all(np.abs(rho - expected) < 5 * math.sqrt(tau / T) * (1 + lags_tau)), (rho, expected)
    # the one-sided spectrum at low frequency: Phi(0) = 4 sigma^2 tau_c (per Hz), from the
    # integral of the autocorrelation (Wiener-Khinchin), summed over 8 tau_c; that estimate has
    # a relative standard deviation of about sqrt(2 x 8 tau_c / T) = 6 %: four of them
    k_max = int(8 * tau / dt)
    acf = np.array([np.mean(x[: n - k] * x[k:]) for k in range(0, k_max, 4)])
    phi0 = 4 * (np.sum(acf) * 4 * dt - 0.5 * acf[0] * 4 * dt)
    assert phi0 == pytest.approx(4 * sigma**2 * tau, rel=0.25)


def test_turbulence_grid_and_interpolation():
    tb = Turbulence(intensity=0.05, length_scale=0.2, seed=1)  # tau_c = 4 s: the 1 ms cap
    f = air_field(Environment(turbulence=tb), 1.0)
    assert f.dt == pytest.approx(1e-3)
    assert f.turbulence.shape[0] * f.dt >= 1.0
    # on the grid the samples themselves, between them the straight line
    np.testing.assert_allclose(f.velocity(10 * f.dt), f.turbulence[10], atol=1e-15)
    mid = f.velocity(10.5 * f.dt)
    np.testing.assert_allclose(mid, 0.5 * (f.turbulence[10] + f.turbulence[11]), atol=1e-15)
    # zero intensity: no table
    assert air_field(Environment(turbulence=Turbulence(0.0, 0.1)), 1.0).turbulence.shape[0] == 0


def test_air_relative_velocity_is_v_minus_RT_w():
    rng = np.random.default_rng(3)
    k = with_air(kernel_args(paper_vehicle(), "truth", 6), air_field(Environment(wind=(0.3, -0.1, 0.2)), 1.0))
    for _ in range(5):
        q = quat_from_euler(*rng.uniform(-1, 1, 3))
        y = initial_state(rng.normal(size=3), rng.normal(size=3), q, rng.normal(size=3))
        expected = y[3:6] - quat_to_matrix(q).T @ np.array([0.3, -0.1, 0.2])
        np.testing.assert_allclose(air_relative_velocity(0.1, y, k), expected, atol=1e-15)


@pytest.mark.parametrize("model", ["truth", "quasi_steady"])
def test_loads_in_a_wind_are_the_still_air_loads_of_the_airspeed(model):
    """The wrench of a body moving at v in the wind w equals that of a body moving at
    v - R^T w in still air (truth model); the simplified model has no velocity terms, so the
    wind does not change it."""
    v = paper_vehicle()
    k0 = kernel_args(v, model, 12)
    w = np.array([0.1, 0.4, -0.3])
    kw = with_air(k0, air_field(Environment(wind=tuple(w)), 1.0))
    wings = np.array([[1.0, 700.0, 0.3, 0.0, 0.05, -1.0], [1.0, 690.0, 0.1, 0.0, -0.02, 1.0]])
    q = quat_from_euler(0.3, -0.2, 0.1)
    y = initial_state((0, 0, 0), (0.05, -0.1, 0.2), q, (1.0, -2.0, 0.5))
    y_air = y.copy()
    y_air[3:6] -= quat_to_matrix(q).T @ w
    a, b, still = np.empty(8), np.empty(8), np.empty(8)
    wrench_at(0.002, y, wings, kw, np.zeros(6), a)
    wrench_at(0.002, y_air, wings, k0, np.zeros(6), b)
    wrench_at(0.002, y, wings, k0, np.zeros(6), still)
    np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-18)
    if model == "truth":
        assert not np.allclose(a[:6], still[:6], rtol=1e-3)
    else:
        np.testing.assert_array_equal(a, still)


def test_the_cycle_mean_filter_cuts_the_noise_it_should():
    """A body drifting at constant velocity and turning at a constant rate, read every 8 ms with
    position and attitude noise and exact velocities and rates: the filter's gain is then its
    floor K = 0.1, and a random walk filtered so keeps sqrt(K / (2 - K)) = 0.23 of the noise
    (the carried-forward estimate is exact here). 2000 readings: the rms within 10 %."""
    from flapcli.control.sensors import FILTER_MIN_GAIN, CycleMeanFilter, Sensors, measure
    from flapcli.dynamics import quat_multiply

    s = Sensors(position_noise=1e-4, attitude_noise=math.radians(0.2), seed=5)
    f = CycleMeanFilter(s)
    rng = np.random.default_rng(5)
    dt, v, w = 0.008, np.array([0.01, -0.02, 0.005]), np.array([0.3, -0.2, 0.5])
    q = np.array([1.0, 0.0, 0.0, 0.0])
    err_raw, err_f, att_raw, att_f = [], [], [], []
    from flapcli.control.wingbeat import attitude_error

    for k in range(2000):
        t = k * dt
        x = np.zeros(13)
        x[0:3] = v * t
        x[6:10] = q
        R = quat_to_matrix(q)
        x[3:6] = R.T @ v
        x[10:13] = w
        y = measure(x, rng.standard_normal(12), s.sigmas)
        out = f(t, y)
        if k > 100:
            err_raw.append(y[0:3] - x[0:3])
            err_f.append(out[0:3] - x[0:3])
            att_raw.append(attitude_error(y[6:10], q))
            att_f.append(attitude_error(out[6:10] / np.linalg.norm(out[6:10]), q))
        rv = w * dt
        a = np.linalg.norm(rv)
        q = quat_multiply(q, np.r_[math.cos(a / 2), math.sin(a / 2) * rv / a])
    factor = math.sqrt(FILTER_MIN_GAIN / (2 - FILTER_MIN_GAIN))
    for raw, filt in ((err_raw, err_f), (att_raw, att_f)):
        ratio = np.sqrt(np.mean(np.square(filt)) / np.mean(np.square(raw)))
        assert ratio == pytest.approx(factor, rel=0.1)
    # no noise on a component: passed on exactly
    g = CycleMeanFilter(Sensors(rate_noise=0.1))
    y0 = np.arange(13.0)
    g(0.0, y0)
    np.testing.assert_array_equal(g(0.008, y0 + 1), y0 + 1)
