"""Sane-Dickinson quasi-steady force coefficients (paper Eq. 22), angle of attack in radians."""

from __future__ import annotations

import numpy as np


def lift_coefficient(alpha: np.ndarray | float) -> np.ndarray:
    """C_L(alpha) = 0.225 + 1.58 sin(2.13 alpha_deg - 7.2 deg); alpha in rad."""
    a_deg = np.rad2deg(alpha)
    return np.asarray(0.225 + 1.58 * np.sin(np.deg2rad(2.13 * a_deg - 7.2)))


def drag_coefficient(alpha: np.ndarray | float) -> np.ndarray:
    """C_D(alpha) = 1.92 - 1.55 cos(2.04 alpha_deg - 9.82 deg); alpha in rad."""
    a_deg = np.rad2deg(alpha)
    return np.asarray(1.92 - 1.55 * np.cos(np.deg2rad(2.04 * a_deg - 9.82)))
