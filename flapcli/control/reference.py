"""Commanded trajectory from waypoints: minimum-jerk legs and a heading schedule (SI)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .refkernel import position_errors, trajectory_heading, trajectory_state, trajectory_states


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


class TrackingObserver:
    """Running position-error statistics of a flight against a :class:`Trajectory`, fed with
    the rows the flight loop records (:class:`flapcli.sim.Recorder`: time, then the state).

    Attributes
    ----------
    rows : int
        Rows seen.
    sum_sq : float
        Sum of the squared position errors (m^2).
    max : float
        Largest position error (m).
    """

    def __init__(self, trajectory: Trajectory):
        self.trajectory = trajectory
        self.rows = 0
        self.sum_sq = 0.0
        self.max = 0.0

    def __call__(self, rows: np.ndarray) -> None:
        """Take a chunk of recorded rows (n, >= 4): time (s) and position (m) first."""
        if rows.shape[0] == 0:
            return
        tr, err = self.trajectory, np.empty(rows.shape[0])
        position_errors(np.ascontiguousarray(rows, dtype=float), tr.times, tr.points, err)
        self.rows += err.size
        self.sum_sq += float(err @ err)
        self.max = max(self.max, float(err.max()))

    def result(self) -> dict:
        """``rows``, ``sum_sq`` (m^2) and ``max`` (m)."""
        return {"rows": self.rows, "sum_sq": self.sum_sq, "max": self.max}
