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

The true state stays in the flight's history; what the controller read is kept beside it
(:meth:`SensedController.measured`: the cycle means read, held from one reading to the next).
Without ``sensors:`` the controller reads the true state.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, replace

import numpy as np

from ..dynamics import quat_multiply, quat_to_euler
from ..spec import integer, quantity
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

    @property
    def sigmas(self) -> np.ndarray:
        """Standard deviations of the twelve draws of a reading (position 3, velocity 3,
        attitude 3, rates 3; SI)."""
        return np.repeat([self.position_noise, self.velocity_noise, self.attitude_noise, self.rate_noise], 3)


def measure(state: np.ndarray, noise: np.ndarray, sigmas: np.ndarray) -> np.ndarray:
    """A state (13,) as read with the noise ``noise * sigmas`` (12 standard-normal draws): added
    to position, body velocity and rates, and for the attitude the quaternion turned by the small
    rotation of that vector (body axes). A component whose deviation is 0 is read exactly."""
    y = np.array(state, dtype=float)
    for block, idx in ((0, slice(0, 3)), (1, slice(3, 6)), (3, slice(10, 13))):
        if sigmas[3 * block] > 0:
            y[idx] += sigmas[3 * block : 3 * block + 3] * noise[3 * block : 3 * block + 3]
    if sigmas[6] > 0:
        rv = sigmas[6:9] * noise[6:9]
        angle = float(np.linalg.norm(rv))
        axis = rv / angle if angle > 0 else np.zeros(3)
        dq = np.r_[math.cos(0.5 * angle), math.sin(0.5 * angle) * axis]
        y[6:10] = quat_multiply(y[6:10], dq)
    return y


class SensedController:
    """A controller that reads the state through :class:`Sensors`; everything else is the
    wrapped controller's (its attributes are reached through this object)."""

    def __init__(self, inner, sensors: Sensors):
        self.inner = inner
        self.sensors = sensors
        self._sig = sensors.sigmas
        self._rng = np.random.default_rng(sensors.seed)
        self._past: dict[int, deque] = {}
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
            "readings": len(self.readings),
        }
