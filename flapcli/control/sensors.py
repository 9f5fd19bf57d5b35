"""Sensors: what the controller reads, with white noise and a delay of whole wingbeats.

A mission's ``sensors:`` puts a :class:`SensedController` between the flight and its
controller. At every wing cycle the controller reads the state (the instantaneous state at the
cycle's start, and the mean over the wing's last cycle, which is what the per-wingbeat
controller feeds back). Each reading gets independent Gaussian noise of the stated standard
deviations: on each inertial position component, each body velocity component, each body rate
and, for the attitude, a small rotation about each body axis (the quaternion is turned by it).
The noise is per reading, i.e. that of the measurement the controller uses: a sensor sampled n
times per wingbeat and averaged has sigma / sqrt(n). With ``delay_cycles: d`` the controller
reads what the sensors measured d cycles of that wing earlier (nothing, and so the trim, for the
first d cycles). The draws come from ``numpy.random.default_rng(seed)``, twelve per reading in
a fixed order whatever the deviations, so that a flight is reproduced by its seed.

By default the cycle means read are filtered before the controller gets them
(:class:`CycleMeanFilter`, ``filter: false`` hands them over raw). The true state stays in the
flight's history; what the controller read is kept beside it
(:meth:`SensedController.measured`: the cycle means read, held from one reading to the next).
Without ``sensors:`` the controller reads the true state.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, replace

import numpy as np

from ..spec import boolean, integer, quantity
from .base import RIGHT, CycleContext

#: the columns of the measured state beside the time history (SI; angles in deg)
MEASURED_COLUMNS = (
    "X_meas", "Y_meas", "Z_meas", "u_meas", "v_meas", "w_meas",
    "roll_meas_deg", "pitch_meas_deg", "yaw_meas_deg", "p_meas", "q_meas", "r_meas",
)  # fmt: skip


@dataclass(frozen=True)
class Sensors:
    """What the controller reads: white noise (standard deviations) on each component, and a
    delay of whole wingbeats (see :mod:`flapcli.control.sensors`)."""

    position_noise: float = quantity(
        "length", 0.0, doc="noise on each inertial position component", ge=0, le=10
    )
    velocity_noise: float = quantity(
        "velocity", 0.0, doc="noise on each body velocity component", ge=0, le=100
    )
    attitude_noise: float = quantity(
        "angle", 0.0, doc="noise on the attitude: a small rotation about each body axis", ge=0, le=1
    )
    rate_noise: float = quantity("angular_rate", 0.0, doc="noise on each body rate", ge=0, le=1000)
    delay_cycles: int = integer(0, doc="whole wingbeats between a measurement and its use", ge=0, le=100)
    seed: int = integer(0, doc="seed of the noise (same seed, same readings)", ge=0, le=2**63 - 1)
    filter: bool = boolean(
        True,
        doc="blend each noisy position (attitude) read with the last estimate carried forward by the "
        "velocities (rates) read: a steady-state Kalman filter per wingbeat",
    )

    @property
    def sigmas(self) -> np.ndarray:
        """Standard deviations of the twelve draws of a reading (position 3, velocity 3,
        attitude 3, rates 3; SI)."""
        return np.repeat([self.position_noise, self.velocity_noise, self.attitude_noise, self.rate_noise], 3)


def measure(state: np.ndarray, noise: np.ndarray, sigmas: np.ndarray) -> np.ndarray:
    """A state (13,) as read with the noise ``noise * sigmas`` (12 standard-normal draws): added
    to position, body velocity and rates, and for the attitude the quaternion turned by the small
    rotation of that vector (body axes). A component whose deviation is 0 is read exactly."""
    # numba: imported on use, so that mission files and validate load without it
    from ..dynamics import quat_multiply

    y = np.array(state, dtype=float)
    for block, idx in ((0, slice(0, 3)), (1, slice(3, 6)), (3, slice(10, 13))):
        if sigmas[3 * block] > 0:
            y[idx] += sigmas[3 * block : 3 * block + 3] * noise[3 * block : 3 * block + 3]
    if sigmas[6] > 0:
        rv = sigmas[6:9] * noise[6:9]
        angle = float(np.linalg.norm(rv))
        axis = rv / angle if angle > 0 else np.zeros(3)
        y[6:10] = quat_multiply(y[6:10], np.r_[math.cos(0.5 * angle), math.sin(0.5 * angle) * axis])
    return y


#: the least weight a filter gives a new reading (the carried-forward estimate is not exact)
FILTER_MIN_GAIN = 0.1


def filter_gain(process: float, measurement: float) -> float:
    """Steady-state Kalman gain of a random walk with ``process`` variance per step, measured
    with ``measurement`` variance: 1 for an exact measurement, at least
    :data:`FILTER_MIN_GAIN` otherwise."""
    if measurement <= 0:
        return 1.0
    p = 0.5 * (process + math.sqrt(process * process + 4 * process * measurement))
    return max(p / (p + measurement), FILTER_MIN_GAIN)


def _small_rotation(rv: np.ndarray) -> np.ndarray:
    angle = float(np.linalg.norm(rv))
    axis = rv / angle if angle > 0 else np.zeros(3)
    return np.r_[math.cos(0.5 * angle), math.sin(0.5 * angle) * axis]


class CycleMeanFilter:
    """The per-wingbeat filter of one wing's cycle means read through :class:`Sensors`: the
    position read is blended with the last estimate carried forward by the mean of the last two
    velocities read (inertial), the attitude with the last estimate turned by the mean of the
    last two rates read (body axes); the weights are the steady-state Kalman gains of that
    random walk (:func:`filter_gain`: process noise the velocity's (rate's) noise times the
    wingbeat, measurement noise the position's (attitude's)). Velocities and rates are passed
    on as read; a component read without noise is passed on exactly."""

    def __init__(self, sensors: Sensors):
        self.s = sensors
        self.last: tuple[float, np.ndarray, np.ndarray] | None = None  # t, estimate, reading

    def __call__(self, t: float, y: np.ndarray) -> np.ndarray:
        # numba: imported on use, so that mission files and validate load without it
        from ..dynamics import quat_multiply, rotation

        s = self.s
        if self.last is None:
            self.last = (t, y.copy(), y.copy())
            return y
        t0, est, prev = self.last
        dt = t - t0
        out = y.copy()
        if s.position_noise > 0:
            v_now = rotation(y[6:10] / np.linalg.norm(y[6:10])) @ y[3:6]
            v_before = rotation(prev[6:10] / np.linalg.norm(prev[6:10])) @ prev[3:6]
            pred = est[0:3] + 0.5 * dt * (v_now + v_before)
            k = filter_gain(0.5 * (dt * s.velocity_noise) ** 2, s.position_noise**2)
            out[0:3] = pred + k * (y[0:3] - pred)
        if s.attitude_noise > 0:
            q_est = est[6:10] / np.linalg.norm(est[6:10])
            q_pred = quat_multiply(q_est, _small_rotation(0.5 * dt * (y[10:13] + prev[10:13])))
            q_read = y[6:10] / np.linalg.norm(y[6:10])
            e = quat_multiply(np.r_[q_pred[0], -q_pred[1:4]], q_read)
            rv = 2.0 * (e[1:4] if e[0] >= 0 else -e[1:4])
            k = filter_gain(0.5 * (dt * s.rate_noise) ** 2, s.attitude_noise**2)
            out[6:10] = quat_multiply(q_pred, _small_rotation(k * rv))
        self.last = (t, out.copy(), y.copy())
        return out


class SensedController:
    """A controller that reads the state through :class:`Sensors`; everything else is the
    wrapped controller's (its attributes are reached through this object)."""

    def __init__(self, inner, sensors: Sensors):
        self.inner = inner
        self.sensors = sensors
        self._sig = sensors.sigmas
        self._rng = np.random.default_rng(sensors.seed)
        self._past: dict[int, deque] = {}
        self._filters = {side: CycleMeanFilter(sensors) for side in (1, -1)} if sensors.filter else {}
        if sensors.filter and hasattr(inner, "rate_noise"):
            inner.rate_noise = sensors.rate_noise  # it blends the rates read with its prediction
        self.readings: list[tuple[float, np.ndarray]] = []  # (t, mean state read), right wing

    def __getattr__(self, name):
        if name == "inner":  # not set yet (unpickling)
            raise AttributeError(name)
        return getattr(self.inner, name)

    def command(self, ctx: CycleContext):
        d = self.sensors.delay_cycles
        noise = self._rng.standard_normal((2, 12))
        state = measure(ctx.state, noise[0], self._sig)
        mean = None if ctx.mean_state is None else measure(ctx.mean_state, noise[1], self._sig)
        if mean is not None and self._filters:
            mean = self._filters[ctx.side](ctx.t, mean)
        past = self._past.setdefault(ctx.side, deque(maxlen=d + 1))
        past.append((state, mean))
        if len(past) <= d:
            read = replace(ctx, state=past[0][0], mean_state=None)
        else:
            read = replace(ctx, state=past[0][0], mean_state=past[0][1])
        if ctx.side == RIGHT and read.mean_state is not None:
            self.readings.append((ctx.t, read.mean_state.copy()))
        return self.inner.command(read)

    def info(self, side: int) -> dict:
        return self.inner.info(side)

    def measured(self, ts: np.ndarray) -> dict[str, np.ndarray]:
        """What the controller read (right wing's cycles: the cycle means, with their noise and
        delay) at the times ``ts`` (s), each reading held until the next (nan before the first):
        the columns :data:`MEASURED_COLUMNS`."""
        # numba: imported on use, so that mission files and validate load without it
        from ..dynamics import quat_to_euler

        ts = np.asarray(ts, dtype=float)
        out = np.full((len(ts), 12), np.nan)
        if self.readings:
            t_read = np.array([t for t, _ in self.readings])
            ys = np.array([y for _, y in self.readings])
            j = np.searchsorted(t_read, ts, side="right") - 1
            ok = j >= 0
            y = ys[j[ok]]
            q = y[:, 6:10] / np.linalg.norm(y[:, 6:10], axis=1)[:, None]
            out[ok, 0:6] = y[:, 0:6]
            out[ok, 6:9] = np.rad2deg(quat_to_euler(q))
            out[ok, 9:12] = y[:, 10:13]
        return dict(zip(MEASURED_COLUMNS, out.T.copy(), strict=True))

    def summary(self, res) -> dict:
        out = dict(self.inner.summary(res) or {})
        res.measured = self.measured(res.t)
        return out

    def sensors_summary(self) -> dict:
        """The sensors in SI (the summary's ``sensors``)."""
        s = self.sensors
        return {
            "position_noise": s.position_noise,
            "velocity_noise": s.velocity_noise,
            "attitude_noise": s.attitude_noise,
            "rate_noise": s.rate_noise,
            "delay_cycles": s.delay_cycles,
            "seed": s.seed,
            "filter": s.filter,
            "readings": len(self.readings),
        }
