"""Small dense linear algebra and special functions on numpy alone.

The flight path (controller design, closed-form averages) needs a matrix exponential, a
discrete algebraic Riccati solution and four Bessel/Struve values; importing scipy for them
costs a fresh ``flapcli fly`` about 0.15 s of its 2 s. These are the textbook algorithms,
tested against scipy (``tests/unit/test_linalg.py``):

* :func:`expm`: scaling and squaring with the [13/13] Pade approximant (Higham 2005, the
  algorithm of ``scipy.linalg.expm``);
* :func:`solve_discrete_are`: the structure-preserving doubling algorithm (Chu, Fan, Lin and
  Wang 2004), quadratically convergent when (A, B) is stabilisable and (A, Q) detectable, the
  conditions of the unique stabilising solution;
* :func:`bessel_j`, :func:`struve_h`: power series for |x| <= 4 (cancellation costs at most
  e^4 ulps there), scipy beyond.
"""

from __future__ import annotations

import math

import numpy as np

# Pade [13/13] coefficients and the 1-norm bounds theta_m below which degree m suffices
_B13 = (
    64764752532480000.0, 32382376266240000.0, 7771770303897600.0, 1187353796428800.0,
    129060195264000.0, 10559470521600.0, 670442572800.0, 33522128640.0, 1323241920.0,
    40840800.0, 960960.0, 16380.0, 182.0, 1.0,
)  # fmt: skip
_PADE = {
    3: (120.0, 60.0, 12.0, 1.0),
    5: (30240.0, 15120.0, 3360.0, 420.0, 30.0, 1.0),
    7: (17297280.0, 8648640.0, 1995840.0, 277200.0, 25200.0, 1512.0, 56.0, 1.0),
    9: (
        17643225600.0, 8821612800.0, 2075673600.0, 302702400.0, 30270240.0, 2162160.0,
        110880.0, 3960.0, 90.0, 1.0,
    ),
}  # fmt: skip
_THETA = {3: 1.495585217958292e-2, 5: 2.539398330063230e-1, 7: 9.504178996162932e-1, 9: 2.097847961257068e0}
_THETA13 = 5.371920351148152


def expm(a: np.ndarray) -> np.ndarray:
    """Matrix exponential of a square real matrix (Higham 2005, scaling and squaring)."""
    a = np.asarray(a, dtype=float)
    n = a.shape[0]
    if a.shape != (n, n):
        raise ValueError("expm needs a square matrix")
    ident = np.eye(n)
    norm = np.linalg.norm(a, 1)
    if not math.isfinite(norm):
        return np.full((n, n), math.nan)
    for m in (3, 5, 7, 9):
        if norm <= _THETA[m]:
            b = _PADE[m]
            a2 = a @ a
            u_even = b[1] * ident
            v = b[0] * ident
            power = ident
            for k in range(1, m // 2 + 1):
                power = power @ a2
                u_even = u_even + b[2 * k + 1] * power
                v = v + b[2 * k] * power
            u = a @ u_even
            return np.linalg.solve(v - u, v + u)
    s = max(0, math.ceil(math.log2(norm / _THETA13)))
    a = a / 2.0**s
    b = _B13
    a2 = a @ a
    a4 = a2 @ a2
    a6 = a4 @ a2
    u = a @ (a6 @ (b[13] * a6 + b[11] * a4 + b[9] * a2) + b[7] * a6 + b[5] * a4 + b[3] * a2 + b[1] * ident)
    v = a6 @ (b[12] * a6 + b[10] * a4 + b[8] * a2) + b[6] * a6 + b[4] * a4 + b[2] * a2 + b[0] * ident
    r = np.linalg.solve(v - u, v + u)
    for _ in range(s):
        r = r @ r
    return r


def solve_discrete_are(
    a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray, tol: float = 1e-14, max_iter: int = 100
) -> np.ndarray:
    """The stabilising solution X of ``X = A'XA - A'XB (R + B'XB)^-1 B'XA + Q``.

    Structure-preserving doubling: ``A_{k+1} = A_k W^-1 A_k``, ``G_{k+1} = G_k + A_k W^-1 G_k
    A_k'``, ``H_{k+1} = H_k + A_k' H_k W^-1 A_k`` with ``W = I + G_k H_k``, from ``A_0 = A``,
    ``G_0 = B R^-1 B'``, ``H_0 = Q``; ``H_k`` converges to X quadratically.

    Raises
    ------
    np.linalg.LinAlgError
        When the iteration does not converge (no stabilising solution).
    """
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    ak = a.copy()
    gk = b @ np.linalg.solve(np.asarray(r, dtype=float), b.T)
    hk = np.asarray(q, dtype=float).copy()
    gk = 0.5 * (gk + gk.T)
    hk = 0.5 * (hk + hk.T)
    with np.errstate(over="ignore", invalid="ignore"):
        return _doubling(ak, gk, hk, tol, max_iter)


def _doubling(ak, gk, hk, tol, max_iter):
    ident = np.eye(ak.shape[0])
    for _ in range(max_iter):
        w = ident + gk @ hk
        wa = np.linalg.solve(w, ak)  # W^-1 A_k
        wg = np.linalg.solve(w, gk)  # W^-1 G_k
        h_next = hk + ak.T @ hk @ wa
        gk = gk + ak @ wg @ ak.T
        ak = ak @ wa
        gk = 0.5 * (gk + gk.T)
        h_next = 0.5 * (h_next + h_next.T)
        if not np.all(np.isfinite(h_next)) or np.linalg.norm(h_next, 1) > 1e150:
            break
        done = np.linalg.norm(h_next - hk, 1) <= tol * np.linalg.norm(h_next, 1)
        hk = h_next
        if done:
            return hk
    raise np.linalg.LinAlgError("discrete Riccati equation: no stabilising solution found")


_SERIES_LIMIT = 4.0


def _series(x: float, t0: float, ratio_shift: tuple[float, float]) -> float:
    """Sum of t_0 prod_k (-(x/2)^2 / ((k + s1) (k + s2)))."""
    q = -0.25 * x * x
    s1, s2 = ratio_shift
    term, total, k = t0, t0, 0
    while True:
        term *= q / ((k + s1) * (k + s2))
        total += term
        k += 1
        if abs(term) <= 1e-17 * abs(total) and k > 2:
            return total


def bessel_j(n: int, x: float) -> float:
    """Bessel function of the first kind J_n(x), n = 0 or 1."""
    x = float(x)
    if abs(x) > _SERIES_LIMIT:
        from scipy import special

        return float(special.jv(n, x))
    return _series(x, (0.5 * x) ** n / math.factorial(n), (1.0, n + 1.0))


def struve_h(n: int, x: float) -> float:
    """Struve function H_n(x), n = 0 or 1."""
    x = float(x)
    if abs(x) > _SERIES_LIMIT:
        from scipy import special

        return float(special.struve(n, x))
    t0 = (0.5 * x) ** (n + 1) / (math.gamma(1.5) * math.gamma(n + 1.5))
    return _series(x, t0, (1.5, n + 1.5))
