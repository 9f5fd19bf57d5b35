"""Commanded trajectory from waypoints: minimum-jerk legs and a heading schedule (SI)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


def _min_jerk(tau: float) -> tuple[float, float, float]:
    """s, ds/dtau, d2s/dtau2 of 10 t^3 - 15 t^4 + 6 t^5 on [0, 1] (held outside)."""
    if tau <= 0:
        return 0.0, 0.0, 0.0
    if tau >= 1:
        return 1.0, 0.0, 0.0
    s = tau**3 * (10 - 15 * tau + 6 * tau**2)
    ds = 30 * tau**2 * (1 - tau) ** 2
    dds = 60 * tau * (1 - tau) * (1 - 2 * tau)
    return s, ds, dds


def _wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


@dataclass(frozen=True)
class Trajectory:
    """Position, velocity, acceleration (inertial, m) and heading (rad) against time.

    Heading is the rotation about the vertical X that points body z (fore/aft, where the wings
    sweep) along the leg: ``psi = atan2(-dY, dZ)``, or the waypoint's ``heading``; a leg with
    no horizontal displacement keeps the previous heading. The heading turns by minimum jerk
    over the first ``turn_fraction`` of each leg while the position moves, or longer if the
    turn would need a heading rate above ``max_heading_rate`` (rad/s) or an angular
    acceleration above ``max_heading_acc`` (rad/s^2) (a minimum-jerk turn of dpsi over T peaks
    at 1.875 dpsi / T and 5.77 dpsi / T^2), but never longer than the leg.
    """

    times: np.ndarray
    points: np.ndarray
    headings: np.ndarray
    turn_fraction: float = 0.4
    max_heading_rate: float = math.inf
    max_heading_acc: float = math.inf

    @classmethod
    def from_waypoints(
        cls, waypoints, initial_heading: float = 0.0, turn_fraction: float = 0.4, max_heading_rate=math.inf
    ):
        times = np.array([w.time for w in waypoints], float)
        pts = np.array([w.position for w in waypoints], float)
        heads = [initial_heading if waypoints[0].heading is None else waypoints[0].heading]
        for i in range(1, len(waypoints)):
            d = pts[i] - pts[i - 1]
            if waypoints[i].heading is not None:
                h = waypoints[i].heading
            elif math.hypot(d[1], d[2]) > 1e-6:
                h = math.atan2(-d[1], d[2])
            else:
                h = heads[-1]
            heads.append(heads[-1] + _wrap(h - heads[-1]))
        return cls(times, pts, np.array(heads), turn_fraction, max_heading_rate)

    def _leg(self, t: float) -> int:
        from bisect import bisect_right

        i = bisect_right(self._times_list, t) - 1
        return min(max(i, 0), len(self._times_list) - 1)

    @property
    def _times_list(self) -> list:
        try:
            return self.__dict__["_tl"]
        except KeyError:
            tl = [float(x) for x in self.times]
            object.__setattr__(self, "_tl", tl)
            return tl

    def state(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Commanded position (m), velocity (m/s), acceleration (m/s^2) at t (s)."""
        i = self._leg(t)
        if i >= len(self.times) - 1 or t < self.times[0]:
            p = self.points[min(i, len(self.points) - 1)] if t >= self.times[0] else self.points[0]
            return p.copy(), np.zeros(3), np.zeros(3)
        T = self.times[i + 1] - self.times[i]
        s, ds, dds = _min_jerk((t - self.times[i]) / T)
        d = self.points[i + 1] - self.points[i]
        return self.points[i] + s * d, ds / T * d, dds / T**2 * d

    def heading(self, t: float) -> tuple[float, float, float]:
        """Commanded heading (rad), its rate (rad/s) and acceleration (rad/s^2)."""
        i = self._leg(t)
        if t < self.times[0]:
            return float(self.headings[0]), 0.0, 0.0
        if i >= len(self.times) - 1:
            return float(self.headings[-1]), 0.0, 0.0
        h0, h1 = self.headings[i], self.headings[i + 1]
        d = h1 - h0
        leg = self.times[i + 1] - self.times[i]
        T = leg * self.turn_fraction
        T = max(T, 1.875 * abs(d) / self.max_heading_rate, math.sqrt(5.77 * abs(d) / self.max_heading_acc))
        T = min(leg, T)
        s, ds, dds = _min_jerk((t - self.times[i]) / T)
        return float(h0 + s * d), float(ds / T * d), float(dds / T**2 * d)
