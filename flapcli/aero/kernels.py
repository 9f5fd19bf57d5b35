"""Numba kernels of the aerodynamic models on plain float arrays (no allocations inside).

Wing parameters for one integration interval, per wing (row of a (2, 6) array):
``[A, Omega, phase0, t_start, offset, stroke_sign]`` so that, for t in the interval,
``phi = A cos(Omega (t - t_start) + phase0) + offset``,
``phidot = -A Omega sin(Omega (t - t_start) + phase0)``.

Vehicle constants (1-D array, see :data:`CONST_FIELDS`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

CONST_FIELDS = ("rho", "alpha", "kL", "kD", "ycp", "xcp", "dx", "hw", "dz")
DEG = math.pi / 180.0


@njit(cache=True, fastmath=False)
def wing_kinematics(wp, t):
    """(phi, phidot) of one wing from its interval parameters ``wp`` (6,) at time t (s)."""
    arg = wp[1] * (t - wp[3]) + wp[2]
    return wp[0] * math.cos(arg) + wp[4], -wp[0] * wp[1] * math.sin(arg)


@njit(cache=True, inline="always")
def add_load(out, px, py, pz, fx, fy, fz):
    """Add a force (N) acting at p (m from the CG) and its moment p x F to ``out`` (6,)."""
    out[0] += fx
    out[1] += fy
    out[2] += fz
    out[3] += py * fz - pz * fy
    out[4] += pz * fx - px * fz
    out[5] += px * fy - py * fx


@njit(cache=True)
def truth_wing_accumulate(side, phi, phidot, s, vb, wb, r_nodes, weights, chords, const, out):
    """Add the truth-model wrench of one wing to ``out`` (6,). See flapcli.aero.truth."""
    rho, a = const[0], const[1]
    dx, hw, dz = const[6], const[7], const[8]
    sa, ca = math.sin(a), math.cos(a)
    cph, sph = math.cos(phi), math.sin(phi)
    # spar e, tangent t (body frame); e_x = 0, t_x = 0
    ey, ez = side * cph, sph
    ty, tz = -side * sph, cph
    # chord direction (TE -> LE) and plate normal, both in the plane normal to e
    cx, cy, cz = sa, ca * s * ty, ca * s * tz
    nx, ny, nz = ca, -sa * s * ty, -sa * s * tz
    ry = side * hw
    for j in range(r_nodes.shape[0]):
        r = r_nodes[j]
        c = chords[j]
        half = 0.5 * c
        px = dx - half * cx
        py = ry + r * ey - half * cy
        pz = dz + r * ez - half * cz
        # velocity: flapping + translation + rotation
        vx = vb[0] + wb[1] * pz - wb[2] * py
        vy = r * phidot * ty + vb[1] + wb[2] * px - wb[0] * pz
        vz = r * phidot * tz + vb[2] + wb[0] * py - wb[1] * px
        ve = vy * ey + vz * ez
        vy -= ve * ey
        vz -= ve * ez
        wx, wy, wz = -vx, -vy, -vz
        sp2 = wx * wx + wy * wy + wz * wz
        if sp2 <= 0.0:
            continue
        inv = 1.0 / math.sqrt(sp2)
        wx *= inv
        wy *= inv
        wz *= inv
        wc = wx * cx + wy * cy + wz * cz
        dotc = abs(wc)
        if dotc > 1.0:
            dotc = 1.0
        aoa_deg = math.acos(dotc) / DEG
        CL = 0.225 + 1.58 * math.sin((2.13 * aoa_deg - 7.2) * DEG)
        CD = 1.92 - 1.55 * math.cos((2.04 * aoa_deg - 9.82) * DEG)
        # lift: the part of the plate normal (on the side the wind blows toward) perpendicular
        # to the wind. Wind, chord and normal all lie in the plane normal to the spar, where
        # w = (w.c) c + (w.n) n, so that part is |w.c| sgn(w.n) n - |w.n| sgn(w.c) c: unit length,
        # with no cancellation when the wind is nearly normal to the plate.
        dn = wx * nx + wy * ny + wz * nz
        if dotc > 1e-12:
            sn = 1.0 if dn >= 0.0 else -1.0
            sc = 1.0 if wc >= 0.0 else -1.0
            an = abs(dn)
            lx = dotc * sn * nx - an * sc * cx
            ly = dotc * sn * ny - an * sc * cy
            lz = dotc * sn * nz - an * sc * cz
        else:
            lx, ly, lz = 0.0, 0.0, 0.0
        q = 0.5 * rho * sp2 * c * weights[j]
        fx = q * (CD * wx + CL * lx)
        fy = q * (CD * wy + CL * ly)
        fz = q * (CD * wz + CL * lz)
        add_load(out, px, py, pz, fx, fy, fz)


@njit(cache=True)
def truth_wing_power_accumulate(side, phi, phidot, s, vb, wb, r_nodes, weights, chords, const, out):
    """Add the truth-model aerodynamic power (W) of one wing to ``out`` (2,).

    Same arguments as :func:`truth_wing_accumulate`. Each blade element's force is the one that
    kernel computes (it is called element by element, so the aerodynamic law exists once);
    the element's mid-chord point moves at ``v = r phidot t + v_body + w_body x p``.

    * ``out[0]`` += flapping power ``-sum F . (r phidot t)``: the rate at which the wing's
      rotation about its root does work against the air, i.e. what the actuator supplies
      (massless wings, no elastic storage). It can be negative when the body's motion drives
      the wing.
    * ``out[1]`` += power into the air ``-sum F . v``: drag times the relative speed of each
      element (lift does no work in the air's frame), never negative. The difference from
      ``out[0]`` is the aerodynamic power delivered to the body, ``sum F . (v_body + w_body x p)``.

    With the body at rest both are equal.
    """
    dx, hw, dz = const[6], const[7], const[8]
    sa, ca = math.sin(const[1]), math.cos(const[1])
    cph, sph = math.cos(phi), math.sin(phi)
    ey, ez = side * cph, sph
    ty, tz = -side * sph, cph
    cx, cy, cz = sa, ca * s * ty, ca * s * tz
    ry = side * hw
    load = np.empty(6)
    for j in range(r_nodes.shape[0]):
        for i in range(6):
            load[i] = 0.0
        truth_wing_accumulate(
            side,
            phi,
            phidot,
            s,
            vb,
            wb,
            r_nodes[j : j + 1],
            weights[j : j + 1],
            chords[j : j + 1],
            const,
            load,
        )
        r = r_nodes[j]
        half = 0.5 * chords[j]
        px = dx - half * cx
        py = ry + r * ey - half * cy
        pz = dz + r * ez - half * cz
        vy_flap = r * phidot * ty
        vz_flap = r * phidot * tz
        vx = vb[0] + wb[1] * pz - wb[2] * py
        vy = vy_flap + vb[1] + wb[2] * px - wb[0] * pz
        vz = vz_flap + vb[2] + wb[0] * py - wb[1] * px
        out[0] -= load[1] * vy_flap + load[2] * vz_flap
        out[1] -= load[0] * vx + load[1] * vy + load[2] * vz


@njit(cache=True)
def quasi_steady_wing_accumulate(side, phi, phidot, s, const, out):
    """Add the simplified-model wrench (Table 1, Eq. 10) of one wing to ``out`` (6,)."""
    a, kL, kD, ycp, xcp = const[1], const[2], const[3], const[4], const[5]
    dx, hw, dz = const[6], const[7], const[8]
    q = phidot * phidot
    cph, sph = math.cos(phi), math.sin(phi)
    ey, ez = side * cph, sph
    ty, tz = -side * sph, cph
    fx = kL * q
    fy = -kD * q * s * ty
    fz = -kD * q * s * tz
    sa, ca = math.sin(a), math.cos(a)
    px = dx + xcp * sa
    py = side * hw + ycp * ey + xcp * ca * s * ty
    pz = dz + ycp * ez + xcp * ca * s * tz
    add_load(out, px, py, pz, fx, fy, fz)


def constants_array(vehicle) -> np.ndarray:
    """Vehicle constants for the kernels, in the order of :data:`CONST_FIELDS`."""
    from .quasi_steady import QuasiSteadyConstants

    k = QuasiSteadyConstants.from_vehicle(vehicle)
    dx, hw, dz = vehicle.wing_root
    return np.array(
        [vehicle.air_density, vehicle.wing.alpha, k.kL, k.kD, k.ycp, k.xcp, dx, hw, dz], dtype=np.float64
    )
