"""The vector model against the paper's printed Table 1 and Eq. 10 (right wing, upstroke)."""

import numpy as np
import pytest

from flapcli.aero.quasi_steady import QuasiSteadyConstants, wing_wrench


def test_right_upstroke_matches_eq10(paper):
    k = QuasiSteadyConstants.from_vehicle(paper)
    dx, hw, dz = 2e-3, 4e-3, 0.5e-3  # a nonzero dz exercises every term of Eq. 10
    k = QuasiSteadyConstants(k.kL, k.kD, k.ycp, k.xcp, k.alpha, (dx, hw, dz), k.IA)
    phi = np.linspace(-1.2, 1.2, 7)
    phidot = -np.full_like(phi, 700.0)  # upstroke: phi decreasing
    L = k.kL * phidot**2
    D = k.kD * phidot**2
    a, y, x = k.alpha, k.ycp, k.xcp
    c, s = np.cos(phi), np.sin(phi)
    F = np.stack([L, -D * s, D * c], axis=-1)  # Table 1, RW upstroke
    M = np.stack(
        [
            D * (y + hw * c + dz * s),
            L * (y * s + dz) - D * dx * c - (L * np.cos(a) + D * np.sin(a)) * x * c,
            -D * dx * s - L * (hw + y * c) - (L * np.cos(a) + D * np.sin(a)) * x * s,
        ],
        axis=-1,
    )  # Eq. 10 (w/2 = hw)
    got = wing_wrench(k, 1, phi, phidot)
    np.testing.assert_allclose(got[:, :3], F, rtol=1e-12, atol=1e-20)
    np.testing.assert_allclose(got[:, 3:], M, rtol=1e-12, atol=1e-22)


def test_table1_force_signs_all_cases(paper):
    k = QuasiSteadyConstants.from_vehicle(paper)
    phi = 0.3
    s, c = np.sin(phi), np.cos(phi)
    D = k.kD
    cases = {  # (side, sign of phidot): Table 1 [Fy, Fz] per unit phidot^2
        (1, -1): (-D * s, D * c),
        (1, 1): (D * s, -D * c),
        (-1, -1): (D * s, D * c),
        (-1, 1): (-D * s, -D * c),
    }
    for (side, sgn), (fy, fz) in cases.items():
        w = wing_wrench(k, side, np.array(phi), np.array(float(sgn)))
        assert w[0] == pytest.approx(k.kL)
        assert w[1] == pytest.approx(fy)
        assert w[2] == pytest.approx(fz)
