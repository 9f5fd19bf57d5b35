"""Numba kernels of the aerodynamic models on plain float arrays (no allocations inside).

Wing parameters for one integration interval, per wing (row of a (2, 6) array):
``[A, Omega, phase0, t_start, offset, stroke_sign]`` so that, for t in the interval,
``phi = A cos(Omega (t - t_start) + phase0) + offset``,
``phidot = -A Omega sin(Omega (t - t_start) + phase0)``.

Vehicle constants of one wing (1-D array, see :data:`CONST_FIELDS`; the root in the mirrored
form: the wing on ``side`` has its root at ``(dx, side * hw, dz)`` from the CG). The flight
kernel holds one row per wing (right, left), so that the wings of an asymmetric vehicle differ.
"""

from __future__ import annotations

import math

import numpy as np

from ..jit import njit

CONST_FIELDS = ("rho", "alpha", "kL", "kD", "ycp", "xcp", "dx", "hw", "dz")
DEG = math.pi / 180.0
#: floating-point freedoms of the hot kernels: reassociation and contraction (vectorised
#: sums, fused multiply-add), reciprocals, fast libm; NaN and inf keep their meaning (a
#: diverging flight is still seen as one). 25-30 % faster; results move by ulps.
#: Not "nsz" (no signed zeros): with it beside reassoc/contract, a kernel compiled in this
#: process and the same kernel loaded from numba's cache gave results 1e-15 apart (a cold
#: cache flew a mission differently from a warm one); without it they are bit-identical
#: (tests/unit/test_kernel_cache.py), at no measured cost.
FASTMATH = {"arcp", "contract", "afn", "reassoc"}


@njit(cache=True, fastmath=False)
def wing_kinematics(wp, t):
    """(phi, phidot) of one wing from its interval parameters ``wp`` (6,) at time t (s)."""
    arg = wp[1] * (t - wp[3]) + wp[2]
    return wp[0] * math.cos(arg) + wp[4], -wp[0] * wp[1] * math.sin(arg)


@njit(cache=True, inline="always", fastmath=FASTMATH)
def add_load(out, px, py, pz, fx, fy, fz):
    """Add a force (N) acting at p (m from the CG) and its moment p x F to ``out`` (6,)."""
    out[0] += fx
    out[1] += fy
    out[2] += fz
    out[3] += py * fz - pz * fy
    out[4] += pz * fx - px * fz
    out[5] += px * fy - py * fx


