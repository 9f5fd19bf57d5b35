"""Planform integrals, span quadrature and wing frames (SI).

Planform (docs/theory/model.md, Sec. 3): chord c constant from the root to r = b, then tapering
linearly to zero at the tip r = R. Moments are about the wing root.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from .vehicle import Wing


def chord_at(wing: Wing, r: np.ndarray | float) -> np.ndarray:
    """Chord c(r) (m) at span r (m) from the root; zero outside [0, R]."""
    r = np.asarray(r, dtype=float)
    c, b, R = wing.chord, wing.taper_start, wing.length
    L = R - b
    taper = c * (R - r) / (L if L > 0 else 1.0)  # a rectangular wing (b = R) has no taper
    out = np.where(r < b, c, taper) if L > 0 else np.where(r <= R, c, 0.0)
    return np.where((r < 0) | (r > R), 0.0, out)


@dataclass(frozen=True)
class Planform:
    """Area moments of the planform.

    Attributes
    ----------
    IA : float
        Second area moment about the root, integral r^2 c(r) dr (m^4).
    I3 : float
        Third area moment about the root, integral r^3 c(r) dr (m^5).
    ycp : float
        Spanwise centre of the r^2-weighted load, integral r^3 c dr / IA (m).
    xcp : float
        Chordwise centre, -integral (c/2) r^2 c dr / IA (m); negative: it trails the spar.
    area : float
        Planform area (m^2).
    """

    IA: float
    I3: float
    ycp: float
    xcp: float
    area: float


def planform_moments(chord, taper_start, length) -> dict[str, np.ndarray]:
    """Area moments of the planform for scalars or arrays of designs (broadcast), closed form.

    Rectangle [0, b] plus a linear taper c (R - r) / L on [b, R], L = R - b. The taper's
    integrals are written with the factor L taken out (no division by L), so a rectangular
    wing, b = R, is the limit L -> 0 exactly.

    Returns
    -------
    dict of ndarray
        ``area`` (m^2), ``IA`` = integral r^2 c dr (m^4), ``I3`` = integral r^3 c dr (m^5),
        ``I2c2`` = integral r^2 c^2 dr (m^5).
    """
    c, b, R = np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in (chord, taper_start, length)))
    L = R - b
    # integral_b^R r^k (R - r) dr / L for k = 2, 3 (the factor L^2 divided out)
    IA = c * b**3 / 3 + c * L * (R**2 + 2 * R * b + 3 * b**2) / 12
    I3 = c * b**4 / 4 + c * L * (R**3 + 2 * R**2 * b + 3 * R * b**2 + 4 * b**3) / 20
    # integral r^2 c^2 dr: rectangle c^2 b^3/3; taper c^2/L^2 integral_0^L (R - s)^2 s^2 ds
    I2c2 = c**2 * b**3 / 3 + c**2 * L * (R**2 / 3 - R * L / 2 + L**2 / 5)
    return {"area": c * b + c * L / 2, "IA": IA, "I3": I3, "I2c2": I2c2}


def planform(wing: Wing) -> Planform:
    """Closed-form planform integrals of a wing (docs/theory/model.md, Sec. 3)."""
    m = {k: float(v) for k, v in planform_moments(wing.chord, wing.taper_start, wing.length).items()}
    return Planform(
        IA=m["IA"], I3=m["I3"], ycp=m["I3"] / m["IA"], xcp=-0.5 * m["I2c2"] / m["IA"], area=m["area"]
    )


def span_nodes(
    wing: Wing, points_per_piece: int, outer_points: int | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Legendre nodes (m) and weights (m) on each straight piece of the planform.

    With ``n`` points per piece, polynomials of degree 2n-1 in r integrate exactly on each
    piece, so the still-air loads (degree <= 4) are exact from n = 3. ``outer_points`` sets
    the tapered piece's count separately (default: the same); a planform with no rectangular
    piece (taper_start = 0) puts both counts on the taper.
    """
    n_in = int(points_per_piece)
    n_out = n_in if outer_points is None else int(outer_points)
    if wing.taper_start <= 0:
        n_in, n_out = 0, n_in + n_out
    nodes, weights = [], []
    for lo, hi, n in ((0.0, wing.taper_start, n_in), (wing.taper_start, wing.length, n_out)):
        if hi - lo <= 0 or n <= 0:
            continue
        x, w = gauss_legendre(n)
        nodes.append(lo + (hi - lo) * (x + 1) / 2)
        weights.append(w * (hi - lo) / 2)
    return np.concatenate(nodes), np.concatenate(weights)


@functools.lru_cache(maxsize=64)
def _gauss_legendre(n: int) -> tuple[np.ndarray, np.ndarray]:
    x, w = np.polynomial.legendre.leggauss(n)
    x.flags.writeable = False
    w.flags.writeable = False
    return x, w


def gauss_legendre(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Legendre nodes and weights on [-1, 1] (n points), computed once per n (numpy's
    ``leggauss`` solves an eigenproblem every call); read-only arrays."""
    return _gauss_legendre(int(n))


def spar_direction(phi: np.ndarray | float, side: int) -> np.ndarray:
    """Unit spar vector(s) in the body frame; ``side`` +1 right, -1 left. Shape (..., 3)."""
    phi = np.asarray(phi, dtype=float)
    return np.stack([np.zeros_like(phi), side * np.cos(phi), np.sin(phi)], axis=-1)


def stroke_tangent(phi: np.ndarray | float, side: int) -> np.ndarray:
    """d(spar)/d(phi): the unit stroke tangent in the body frame. Shape (..., 3)."""
    phi = np.asarray(phi, dtype=float)
    return np.stack([np.zeros_like(phi), -side * np.sin(phi), np.cos(phi)], axis=-1)
