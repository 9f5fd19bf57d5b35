"""The simplified model on a free body: the rocking within a wingbeat and the loads it rectifies.

The simplified model's loads (:func:`flapcli.aero.quasi_steady.wing_wrench`) depend on each
wing's stroke rate alone, so its cycle averages do not depend on the body's motion nor on when
one wing flaps relative to the other (each wing's mean is over its own cycle). A real body is
free: the loads swing within every wingbeat with zero mean (the drag reverses at each stroke
reversal), and the body rocks. Rocking moves the wings through the air, which changes their
airspeed, and a speed-squared load rectifies a speed that oscillates with the stroke into a
mean.

This module takes that one step further than the simplified model, with nothing else added:

* **airspeed**: a wing's load is the simplified model's at the stroke rate relative to the air,
  ``phidot + (t . v_cp) / ycp``, with ``v_cp = v + w x r_cp`` the velocity of the wing's
  centre of pressure (spanwise position ``root + ycp spar``) that the body's velocity ``v`` and
  rate ``w`` give, and ``t`` the stroke tangent (the simplified model knows only the speed
  along the stroke; the velocity normal to the stroke plane, which changes the angle of attack
  in the blade-element model, is not seen);
* **rocking**: the periodic zero-mean body motion those loads drive, ``M x' = W(t, x) -
  <W>``, with ``M`` the rigid body's mass and principal moments (first order: no gyroscopic
  terms) and ``<W>`` the cycle mean (which the cycle-mean dynamics carry).

What it gives the controller design (:func:`phase_loads`): with the wings in phase the rocking
of a mirror-symmetric vehicle is symmetric and rectifies into nothing new about the
antisymmetric axes. A phase difference ``theta`` between the wings unbalances their drag
within the wingbeat: the body rocks about its stroke-plane normal (x), which adds airspeed to
one wing and takes it from the other in step with the stroke, and speed-squared lift makes a
mean moment about z (and speed-squared drag a side force). The derivative
``d<W>/d(theta)`` is the yaw actuator the phase is. For the paper's vehicle it gives
dMz/dtheta = +8.6e-7 N m/rad, rocking of +-1.3 rad/s about x at theta = 0.05, scaling as
1/Ixx (docs/guides/controller-design-models.md compares it with the blade-element model's).

Numerics: a uniform grid of ``n`` points over the wingbeat (the loads are continuous and
once differentiable in time: the drag's direction flips where its magnitude is zero), the
rocking by a fixed-point iteration in the Fourier domain preconditioned by the cycle-mean
damping (contracting whatever the damping: the light, long-winged vehicles are damped faster
than they flap), central differences in theta.
"""

from __future__ import annotations

import math

import numpy as np

from .aero.quasi_steady import QuasiSteadyConstants, wing_wrench_on
from .geometry import spar_direction, stroke_tangent
from .kinematics import StrokeCycle

SIDES = (1, -1)  # right, left


def _wing_frame(side: int, phi) -> tuple[np.ndarray, np.ndarray]:
    """One wing's spar direction and stroke tangent (n, 3) at its stroke angles ``phi`` (n,):
    fixed over the rocking orbit's iterations, so computed once."""
    return spar_direction(phi, side), stroke_tangent(phi, side)


def _wing_wrench_moving(k: QuasiSteadyConstants, side: int, frame, phidot, x) -> np.ndarray:
    """One wing's simplified-model wrench (n, 6) with the body moving at ``x`` (n, 6): body
    velocity and rate; the stroke rate taken relative to the air at the centre of pressure.
    ``frame`` is the wing's (spar, tangent) at its stroke angles (:func:`_wing_frame`)."""
    kw = k.of(side)
    spar, tangent = frame
    r_cp = k.root_of(side) + kw.ycp * spar
    v_cp = x[:, :3] + np.cross(x[:, 3:], r_cp)
    along = np.einsum("ij,ij->i", v_cp, tangent)
    return wing_wrench_on(k, side, spar, tangent, phidot + along / kw.ycp)


