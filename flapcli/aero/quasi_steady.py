"""Simplified instantaneous model (paper Sec. III.A, Table 1 and Eq. 10), vector form.

Per wing: lift ``kL phidot^2`` along +x, drag ``kD phidot^2`` opposite the wing velocity
``sign(phidot) t`` (t the stroke tangent), acting at the centre of pressure
``p = root + ycp spar + xcp (sin(a) x + cos(a) v_hat)``; moment ``p x F`` about the CG.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..geometry import planform, spar_direction, stroke_tangent
from ..vehicle import Vehicle
from .coefficients import drag_coefficient, lift_coefficient

WRENCH_NAMES = ("Fx", "Fy", "Fz", "Mx", "My", "Mz")
WRENCH_UNITS = ("N", "N", "N", "N m", "N m", "N m")


@dataclass(frozen=True)
class QuasiSteadyConstants:
    """Constants of the simplified model for one vehicle (SI).

    Attributes
    ----------
    kL, kD : float
        rho/2 C(alpha) IA (kg m): lift and drag per unit phidot^2 (N s^2/rad^2).
    ycp, xcp : float
        Centre of pressure in the planform frame (m).
    alpha : float
        Hinge angle (rad).
    root : tuple of float
        Wing root (m) from the CG in the mirrored form ``(dx, hw, dz)``: the root of the wing on
        ``side`` is at ``(dx, side * hw, dz)``.
    IA : float
        Planform second moment (m^4).
    left : QuasiSteadyConstants or None
        The left wing's constants when they differ from these (an asymmetric vehicle); None:
        the left wing is the mirror image of the right. :meth:`of` picks a wing's constants.
    """

    kL: float
    kD: float
    ycp: float
    xcp: float
    alpha: float
    root: tuple[float, float, float]
    IA: float
    left: QuasiSteadyConstants | None = None

    @classmethod
    def from_vehicle(cls, vehicle: Vehicle) -> QuasiSteadyConstants:
        right = cls.of_wing(vehicle, 1)
        left = cls.of_wing(vehicle, -1)
        return right if left == right else replace(right, left=left)

    @classmethod
    def of_wing(cls, vehicle: Vehicle, side: int) -> QuasiSteadyConstants:
        """The constants of one wing (+1 right, -1 left), with no ``left``."""
        wing = vehicle.wing_of(side)
        pf = planform(wing)
        a = wing.alpha
        q = 0.5 * vehicle.air_density * pf.IA
        return cls(
            kL=float(q * lift_coefficient(a)),
            kD=float(q * drag_coefficient(a)),
            ycp=pf.ycp,
            xcp=pf.xcp,
            alpha=a,
            root=vehicle.root_mirrored(side),
            IA=pf.IA,
        )

    def of(self, side: int) -> QuasiSteadyConstants:
        """The constants of the right (+1) or left (-1) wing."""
        return self.left if side == -1 and self.left is not None else self

    @property
    def kL_mean(self) -> float:
        """Mean of the two wings' lift constants (N s^2/rad^2): what sets the hover frequency."""
        return 0.5 * (self.kL + self.of(-1).kL)

    def root_of(self, side: int) -> np.ndarray:
        """Root position (m) from the CG of the right (+1) or left (-1) wing."""
        dx, hw, dz = self.of(side).root
        return np.array([dx, side * hw, dz])


def hover_frequency(vehicle: Vehicle, k: QuasiSteadyConstants | None = None) -> float:
    """Hover frequency omega0 = sqrt(m g / kL) (rad/s): both wings' mean lift equals weight.

    With phidot = -omega sin(theta) over a symmetric stroke of unit amplitude the cycle mean of
    phidot^2 is omega^2 / 2 per wing, so two wings lift kL omega^2 on average. Two different
    wings at one frequency lift (kL_R + kL_L) omega^2 / 2: omega0 = sqrt(2 m g / (kL_R + kL_L))
    (the trim then gives each wing its own increment).
    """
    from .. import checks

    checks.spec_argument(vehicle, Vehicle, "vehicle", checks.VEHICLE_HINT)
    if k is not None and not isinstance(k, QuasiSteadyConstants):
        raise TypeError(f"k: expected QuasiSteadyConstants or None, got {type(k).__name__}")
    k = k or QuasiSteadyConstants.from_vehicle(vehicle)
    if k.left is None:
        return float(np.sqrt(vehicle.weight / k.kL))
    return float(np.sqrt(vehicle.weight / k.kL_mean))


def wing_wrench(k: QuasiSteadyConstants, side: int, phi: np.ndarray, phidot: np.ndarray) -> np.ndarray:
    """Instantaneous body-frame wrench [Fx, Fy, Fz, Mx, My, Mz] (N, N m) of one wing.

    Parameters
    ----------
    k : QuasiSteadyConstants
    side : int
        +1 right wing, -1 left wing.
    phi, phidot : array_like
        Stroke angle (rad) and rate (rad/s), same shape.

    Returns
    -------
    ndarray, shape (..., 6)
    """
    phi = np.asarray(phi, dtype=float)
    return wing_wrench_on(k, side, spar_direction(phi, side), stroke_tangent(phi, side), phidot)


def wing_wrench_on(
    k: QuasiSteadyConstants, side: int, spar: np.ndarray, tangent: np.ndarray, phidot: np.ndarray
) -> np.ndarray:
    """:func:`wing_wrench` with the wing's spar direction and stroke tangent at its stroke
    angles given (``spar``, ``tangent`` (..., 3) from :func:`flapcli.geometry.spar_direction`
    and :func:`flapcli.geometry.stroke_tangent`): for a caller that evaluates many stroke rates
    at the same angles (the rocking orbit's fixed point). The same numbers as
    :func:`wing_wrench`."""
    root = k.root_of(side)
    k = k.of(side)
    phidot = np.asarray(phidot, dtype=float)
    q = phidot**2
    s = np.sign(phidot)[..., None]
    v_hat = s * tangent
    x_hat = np.array([1.0, 0.0, 0.0])
    force = q[..., None] * (k.kL * x_hat - k.kD * v_hat)
    p = root + k.ycp * spar + k.xcp * (np.sin(k.alpha) * x_hat + np.cos(k.alpha) * v_hat)
    return np.concatenate([force, np.cross(p, force)], axis=-1)
