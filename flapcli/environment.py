"""Air that moves: a mission's ``environment:`` (steady wind, gusts, turbulence) as specs, and
the wind field the flight kernels read.

The wind ``w(t)`` is a velocity of the air in the inertial frame (X up, m/s), the same at every
point of the vehicle (both wings see one field: the vehicle is a few centimetres across, the
turbulence's length scale is much larger). It is the sum of

* the steady wind ``wind``;
* each gust, ``velocity * s(tau)`` with ``tau = (t - start) / duration`` in [0, 1):
  ``one_minus_cosine`` ``s = (1 - cos(2 pi tau)) / 2`` (the peak ``velocity`` at mid-gust),
  ``step`` ``s = 1`` (a top-hat that holds ``velocity`` for ``duration``); zero outside;
* turbulence (:func:`turbulence_table`): each inertial component an independent stationary
  Gauss-Markov (Ornstein-Uhlenbeck) process of standard deviation ``intensity`` and correlation
  time ``tau_c = length_scale / V``, ``V = max(|wind|, intensity)``. Its spectrum is Dryden's
  longitudinal form ``Phi(f) = 4 sigma^2 tau_c / (1 + (2 pi f tau_c)^2)`` (one-sided, per Hz)
  with the frozen field carried past the vehicle at the mean wind speed; at hover with no mean
  wind the eddies' own velocity scale ``intensity`` carries it (the time to turn over an eddy of
  size ``length_scale``). The same form is used for all three components (isotropic, no mean
  flow direction at hover). It is drawn once, before the flight, on a time grid from a
  seeded generator (exact discretisation of the process, stationary from t = 0), and read by
  linear interpolation.

Every aerodynamic model is fed the air-relative body velocity ``v_body - R^T w(t)``
(:func:`flapcli.dynamics.wrench_at`): the truth model's blade elements see it; the simplified and
averaged models have no velocity terms (their loads depend on the wing motion alone), so a wind
does not change their loads. Not modelled: body drag, the wings' wake and its interaction with
the wind, ground effect, spatial gradients of the wind across the vehicle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from .spec import choice, integer, nested, quantity, spec_list, vector

GUST_SHAPES = ("one_minus_cosine", "step")
#: grid points per correlation time of the turbulence, and the most a flight's table may hold
TURBULENCE_POINTS_PER_TAU = 32
TURBULENCE_MAX_POINTS = 2_000_000
TURBULENCE_MAX_STEP = 1e-3  # s: the grid is at least this fine (a wingbeat is 8-25 ms)


@dataclass(frozen=True)
class Gust:
    """A discrete gust: the air's velocity rises by ``velocity`` (inertial) from ``start`` for
    ``duration``, with the gust ``shape``."""

    start: float = quantity("time", doc="when the gust begins", ge=0)
    duration: float = quantity("time", doc="how long it lasts", gt=0)
    velocity: tuple[float, float, float] = vector(
        "velocity", doc="peak air velocity, inertial X (up), Y, Z (one_minus_cosine: at mid-gust)"
    )
    shape: Literal["one_minus_cosine", "step"] = choice(
        "one_minus_cosine", doc="one_minus_cosine: (1 - cos) / 2 rise and fall; step: held for the duration"
    )


@dataclass(frozen=True)
class Turbulence:
    """Dryden-type turbulence, the same at both wings, drawn ahead of the flight from ``seed``
    (see :mod:`flapcli.environment`)."""

    intensity: float = quantity("velocity", doc="standard deviation of each inertial component", ge=0, le=20)
    length_scale: float = quantity("length", doc="turbulence length scale L", gt=0, le=1e4)
    seed: int = integer(0, doc="seed of the random generator (same seed, same air)", ge=0, le=2**63 - 1)

    def correlation_time(self, wind_speed: float) -> float:
        """tau_c = L / max(|wind|, intensity) (s); inf for zero intensity in still air."""
        v = max(float(wind_speed), float(self.intensity))
        return self.length_scale / v if v > 0 else math.inf


@dataclass(frozen=True)
class Environment:
    """The air the vehicle flies in: steady wind, gusts and turbulence, inertial frame (X up)."""

    wind: tuple[float, float, float] = vector(
        "velocity", (0.0, 0.0, 0.0), doc="steady wind, inertial X (up), Y, Z", ge=-20, le=20
    )
    gusts: tuple[Gust, ...] = spec_list(Gust, doc="discrete gusts, added to the wind")
    turbulence: Turbulence | None = nested(Turbulence, doc="Dryden-type turbulence", optional=True)

    @property
    def wind_speed(self) -> float:
        return float(math.sqrt(sum(x * x for x in self.wind)))


# --------------------------------------------------------------------------- the field
@dataclass(frozen=True)
class AirField:
    """The wind of one flight as the kernels read it (SI, inertial): the steady wind (3,),
    the gusts (n, 6) ``[start, duration, vX, vY, vZ, shape]`` (shape 0: one_minus_cosine, 1:
    step) and the turbulence samples (m, 3) on the grid ``k * dt`` (``dt`` 0: none)."""

    wind: np.ndarray
    gusts: np.ndarray
    turbulence: np.ndarray
    dt: float

    def velocity(self, t) -> np.ndarray:
        """The wind (m/s, inertial) at the times ``t`` (s), shape (..., 3)."""
        t = np.asarray(t, dtype=float)
        out = np.empty(t.shape + (3,))
        from .aero.wind import wind_at  # compiled: imported on use (see turbulence_table)

        for i, ti in enumerate(t.reshape(-1)):
            wind_at(float(ti), self.wind, self.gusts, self.turbulence, self.dt, out.reshape(-1, 3)[i])
        return out


def air_field(env: Environment | None, duration: float) -> AirField | None:
    """The wind field of a flight of ``duration`` (s) in ``env`` (None: still air, no field)."""
    if env is None:
        return None
    gusts = np.array(
        [[g.start, g.duration, *g.velocity, float(GUST_SHAPES.index(g.shape))] for g in env.gusts],
        dtype=np.float64,
    ).reshape(-1, 6)
    turb, dt = np.zeros((0, 3)), 0.0
    if env.turbulence is not None and env.turbulence.intensity > 0:
        turb, dt = turbulence_table(env.turbulence, env.wind_speed, duration)
    return AirField(np.array(env.wind, dtype=np.float64), gusts, np.ascontiguousarray(turb), float(dt))


def turbulence_grid(turb: Turbulence, wind_speed: float, duration: float) -> tuple[int, float]:
    """(points, step in s) of the turbulence table of a flight: 32 points per correlation time,
    at least one per millisecond, at most 2e6 points (then coarser)."""
    tau = turb.correlation_time(wind_speed)
    dt = min(tau / TURBULENCE_POINTS_PER_TAU, TURBULENCE_MAX_STEP)
    dt = max(dt, duration / (TURBULENCE_MAX_POINTS - 2))
    return int(math.ceil(duration / dt)) + 2, dt


def turbulence_table(turb: Turbulence, wind_speed: float, duration: float) -> tuple[np.ndarray, float]:
    """Samples (n, 3) (m/s) of the turbulence on the grid ``k dt`` covering [0, duration], and
    dt (s): ``x_(k+1) = a x_k + sigma sqrt(1 - a^2) e_k``, ``a = exp(-dt / tau_c)``, ``x_0`` and
    ``e_k`` standard normal times sigma from ``numpy.random.default_rng(seed)`` (the exact
    discretisation of the process: its samples have variance sigma^2 and correlation
    ``a^k`` at every k, whatever dt)."""
    n, dt = turbulence_grid(turb, wind_speed, duration)
    tau = turb.correlation_time(wind_speed)
    sigma = float(turb.intensity)
    e = np.random.default_rng(turb.seed).standard_normal((n, 3))
    a = math.exp(-dt / tau)
    out = np.empty((n, 3))
    # compiled: imported on use, so that mission files and validate load without numba
    from .aero.wind import gauss_markov

    gauss_markov(e, a, sigma, out)
    return out, dt
