"""Commanded trajectory from waypoints: minimum-jerk legs and a heading schedule (SI)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .refkernel import trajectory_heading, trajectory_state, trajectory_states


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

    def state(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Commanded position (m), velocity (m/s), acceleration (m/s^2) at t (s)."""
        out = np.empty((3, 3))
        trajectory_state(float(t), self.times, self.points, out)
        return out[0], out[1], out[2]

    def positions(self, ts: np.ndarray) -> np.ndarray:
        """Commanded positions (m), (n, 3), at the times ``ts`` (s)."""
        out = np.empty((len(ts), 3))
        trajectory_states(np.asarray(ts, float), self.times, self.points, out)
        return out

    def heading(self, t: float) -> tuple[float, float, float]:
        """Commanded heading (rad), its rate (rad/s) and acceleration (rad/s^2)."""
        return trajectory_heading(
            float(t),
            self.times,
            self.headings,
            self.turn_fraction,
            self.max_heading_rate,
            self.max_heading_acc,
        )
