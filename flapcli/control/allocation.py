"""Control allocation: desired cycle-averaged wrench -> per-wing inputs (paper Eq. 69).

Inputs ``u = [delta_R, delta_L, d_omega_R, d_omega_L, eta_R, eta_L]`` (rad/s, rad/s, rad).

The paper's Eq. 69 solves ``B_A1 u = G_des - B_A2 (-eta_prev)`` every wingbeat: a dead-beat
cancellation of the previous bias. In the realizable timing (what an oscillator flies) that
makes the bias obey eta_i = k eta_(i-1) with k < -1: it alternates and grows (docs/theory/model.md,
Sec. 12, gives k; tests/unit/test_control.py checks it). flapcli
instead allocates through the bias's *persistent* effectiveness (the pitching moment a bias
held cycle after cycle gives, B_A1 + B_A2 on the bias columns) and leaves the one-wingbeat
transients of a bias change to the feedback loop; with the paper's timing the same pseudoinverse
is used on its own matrices.

Inputs are scaled by their admissible ranges before the pseudoinverse (minimum scaled-effort
solution), and a saturation policy keeps altitude and attitude first: the primary commands
(Fx and the three moments) are allocated, scaled down uniformly if an input would exceed its
bound, then the secondary commands (the forces Fy, Fz) take what authority is left.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

PRIMARY = (0, 3, 4, 5)  # Fx, Mx, My, Mz; the forces Fy, Fz are secondary


def command_matrix(P: np.ndarray) -> np.ndarray:
    """What the wingbeat controller's five commands ask of the inputs, as rows of an
    :class:`Allocator` matrix: Fx, Fz, Mx, My through ``P`` with the two frequencies taken
    together (their symmetric part), and in the Mz slot the differential frequency itself,
    ``omega_R - omega_L`` (the Fy row is not commanded).

    Why not the yaw moment ``P[5]``: a differential frequency desynchronises the wings, and
    the wing phase difference it integrates into, not its direct moment, is the yaw actuator
    after two wingbeats (and of the opposite sign). Allocating Mz would use the differential
    frequency to cancel the direct yaw side effects of the other commands, a frequency
    difference the phase then integrates into a large yaw moment; the controller commands the
    differential frequency and its design model carries the phase."""
    C = np.array(P, float)
    sym = 0.5 * (C[:, 2] + C[:, 3])
    C[:, 2], C[:, 3] = sym, sym
    C[5] = [0.0, 0.0, 1.0, -1.0, 0.0, 0.0]
    return C


def persistent_matrix(B1: np.ndarray, B2: np.ndarray) -> np.ndarray:
    """Effectiveness of inputs held constant over many cycles: bias columns B_A1 + B_A2."""
    P = B1.copy()
    P[:, 4:] += B2
    return P


@dataclass
class Allocator:
    """Pseudoinverse allocation with input scaling and prioritised saturation.

    Attributes
    ----------
    B : ndarray (6, 6)
        Allocation matrix (persistent effectiveness by default).
    lower, upper : ndarray (6,)
        Input increment bounds about trim.
    commanded_axes : tuple of int
        Wrench rows the controller commands (the paper's 5-DOF: all but Fy).
    """

    B: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    commanded_axes: tuple = (0, 2, 3, 4, 5)

    def _pinv(self, rows) -> np.ndarray:
        scale = np.maximum(np.abs(self.lower), np.abs(self.upper))
        Bs = self.B[list(rows)] * scale[None, :]
        return scale[:, None] * np.linalg.pinv(Bs, rcond=1e-10)

    def __post_init__(self):
        rows = list(self.commanded_axes)
        self._P = self._pinv(rows)
        self._rows = rows
        self._index = np.array(rows, dtype=np.intp)  # the rows as an index array
        self._primary = np.array([r in PRIMARY for r in rows])

    def allocate(self, wrench_des: np.ndarray) -> tuple[np.ndarray, float, float]:
        """Inputs for the desired wrench increment (6,), and the scale factors applied to the
        primary and secondary commands (1 = no saturation): one compiled call
        (:func:`flapcli.control.lawkernel.allocate`, which the wingbeat law calls too)."""
        from .lawkernel import allocate  # numba: loaded by the first allocation, not by the trim

        u = np.empty(self._P.shape[0])
        lo, hi = np.ascontiguousarray(self.lower, dtype=float), np.ascontiguousarray(self.upper, dtype=float)
        s1, s2 = allocate(
            self._P, self._index, self._primary, lo, hi, np.ascontiguousarray(wrench_des, float), u
        )
        return u, s1, s2