@njit(cache=True, fastmath=FASTMATH)
def truth_wing_accumulate(side, phi, phidot, s, vb, wb, r_nodes, weights, chords, const, out):
    """Add the truth-model wrench of one wing to ``out`` (6,) (N, N m); when ``out`` has 8
    entries, also the wing's aerodynamic power (W): ``out[6]`` the flapping power, ``out[7]``
    the power into the air (see :func:`truth_wing_power_accumulate`). See flapcli.aero.truth.

    Written for speed, equal to the numpy reference to round-off (tested): the chord c and the
    plate normal n span the plane normal to the spar, so each element's relative wind (with its
    spanwise part dropped) is ``W_c c + W_n n`` and its load ``f_c c + f_n n``; both
    components are linear in the element's span r and half-chord, so per element only two dot
    products remain, and the moments follow from five sums:
    ``M = root x F + e x (sum r f_c c + sum r f_n n) - (sum (c/2) f_n) (c x n)``.
    The flapping velocity of an element is ``r phidot t`` with ``t . c = s cos(alpha)`` and
    ``t . n = -s sin(alpha)``, so the flapping power is
    ``-phidot s (cos(alpha) sum r f_c - sin(alpha) sum r f_n)``; the power into the air is
    ``sum (f_c W_c + f_n W_n)`` (the load has no spanwise part).
    """
    rho, a = const[0], const[1]
    dx, hw, dz = const[6], const[7], const[8]
    sa, ca = math.sin(a), math.cos(a)
    cph, sph = math.cos(phi), math.sin(phi)
    ry = side * hw
    # spar e, tangent t (body frame); e_x = 0, t_x = 0
    ey, ez = side * cph, sph
    ty, tz = -side * sph, cph
    # chord direction (TE -> LE) and plate normal, both in the plane normal to e
    cx, cy, cz = sa, ca * s * ty, ca * s * tz
    nx, ny, nz = ca, -sa * s * ty, -sa * s * tz
    # velocity of the element's mid-chord point p = root + r e - (c/2) c_hat:
    # v = [vb + w x root] + r [phidot t + w x e] + (c/2) [-(w x c_hat)]
    w0, w1, w2 = wb[0], wb[1], wb[2]
    v0x = vb[0] + w1 * dz - w2 * ry
    v0y = vb[1] + w2 * dx - w0 * dz
    v0z = vb[2] + w0 * ry - w1 * dx
    vrx = w1 * ez - w2 * ey
    vry = phidot * ty - w0 * ez
    vrz = phidot * tz + w0 * ey
    vhx = -(w1 * cz - w2 * cy)
    vhy = -(w2 * cx - w0 * cz)
    vhz = -(w0 * cy - w1 * cx)
    # the wind (minus the velocity) along c and n, as W = A0 + r A1 + (c/2) A2
    c0 = -(v0x * cx + v0y * cy + v0z * cz)
    c1 = -(vrx * cx + vry * cy + vrz * cz)
    c2 = -(vhx * cx + vhy * cy + vhz * cz)
    n0 = -(v0x * nx + v0y * ny + v0z * nz)
    n1 = -(vrx * nx + vry * ny + vrz * nz)
    n2 = -(vhx * nx + vhy * ny + vhz * nz)
    q0 = 0.5 * rho
    sc_ = 0.0  # sum f_c
    sn_ = 0.0  # sum f_n
    rc_ = 0.0  # sum r f_c
    rn_ = 0.0  # sum r f_n
    hn_ = 0.0  # sum (c/2) f_n
    pa_ = 0.0  # sum f . W (power into the air)
    for j in range(r_nodes.shape[0]):
        r = r_nodes[j]
        chord = chords[j]
        half = 0.5 * chord
        Wc = c0 + r * c1 + half * c2
        Wn = n0 + r * n1 + half * n2
        sp2 = Wc * Wc + Wn * Wn
        if sp2 <= 0.0:
            continue
        inv = 1.0 / math.sqrt(sp2)
        wc = Wc * inv
        wn = Wn * inv
        dotc = abs(wc)
        if dotc > 1.0:
            dotc = 1.0
        aoa = math.acos(dotc)
        CL = 0.225 + 1.58 * math.sin(2.13 * aoa - 7.2 * DEG)
        CD = 1.92 - 1.55 * math.cos(2.04 * aoa - 9.82 * DEG)
        # lift: the part of the plate normal (on the side the wind blows toward) perpendicular
        # to the wind: |w.c| sgn(w.n) n - |w.n| sgn(w.c) c, unit length, no cancellation when
        # the wind is nearly normal to the plate
        if dotc > 1e-12:
            lc = -abs(wn) * (1.0 if wc >= 0.0 else -1.0)
            ln = dotc * (1.0 if wn >= 0.0 else -1.0)
        else:
            lc, ln = 0.0, 0.0
        q = q0 * sp2 * chord * weights[j]
        fc = q * (CD * wc + CL * lc)
        fn = q * (CD * wn + CL * ln)
        sc_ += fc
        sn_ += fn
        rc_ += r * fc
        rn_ += r * fn
        hn_ += half * fn
        pa_ += fc * Wc + fn * Wn
    if sc_ == 0.0 and sn_ == 0.0:
        return
    if out.shape[0] >= 8:
        out[6] -= phidot * s * (ca * rc_ - sa * rn_)
        out[7] += pa_
    fx = sc_ * cx + sn_ * nx
    fy = sc_ * cy + sn_ * ny
    fz = sc_ * cz + sn_ * nz
    # e x (rc c + rn n) with e = (0, ey, ez); c x n
    gx = rc_ * cx + rn_ * nx
    gy = rc_ * cy + rn_ * ny
    gz = rc_ * cz + rn_ * nz
    cnx = cy * nz - cz * ny
    cny = cz * nx - cx * nz
    cnz = cx * ny - cy * nx
    out[0] += fx
    out[1] += fy
    out[2] += fz
    out[3] += ry * fz - dz * fy + (ey * gz - ez * gy) - hn_ * cnx
    out[4] += dz * fx - dx * fz + (ez * gx) - hn_ * cny
    out[5] += dx * fy - ry * fx + (-ey * gx) - hn_ * cnz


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


@njit(cache=True)
def integrate_power_nodes(sides, params, tt, wq, body, r_nodes, weights, chords, const):
    """Sum over the nodes of weight times the truth-model power (flapping, into the air)."""
    acc = np.zeros(2)
    out = np.zeros(2)
    vb = np.empty(3)
    wb = np.empty(3)
    for k in range(tt.shape[0]):
        phi, phidot = wing_kinematics(params[k], tt[k])
        for i in range(3):
            vb[i] = body[k, i]
            wb[i] = body[k, 3 + i]
        out[0] = 0.0
        out[1] = 0.0
        truth_wing_power_accumulate(
            int(sides[k]), phi, phidot, params[k, 5], vb, wb, r_nodes, weights, chords, const, out
        )
        acc[0] += wq[k] * out[0]
        acc[1] += wq[k] * out[1]
    return acc


def constants_array(vehicle, side: int = 1) -> np.ndarray:
    """Constants of one wing (+1 right, -1 left) for the kernels, in the order of
    :data:`CONST_FIELDS`."""
    from .quasi_steady import QuasiSteadyConstants

    k = QuasiSteadyConstants.of_wing(vehicle, side)
    dx, hw, dz = k.root
    return np.array([vehicle.air_density, k.alpha, k.kL, k.kD, k.ycp, k.xcp, dx, hw, dz], dtype=np.float64)


def wing_constants(vehicle) -> np.ndarray:
    """Both wings' constants (2, 9): row 0 the right wing, row 1 the left."""
    return np.stack([constants_array(vehicle, 1), constants_array(vehicle, -1)])
