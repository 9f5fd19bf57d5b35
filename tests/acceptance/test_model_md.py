"""Acceptance against published and checked numbers.

Source: docs/theory/model.md (the project's reconstruction of the paper), Sec. 10 "Stability
derivatives at hover" (12 Gauss points per planform piece, 400-point time quadrature, central
differences; converged to 4 digits) and its reference numbers for the Table 2 vehicle of
Oppenheimer, Doman & Sigthorsson, JGCD 2011.
"""

import numpy as np
import pytest

from flapcli.analysis import stability_derivatives

# (row, column, value): docs/theory/model.md's nonzero stability derivatives
REFERENCE = [
    ("Fx", "u", -1.9508e-4),
    ("Fy", "v", -1.0166e-4),
    ("Fz", "w", -2.7116e-4),
    ("Fy", "r", -8.090e-8),
    ("Fz", "q", +2.158e-7),
    ("Mx", "p", -4.8643e-8),
    ("My", "q", -3.7995e-9),
    ("Mz", "r", -2.2754e-8),
    ("My", "w", +5.8342e-8),
    ("Mz", "v", -2.1873e-8),
]
ROWS = ["Fx", "Fy", "Fz", "Mx", "My", "Mz"]
COLS = ["u", "v", "w", "p", "q", "r"]


def test_stability_derivatives_table2(paper):
    S = stability_derivatives(paper).matrix
    seen = np.zeros_like(S, dtype=bool)
    for r, c, val in REFERENCE:
        i, j = ROWS.index(r), COLS.index(c)
        # docs/theory/model.md prints 4-5 digits: agreement to 5e-4 relative
        assert S[i, j] == pytest.approx(val, rel=5e-4), (r, c)
        seen[i, j] = True
    # "all others zero to round-off": below 1e-4 of the row's largest entry
    row_max = np.max(np.abs(S), axis=1, keepdims=True)
    assert np.all(np.abs(S[~seen]) <= 1e-4 * np.broadcast_to(row_max, S.shape)[~seen])


def test_roll_damping_per_inertia(paper):
    """docs/theory/model.md: roll about x is damped at 89 1/s; dMy/dw / Iyy = +38 1/(m s)."""
    S = stability_derivatives(paper).matrix
    I = paper.inertia_diag
    assert -S[3, 3] / I[0] == pytest.approx(89, abs=1)
    assert S[4, 2] / I[1] == pytest.approx(38, abs=1)
