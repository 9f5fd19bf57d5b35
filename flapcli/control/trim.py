"""The closed-form hover trim of a vehicle (no compiled code: ``flapcli derivatives`` prints it
without importing numba or scipy)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..aero.quasi_steady import QuasiSteadyConstants
from ..averaging import OperatingPoint, control_matrices_closed, hover_frequency, total_average_closed
from .allocation import persistent_matrix

__all__ = ["HoverTrim", "hover_trim"]


@dataclass(frozen=True)
class HoverTrim:
    """The hover operating point of a vehicle on the closed forms: omega0 (rad/s), the input
    bounds as increments about omega0 (``[delta_R, delta_L, d_omega_R, d_omega_L, eta_R,
    eta_L]``), the trim ``u`` that holds the actual vehicle (mean wrench [m g, 0, 0, 0, 0, 0]
    with the bias held), and B_A1, B_A2 and the persistent effectiveness P (realizable
    timing) about that trim."""

    k: QuasiSteadyConstants
    omega0: float
    B1: np.ndarray
    B2: np.ndarray
    P: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    u: np.ndarray


def hover_trim(vehicle) -> HoverTrim:
    """Closed-form trim by Newton on the cycle averages (a wing root off the CG's z, for one,
    needs a bias to cancel its persistent pitching moment: 0.72 deg per 0.1 mm for Table 2)."""
    k = QuasiSteadyConstants.from_vehicle(vehicle)
    omega0 = hover_frequency(vehicle, k)
    B1, B2 = control_matrices_closed(k, OperatingPoint.hover(omega0), "realizable")
    P = persistent_matrix(B1, B2)
    lim = vehicle.limits
    d_max = lim.delta_max_fraction * omega0
    lo, hi = lim.omega_bounds(omega0)
    lower = np.array([-d_max, -d_max, lo - omega0, lo - omega0, -lim.eta_max, -lim.eta_max])
    upper = np.array([d_max, d_max, hi - omega0, hi - omega0, lim.eta_max, lim.eta_max])
    u = np.zeros(6)
    rows = [0, 2, 3, 4, 5]
    scale = np.maximum(np.abs(lower), np.abs(upper))
    Pinv = scale[:, None] * np.linalg.pinv(P[rows] * scale[None, :])
    target = np.array([vehicle.weight, 0, 0, 0, 0, 0])
    for _ in range(20):
        op = OperatingPoint(omega0 + u[2], omega0 + u[3], u[0], u[1], u[4], u[5], u[4], u[5])
        r = target - total_average_closed(k, op, "realizable")
        if np.all(np.abs(r[rows]) <= 1e-12 * np.array([1, 1, 1e-2, 1e-2, 1e-2]) * target[0]):
            break
        u = np.clip(u + Pinv @ r[rows], lower, upper)
    # the effectiveness about the trim, not about the untrimmed hover: a trim bias, for one,
    # makes a differential bias yaw (|dMz/d(eta_R - eta_L)| = 2.2e-7 N m/rad at a 3.3 deg trim bias)
    B1, B2 = control_matrices_closed(k, op, "realizable")
    return HoverTrim(k, omega0, B1, B2, persistent_matrix(B1, B2), lower, upper, u)
