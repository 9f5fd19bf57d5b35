"""Blade-element truth model (paper Sec. III.B): flapping plus body translation and rotation.

Per element at span r (m) from the root, with chord c(r): the velocity of the mid-chord point
relative to still air is ``r phidot t + v_body + omega_body x p`` (body frame), taken in the
plane normal to the spar (spanwise flow ignored). The relative wind is minus that velocity.
The chord lies in that plane at the hinge angle a to the stroke plane, leading edge toward the
direction of flapping: unit chord (trailing to leading edge) ``sin(a) x + cos(a) v_hat``,
``v_hat = s t`` with s the stroke direction (-1 upstroke, +1 downstroke; it flips at stroke
reversal). Angle of attack: the smallest angle between the relative wind and the chord line
(0..90 deg). Drag acts along the relative wind; lift perpendicular to it, along the part of the
plate normal (taken on the side the wind blows toward) perpendicular to the wind (docs/theory/model.md's
rule for the four quadrants of Fig. 4). Each element's load acts at mid-chord
``p = root + r e - (c/2)(sin(a) x + cos(a) v_hat)``; moments about the CG.

This module is the plain-numpy reference. The numba kernel used in flight is
:mod:`flapcli.aero.kernels`; tests hold the two equal.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..geometry import chord_at, span_nodes, spar_direction, stroke_tangent
from ..vehicle import Vehicle
from .coefficients import drag_coefficient, lift_coefficient


@dataclass(frozen=True)
class BladeElements:
    """Span quadrature of one wing: nodes r (m), weights (m), chords c(r) (m)."""

    r: np.ndarray
    weight: np.ndarray
    chord: np.ndarray

    @classmethod
    def from_vehicle(cls, vehicle: Vehicle, n_elements: int, side: int = 1) -> BladeElements:
        """``n_elements`` Gauss points on the wing of ``side`` (+1 right, -1 left), split evenly
        over the two straight pieces of the planform (the outer piece takes the odd one; all of
        them if taper_start = 0)."""
        wing = vehicle.wing_of(side)
        r, w = span_nodes(wing, n_elements // 2, n_elements - n_elements // 2)
        return cls(r=r, weight=w, chord=chord_at(wing, r))


def truth_wing_wrench(
    vehicle: Vehicle,
    elements: BladeElements,
    side: int,
    phi: float,
    phidot: float,
    stroke_sign: float,
    v_body: np.ndarray,
    w_body: np.ndarray,
) -> np.ndarray:
    """Instantaneous body-frame wrench (6,) of one wing, numpy reference (N, N m).

    Parameters
    ----------
    elements : BladeElements
        The span quadrature of that wing (:meth:`BladeElements.from_vehicle` with ``side``).
    side : int
        +1 right, -1 left.
    phi, phidot : float
        Stroke angle (rad) and rate (rad/s).
    stroke_sign : float
        -1 during the upstroke, +1 during the downstroke (sets the chord's orientation).
    v_body, w_body : array_like (3,)
        Body translational velocity (m/s) and rotational velocity (rad/s), body frame.
    """
    a = vehicle.wing_of(side).alpha
    e = spar_direction(phi, side)
    t = stroke_tangent(phi, side)
    x_hat = np.array([1.0, 0.0, 0.0])
    v_hat = stroke_sign * t
    chord_dir = np.sin(a) * x_hat + np.cos(a) * v_hat
    normal = np.cos(a) * x_hat - np.sin(a) * v_hat
    r = elements.r[:, None]
    c = elements.chord[:, None]
    p = vehicle.root(side) + r * e - 0.5 * c * chord_dir
    vel = r * phidot * t + np.asarray(v_body) + np.cross(np.asarray(w_body), p)
    vel = vel - (vel @ e)[:, None] * e
    wind = -vel
    speed2 = np.sum(wind**2, axis=1)
    speed = np.sqrt(speed2)
    safe = np.where(speed > 0, speed, 1.0)
    w_hat = wind / safe[:, None]
    cos_aoa = np.clip(np.abs(w_hat @ chord_dir), 0.0, 1.0)
    aoa = np.arccos(cos_aoa)
    # lift direction: the part of the plate normal (taken on the side the wind blows toward)
    # perpendicular to the wind. In the plane normal to the spar, w = (w.c) c + (w.n) n, so
    # that part is |w.c| sgn(w.n) n - |w.n| sgn(w.c) c (unit length, well conditioned).
    wc = w_hat @ chord_dir
    wn = w_hat @ normal
    sn = np.where(wn >= 0, 1.0, -1.0)
    sc = np.where(wc >= 0, 1.0, -1.0)
    lift_dir = (np.abs(wc) * sn)[:, None] * normal - (np.abs(wn) * sc)[:, None] * chord_dir
    lift_dir = np.where((cos_aoa > 1e-12)[:, None], lift_dir, 0.0)
    q = 0.5 * vehicle.air_density * speed2 * c[:, 0] * elements.weight
    dF = q[:, None] * (drag_coefficient(aoa)[:, None] * w_hat + lift_coefficient(aoa)[:, None] * lift_dir)
    dF = np.where(speed[:, None] > 0, dF, 0.0)
    return np.concatenate([dF.sum(axis=0), np.cross(p, dF).sum(axis=0)])