def rocking_orbit(
    k: QuasiSteadyConstants,
    mass: float,
    inertia,
    cycles: dict,
    theta: float = 0.0,
    n: int = 256,
    tol: float = 1e-10,
    max_iter: int = 200,
    mean=None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The periodic zero-mean body motion (module docstring) of one wingbeat of the two wings'
    ``cycles`` ({+1: StrokeCycle, -1: StrokeCycle}, same period), the left wing flapping
    ``theta`` (rad of wingbeat phase) behind the right, about a mean body motion ``mean`` (6,)
    (velocity m/s and rate rad/s, body axes; default at rest).

    Returns the times (n,) (s, from the right wing's cycle start), the body motion (n, 6)
    (velocity m/s, rate rad/s, body axes) and the cycle-mean wrench (6,) (N, N m)."""
    T = cycles[1].period
    omega = 2 * math.pi / T
    t = (np.arange(n) + 0.5) * (T / n)
    wing_t = {1: t, -1: np.mod(t - theta / omega, T)}
    phi = {s: cycles[s].position(wing_t[s]) for s in SIDES}
    phidot = {s: cycles[s].rate(wing_t[s]) for s in SIDES}
    frame = {s: _wing_frame(s, phi[s]) for s in SIDES}

    xbar = np.zeros(6) if mean is None else np.asarray(mean, float)

    def loads(x):
        return sum(_wing_wrench_moving(k, s, frame[s], phidot[s], x + xbar) for s in SIDES)

    M = np.concatenate([np.full(3, float(mass)), np.asarray(inertia, float)])
    x = np.zeros((n, 6))
    # cycle-mean damping d<W>/dx at rest, the preconditioner: (i k omega M - C) x_k = (W - C x)_k
    C = np.zeros((6, 6))
    for j in range(6):
        h = 1e-4 if j < 3 else 1e-2
        e = np.zeros((n, 6))
        e[:, j] = h
        C[:, j] = (loads(e) - loads(-e)).mean(axis=0) / (2 * h)
    harm = np.arange(1, n // 2 + 1)
    lhs = 1j * omega * harm[:, None, None] * np.diag(M)[None] - C[None]
    for _ in range(max_iter):
        rhs = np.fft.rfft(loads(x) - x @ C.T, axis=0)[1:]
        xk = np.zeros((n // 2 + 1, 6), complex)
        xk[1:] = np.linalg.solve(lhs, rhs[..., None])[..., 0]
        new = np.fft.irfft(xk, n=n, axis=0)
        step = np.max(np.abs(new - x) * np.concatenate([np.full(3, 1.0), np.full(3, 1e-2)]))
        x = new
        if step < tol:
            break
    return t, x, loads(x).mean(axis=0)


def attitude_rocking(t: np.ndarray, x: np.ndarray) -> float:
    """Peak-to-peak attitude (rad) within the wingbeat of a rocking orbit (``t``, ``x`` from
    :func:`rocking_orbit`; uniform grid): the zero-mean body rates integrated (rectangle rule on
    the grid), the largest of the three axes."""
    angle = np.cumsum(x[:, 3:], axis=0) * (t[1] - t[0])
    return float(np.max(angle.max(axis=0) - angle.min(axis=0)))


def held_cycles(omega: float, u) -> dict:
    """Both wings' cycles with the split cycle and bias of the inputs ``u`` ([delta_R, delta_L,
    d_omega_R, d_omega_L, eta_R, eta_L], rad/s and rad), the bias held, both at the frequency
    ``omega`` (rad/s; wings at unequal frequencies slip in phase and share no wingbeat, so a
    caller passes their mean)."""
    return {
        1: StrokeCycle(omega, float(u[0]), float(u[4])),
        -1: StrokeCycle(omega, float(u[1]), float(u[5])),
    }


def phase_loads(
    k: QuasiSteadyConstants, mass: float, inertia, cycles: dict, theta: float = 0.05, n: int = 256
) -> np.ndarray:
    """d(cycle-mean wrench)/d(theta) (6,) (N or N m per rad) of the simplified model on a free
    body (module docstring): the persistent loads of a phase difference ``theta`` between the
    wings (right ahead of left, rad of wingbeat phase), central difference at +-``theta``,
    rounded to a whole number of the ``n`` grid steps (so that each wing is sampled at the same
    phases of its own cycle in all three flights: with the body held, the loads are then
    independent of theta to round-off, not only to the quadrature's accuracy)."""
    theta = 2 * math.pi * max(1, round(theta * n / (2 * math.pi))) / n
    plus = rocking_orbit(k, mass, inertia, cycles, theta, n)[2]
    minus = rocking_orbit(k, mass, inertia, cycles, -theta, n)[2]
    return (plus - minus) / (2 * theta)


#: steps of the central differences in the mean body motion: 1 mm/s and 0.02 rad/s (the loads
#: are linear in them to 1e-4 over 4x smaller or larger steps: the stroke speeds are m/s)
MOTION_STEPS = (1e-3, 1e-3, 1e-3, 2e-2, 2e-2, 2e-2)


def stability_derivatives(
    k: QuasiSteadyConstants, mass: float, inertia, cycles: dict, n: int = 256
) -> np.ndarray:
    """d(cycle-mean wrench)/d(mean body velocity, rate) (6x6; rows Fx..Mz, columns u, v, w, p,
    q, r) of the simplified model on a free body: the mean motion added to the airspeed along
    the stroke, and the rocking it changes (a side velocity unbalances the wings' drag, the
    body rolls at the wingbeat, and that rectifies into a moment about z, as a wing phase
    difference does). Central differences of :func:`rocking_orbit` (steps
    :data:`MOTION_STEPS`).

    What it cannot contain: whatever the flow's angle to the wing does (the velocity normal to
    the stroke plane): no vertical damping (dFx/du = 0), no pitch or yaw damping from the wings'
    lift (dMy/dq, dMz/dr about 0)."""
    S = np.zeros((6, 6))
    for j, h in enumerate(MOTION_STEPS):
        e = np.zeros(6)
        e[j] = h
        plus = rocking_orbit(k, mass, inertia, cycles, n=n, mean=e)[2]
        minus = rocking_orbit(k, mass, inertia, cycles, n=n, mean=-e)[2]
        S[:, j] = (plus - minus) / (2 * h)
    return S
