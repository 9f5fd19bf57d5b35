"""SCCPFM wingbeat forcing functions with wing bias (paper Eqs. 1-9), SI units.

One cycle of one wing is fixed by :class:`StrokeCycle`: fundamental frequency ``omega``
(rad/s), split-cycle parameter ``delta`` (rad/s), the bias ``offset`` (rad) applied over the
whole cycle, and the second-half-downstroke amplitude term ``dA`` (dimensionless). Time is
measured from the start of the cycle (start of the upstroke).

Segments, each a fixed range of the phase theta (phi = A cos(theta) + offset):

=========  =========================  ======================  =========  =======
segment    time range                 phase rate              phase      A
=========  =========================  ======================  =========  =======
upstroke   [0, pi/(w-d))              w - d                   [0, pi)    1
down 1     [pi/(w-d), pi(3w-2d)/...)  w + sigma               [pi, 3pi/2) 1
down 2     [..., 2 pi / w)            w + sigma               [3pi/2, 2pi) 1 + dA
=========  =========================  ======================  =========  =======

with sigma = d w / (w - 2 d) and xi = -2 pi d / (w - 2 d) (docs/theory/model.md restores the minus signs
the transcription lost). Bias timing, realizable (Sec. II): in cycle i the offset is
eta_(i-1) and dA_i = eta_i - eta_(i-1), which makes the wing end cycle i exactly where cycle
i+1 starts, whatever the bias sequence.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

#: The bias timing: ``realizable`` (Sec. II: offset = eta_prev, what the simulator flies) or
#: ``paper`` (Sec. VI: offset = eta, the printed derivatives). The one definition.
Timing = Literal["realizable", "paper"]
TIMINGS: tuple[Timing, ...] = ("paper", "realizable")
#: The one default timing of the library and the CLI.
DEFAULT_TIMING: Timing = "realizable"

UPSTROKE = 0  # segment index of the upstroke; then the two halves of the downstroke


def sigma(omega: float, delta: float) -> float:
    """Downstroke split-cycle parameter sigma = delta omega / (omega - 2 delta) (rad/s)."""
    return delta * omega / (omega - 2.0 * delta)


def xi(omega: float, delta: float) -> float:
    """Downstroke phase shift xi = -2 pi delta / (omega - 2 delta) (rad)."""
    return -2.0 * np.pi * delta / (omega - 2.0 * delta)


def segment_times(omega: float, delta: float) -> tuple[float, float, float]:
    """Times (s) from a cycle's start of the end of its upstroke, of its mid-downstroke and of
    the cycle, ``(t1, t2, 2 pi / omega)``, for frequency ``omega`` and split cycle ``delta``."""
    return (
        np.pi / (omega - delta),
        np.pi * (3 * omega - 2 * delta) / (2 * omega * (omega - delta)),
        2 * np.pi / omega,
    )


@dataclass(frozen=True)
class StrokeCycle:
    """Parameters applied over one wingbeat cycle of one wing.

    Parameters
    ----------
    omega : float
        Fundamental frequency (rad/s); the cycle lasts 2 pi / omega (s).
    delta : float
        Upstroke split-cycle parameter (rad/s), |delta| < omega / 2.
    offset : float
        Bias applied over this cycle (rad): eta_(i-1) in the realizable timing.
    dA : float
        Amplitude term of the second half of the downstroke (dimensionless), > -1.
    """

    omega: float
    delta: float = 0.0
    offset: float = 0.0
    dA: float = 0.0

    @property
    def period(self) -> float:
        """Cycle duration 2 pi / omega (s)."""
        return 2.0 * np.pi / self.omega

    @property
    def sigma(self) -> float:
        """Downstroke split-cycle parameter (rad/s)."""
        return sigma(self.omega, self.delta)

    @property
    def xi(self) -> float:
        """Downstroke phase shift (rad)."""
        return xi(self.omega, self.delta)

    def segment_rates(self) -> np.ndarray:
        """Phase rate of each segment (rad/s): [w - d, w + sigma, w + sigma]."""
        s = self.sigma
        return np.array([self.omega - self.delta, self.omega + s, self.omega + s])

    def segment_amplitudes(self) -> np.ndarray:
        """Amplitude of each segment: [1, 1, 1 + dA]."""
        return np.array([1.0, 1.0, 1.0 + self.dA])

    def segment_bounds(self) -> np.ndarray:
        """Times (s) from the cycle start of the segment boundaries: [0, t1, t2, 2 pi / w]."""
        return np.array([0.0, *segment_times(self.omega, self.delta)])

    def phase(self, t: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        """Phase theta (rad) and segment index at times t (s) within the cycle."""
        t = np.asarray(t, dtype=float)
        bounds = self.segment_bounds()
        seg = np.clip(np.searchsorted(bounds, t, side="right") - 1, 0, 2)
        theta = np.where(
            seg == UPSTROKE,
            (self.omega - self.delta) * t,
            (self.omega + self.sigma) * t + self.xi,
        )
        return theta, seg

    def position(self, t: np.ndarray | float) -> np.ndarray:
        """Stroke angle phi(t) (rad), t (s) from the cycle start."""
        theta, seg = self.phase(t)
        amp = self.segment_amplitudes()[seg]
        return amp * np.cos(theta) + self.offset

    def rate(self, t: np.ndarray | float) -> np.ndarray:
        """Stroke rate dphi/dt (rad/s), t (s) from the cycle start."""
        theta, seg = self.phase(t)
        amp = self.segment_amplitudes()[seg]
        return -amp * self.segment_rates()[seg] * np.sin(theta)


def cycle_from_bias(
    omega: float, delta: float, eta: float, eta_prev: float, timing: Timing = DEFAULT_TIMING
) -> StrokeCycle:
    """The cycle applied when the bias command is ``eta`` and the previous one ``eta_prev``.

    ``timing="realizable"`` (Sec. II, what an oscillator and the simulator fly): offset
    eta_prev, dA = eta - eta_prev. ``timing="paper"`` (Sec. VI closed forms): offset eta,
    dA = eta - eta_prev (discontinuous across cycles; kept to reproduce the printed derivatives).
    """
    if timing == "realizable":
        return StrokeCycle(omega, delta, eta_prev, eta - eta_prev)
    if timing == "paper":
        return StrokeCycle(omega, delta, eta, eta - eta_prev)
    raise ValueError(f"unknown bias timing {timing!r} (realizable | paper)")
