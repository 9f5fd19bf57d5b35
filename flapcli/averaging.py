"""Cycle averages of the simplified model and the control derivatives at any operating point.

Two independent routes, both SI:

* **closed form**: each stroke segment spans a fixed range of the phase theta, phi =
  A cos(theta) + offset and phidot^2 dt = A^2 Omega sin^2(theta) dtheta, so every average is a
  combination of the phase integrals of sin^2(theta) {1, cos(A cos theta), sin(A cos theta)},
  i.e. of Bessel J1 and Struve H1 of the amplitude A = 1 + dA with sin/cos of the offset:

  ====================  =======  ================  =================
  segment (phase)       1        cos(A cos th)     sin(A cos th)
  ====================  =======  ================  =================
  up [0, pi)            pi/2     pi J1(A)/A        0
  down 1 [pi, 3pi/2)    pi/4     pi J1(A)/(2A)     -pi H1(A)/(2A)
  down 2 [3pi/2, 2pi)   pi/4     pi J1(A)/(2A)     +pi H1(A)/(2A)
  ====================  =======  ================  =================

  Partial derivatives in (omega, delta, offset, dA) follow analytically, with
  d[A J1(A)]/dA = A J0(A) and d[A H1(A)]/dA = A H0(A).
* **numerical**: Gauss-Legendre quadrature in time of the instantaneous vector model
  (:func:`flapcli.aero.quasi_steady.wing_wrench`) on each segment of the forcing function
  (:mod:`flapcli.kinematics`), differentiated by a five-point central difference.

Control inputs (columns of B_A1): ``delta_R, delta_L, d_omega_R, d_omega_L, eta_R, eta_L``;
B_A2 holds d(G)/d(eta_prev) for ``eta_prev_R, eta_prev_L``. Rows: ``Fx, Fy, Fz, Mx, My, Mz``.
Note the paper's Eq. 65 writes ``B_A2 [-eta_prev]`` with ``B_A2 = -dG/d(eta_prev)``; the
product is the same.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .aero.quasi_steady import WRENCH_NAMES, WRENCH_UNITS, QuasiSteadyConstants, hover_frequency, wing_wrench
from .geometry import gauss_legendre
from .kinematics import DEFAULT_TIMING, TIMINGS, StrokeCycle, Timing, cycle_from_bias  # noqa: F401 - re-exported
from .linalg import bessel_j, struve_h
from .result import jsonable, short_repr
from .vehicle import Vehicle

INPUTS = ("delta_R", "delta_L", "d_omega_R", "d_omega_L", "eta_R", "eta_L")
PREV_INPUTS = ("eta_prev_R", "eta_prev_L")
INPUT_UNITS = {
    "delta_R": "rad/s",
    "delta_L": "rad/s",
    "d_omega_R": "rad/s",
    "d_omega_L": "rad/s",
    "eta_R": "rad",
    "eta_L": "rad",
    "eta_prev_R": "rad",
    "eta_prev_L": "rad",
}
SIDES = (1, -1)  # right, left


# --------------------------------------------------------------------------- closed form
def _wrench_basis(k: QuasiSteadyConstants, side: int, s: float) -> np.ndarray:
    """Coefficients (6, 3) of the wrench per phidot^2 on the basis [1, cos phi, sin phi].

    ``s`` is the sign of phidot (-1 upstroke, +1 downstroke). From p x F with
    K = kL xcp cos(a) + kD (dx + xcp sin(a)).
    """
    k = k.of(side)
    dx, hw, dz = k.root
    K = k.kL * k.xcp * np.cos(k.alpha) + k.kD * (dx + k.xcp * np.sin(k.alpha))
    kL, kD, ycp = k.kL, k.kD, k.ycp
    return np.array(
        [
            [kL, 0.0, 0.0],
            [0.0, 0.0, kD * s * side],
            [0.0, -kD * s, 0.0],
            [-kD * s * side * ycp, -kD * s * side * hw, -kD * s * side * dz],
            [kL * dz, s * K, kL * ycp],
            [-side * kL * hw, -side * kL * ycp, side * s * K],
        ]
    )


_J1_1 = bessel_j(1, 1.0)
_H1_1 = struve_h(1, 1.0)


def _phase_integrals(A: float) -> tuple[np.ndarray, np.ndarray]:
    """A^2-weighted phase integrals of sin^2 {1, cos(A cos th), sin(A cos th)} per segment.

    Returns the integrals (3 segments, 3) and their derivatives with respect to A (only the
    second half of the downstroke carries the amplitude A; the others use A = 1).
    """
    j1, h1 = _J1_1, _H1_1
    ints = np.array(
        [
            [np.pi / 2, np.pi * j1, 0.0],
            [np.pi / 4, np.pi * j1 / 2, -np.pi * h1 / 2],
            [np.pi * A**2 / 4, np.pi * A * bessel_j(1, A) / 2, np.pi * A * struve_h(1, A) / 2],
        ]
    )
    d_ints = np.zeros((3, 3))
    d_ints[2] = [np.pi * A / 2, np.pi * A * bessel_j(0, A) / 2, np.pi * A * struve_h(0, A) / 2]
    return ints, d_ints


def _trig_rotate(ints: np.ndarray, offset: float) -> np.ndarray:
    """Map integrals of [1, cos(A cos), sin(A cos)] to [1, cos phi, sin phi], phi = A cos + offset."""
    c, s = np.cos(offset), np.sin(offset)
    out = np.empty_like(ints)
    out[..., 0] = ints[..., 0]
    out[..., 1] = c * ints[..., 1] - s * ints[..., 2]
    out[..., 2] = c * ints[..., 2] + s * ints[..., 1]
    return out


def _closed_form_parts(k: QuasiSteadyConstants, side: int, cycle: StrokeCycle):
    w, d = cycle.omega, cycle.delta
    A = 1.0 + cycle.dA
    ints, d_ints = _phase_integrals(A)
    basis_up = _wrench_basis(k, side, -1.0)
    basis_dn = _wrench_basis(k, side, +1.0)
    rot = _trig_rotate(ints, cycle.offset)
    q_up = basis_up @ rot[0]
    q_dn = basis_dn @ (rot[1] + rot[2])
    return w, d, ints, d_ints, basis_up, basis_dn, rot, q_up, q_dn


def cycle_average_closed(k: QuasiSteadyConstants, side: int, cycle: StrokeCycle) -> np.ndarray:
    """Cycle-averaged wrench (6,) of one wing over one cycle, closed form (N, N m)."""
    w, d, *_, q_up, q_dn = _closed_form_parts(k, side, cycle)
    s = cycle.sigma
    return w / (2 * np.pi) * ((w - d) * q_up + (w + s) * q_dn)


def cycle_partials_closed(k: QuasiSteadyConstants, side: int, cycle: StrokeCycle) -> dict[str, np.ndarray]:
    """Analytic partial derivatives of the cycle average with respect to the cycle parameters.

    Returns a dict with keys ``omega`` (N s/rad), ``delta`` (N s/rad), ``offset`` (N/rad) and
    ``dA`` (N), each a (6,) wrench derivative (N m for moments).
    """
    w, d, ints, d_ints, basis_up, basis_dn, rot, q_up, q_dn = _closed_form_parts(k, side, cycle)
    s = cycle.sigma
    den = (w - 2 * d) ** 2
    sig_d = w**2 / den
    sig_w = -2 * d**2 / den
    mean_omega = 1 / (2 * np.pi) * ((w - d) * q_up + (w + s) * q_dn) + w / (2 * np.pi) * (
        q_up + (1 + sig_w) * q_dn
    )
    mean_delta = w / (2 * np.pi) * (-q_up + sig_d * q_dn)
    # d/d(offset) of [1, cos phi, sin phi] integrals is [0, -sin, cos].
    d_rot = np.zeros_like(rot)
    d_rot[..., 1] = -rot[..., 2]
    d_rot[..., 2] = rot[..., 1]
    mean_offset = (
        w / (2 * np.pi) * ((w - d) * (basis_up @ d_rot[0]) + (w + s) * (basis_dn @ (d_rot[1] + d_rot[2])))
    )
    d_rot_A = _trig_rotate(d_ints, cycle.offset)
    mean_dA = w / (2 * np.pi) * (w + s) * (basis_dn @ d_rot_A[2])
    return {"omega": mean_omega, "delta": mean_delta, "offset": mean_offset, "dA": mean_dA}


# --------------------------------------------------------------------------- numerical
def cycle_average_numerical(
    k: QuasiSteadyConstants, side: int, cycle: StrokeCycle, nodes_per_segment: int = 40
) -> np.ndarray:
    """Cycle-averaged wrench (6,) by Gauss-Legendre quadrature in time of the vector model.

    The integrand is analytic inside each segment of the forcing function, so the quadrature
    converges spectrally; 40 nodes per segment reach round-off for admissible cycles.
    """
    x, wts = gauss_legendre(nodes_per_segment)
    bounds = cycle.segment_bounds()
    total = np.zeros(6)
    for a, b in zip(bounds[:-1], bounds[1:], strict=True):
        t = a + (b - a) * (x + 1) / 2
        # Evaluate strictly inside the segment: nodes never touch the bounds.
        wrench = wing_wrench(k, side, cycle.position(t), cycle.rate(t))
        total += (b - a) / 2 * (wts @ wrench)
    return total / cycle.period


# --------------------------------------------------------------------------- derivatives
@dataclass(frozen=True)
class OperatingPoint:
    """Per-wing commands about which the derivatives are taken (rad/s, rad).

    ``eta`` is the bias command of the current cycle, ``eta_prev`` that of the one before.
    """

    omega_R: float
    omega_L: float
    delta_R: float = 0.0
    delta_L: float = 0.0
    eta_R: float = 0.0
    eta_L: float = 0.0
    eta_prev_R: float = 0.0
    eta_prev_L: float = 0.0

    @classmethod
    def hover(cls, omega0: float) -> OperatingPoint:
        return cls(omega_R=omega0, omega_L=omega0)

    def wing(self, side: int) -> tuple[float, float, float, float]:
        """(omega, delta, eta, eta_prev) of the right (+1) or left (-1) wing."""
        if side == 1:
            return self.omega_R, self.delta_R, self.eta_R, self.eta_prev_R
        return self.omega_L, self.delta_L, self.eta_L, self.eta_prev_L


def _chain(partials: dict[str, np.ndarray], timing: str) -> dict[str, np.ndarray]:
    """Derivatives in (delta, omega, eta, eta_prev) from those in the cycle parameters."""
    if timing == "paper":  # offset = eta, dA = eta - eta_prev
        d_eta = partials["offset"] + partials["dA"]
        d_prev = -partials["dA"]
    elif timing == "realizable":  # offset = eta_prev, dA = eta - eta_prev
        d_eta = partials["dA"]
        d_prev = partials["offset"] - partials["dA"]
    else:
        raise ValueError(f"unknown bias timing {timing!r}")
    return {
        "delta": partials["delta"],
        "omega": partials["omega"],
        "eta": d_eta,
        "eta_prev": d_prev,
    }


def _assemble(per_wing: dict[int, dict[str, np.ndarray]]) -> tuple[np.ndarray, np.ndarray]:
    R, L = per_wing[1], per_wing[-1]
    B1 = np.column_stack([R["delta"], L["delta"], R["omega"], L["omega"], R["eta"], L["eta"]])
    B2 = np.column_stack([R["eta_prev"], L["eta_prev"]])
    return B1, B2


def control_matrices_closed(
    k: QuasiSteadyConstants, op: OperatingPoint, timing: Timing = DEFAULT_TIMING
) -> tuple[np.ndarray, np.ndarray]:
    """B_A1 (6, 6) and B_A2 = dG/d(eta_prev) (6, 2) at ``op`` from the closed forms."""
    per_wing = {}
    for side in SIDES:
        omega, delta, eta, eta_prev = op.wing(side)
        cycle = cycle_from_bias(omega, delta, eta, eta_prev, timing)
        per_wing[side] = _chain(cycle_partials_closed(k, side, cycle), timing)
    return _assemble(per_wing)


def control_matrices_numerical(
    k: QuasiSteadyConstants,
    op: OperatingPoint,
    timing: Timing = DEFAULT_TIMING,
    rel_step: float = 2e-3,
    nodes_per_segment: int = 40,
) -> tuple[np.ndarray, np.ndarray]:
    """B_A1 and B_A2 by five-point central differences of the quadrature average.

    Steps: ``rel_step * omega`` for delta and omega (rad/s), ``rel_step`` rad for the biases.
    Truncation error ~ h^4, round-off ~ eps/h: both far below 1e-6 relative.
    """
    per_wing = {}
    for side in SIDES:
        omega, delta, eta, eta_prev = op.wing(side)
        base = {"omega": omega, "delta": delta, "eta": eta, "eta_prev": eta_prev}
        steps = {
            "omega": rel_step * omega,
            "delta": rel_step * omega,
            "eta": rel_step,
            "eta_prev": rel_step,
        }

        def mean(p, side=side):
            cyc = cycle_from_bias(p["omega"], p["delta"], p["eta"], p["eta_prev"], timing)
            return cycle_average_numerical(k, side, cyc, nodes_per_segment)

        derivs = {}
        for name, h in steps.items():
            vals = []
            for m in (-2, -1, 1, 2):
                p = dict(base)
                p[name] += m * h
                vals.append(mean(p))
            derivs[name] = (vals[0] - 8 * vals[1] + 8 * vals[2] - vals[3]) / (12 * h)
        per_wing[side] = derivs
    return _assemble(per_wing)


def total_average_closed(k: QuasiSteadyConstants, op: OperatingPoint, timing: Timing = DEFAULT_TIMING):
    """Cycle-averaged wrench (6,) of both wings at ``op`` (N, N m), closed form."""
    total = np.zeros(6)
    for side in SIDES:
        omega, delta, eta, eta_prev = op.wing(side)
        total += cycle_average_closed(k, side, cycle_from_bias(omega, delta, eta, eta_prev, timing))
    return total


# --------------------------------------------------------------------------- result object
#: The rank tolerance of every rank flapcli reports (derivatives, rank, sweeps): singular
#: values above this times the largest count. The one definition.
RANK_RTOL = 1e-8


def matrix_rank(M: np.ndarray, rtol: float = RANK_RTOL) -> tuple[int, np.ndarray]:
    """Rank of M (singular values above ``rtol`` times the largest) and its singular values."""
    sv = np.linalg.svd(M, compute_uv=False)
    if sv.size == 0 or sv[0] == 0:
        return 0, sv
    return int(np.sum(sv > rtol * sv[0])), sv


@dataclass(frozen=True)
class DerivativesResult:
    """Control derivatives of a vehicle at an operating point, both routes and both timings.

    Matrices are keyed by timing (``paper``, ``realizable``) and method (``closed_form``,
    ``numerical``): ``B_A1[timing][method]`` is (6, 6), ``B_A2[timing][method]`` (6, 2).
    """

    vehicle_name: str
    omega0: float
    IA: float
    xcp: float
    ycp: float
    kL: float
    kD: float
    operating_point: OperatingPoint
    B_A1: dict = field(repr=False)
    B_A2: dict = field(repr=False)
    rank_rtol: float = RANK_RTOL
    #: the vehicle the derivatives are of (its input ranges scale :func:`flapcli.plot.derivatives`)
    vehicle: Vehicle | None = field(default=None, repr=False, compare=False)

    @property
    def hover_frequency_hz(self) -> float:
        return self.omega0 / (2 * np.pi)

    def rank(self, timing: Timing = DEFAULT_TIMING) -> tuple[int, np.ndarray]:
        """Rank and singular values of the closed-form B_A1 of ``timing``."""
        return matrix_rank(self.B_A1[timing]["closed_form"], self.rank_rtol)

    def to_dict(self, timing: Timing = DEFAULT_TIMING) -> dict:
        """The JSON object of ``flapcli derivatives --json`` without its options (power, the
        scaled condition number, the left wing, the trim, the stability derivatives): the
        constants, both timings' closed-form matrices, ``timing``'s numerical ones, ranks,
        singular values and the largest closed-form vs numerical difference (SI)."""
        rank, sv = self.rank(timing)
        rank_r, sv_r = self.rank("realizable")
        cf = {t: self.B_A1[t]["closed_form"] for t in self.B_A1}
        out = {
            "vehicle": self.vehicle_name,
            "timing": timing,
            "omega0_rad_s": self.omega0,
            "hover_frequency_hz": self.hover_frequency_hz,
            "IA_m4": self.IA,
            "xcp_m": self.xcp,
            "ycp_m": self.ycp,
            "kL": self.kL,
            "kD": self.kD,
            "kL_N_s2": self.kL,
            "kD_N_s2": self.kD,
            "rank": rank,
            "rank_rtol": self.rank_rtol,
            "singular_values": sv,
            "condition_number": float(sv[0] / sv[-1]) if sv[-1] > 0 else None,
            "rows": list(WRENCH_NAMES),
            "columns": list(INPUTS),
            "columns_B_A2": list(PREV_INPUTS),
            "B_A1": cf[timing],
            "B_A2": self.B_A2[timing]["closed_form"],
            "B_A1_numerical": self.B_A1[timing]["numerical"],
            "B_A2_numerical": self.B_A2[timing]["numerical"],
            "B_A1_paper": cf["paper"],
            "B_A2_paper": self.B_A2["paper"]["closed_form"],
            "B_A1_realizable": cf["realizable"],
            "B_A2_realizable": self.B_A2["realizable"]["closed_form"],
            "rank_realizable": rank_r,
            "singular_values_realizable": sv_r,
            "max_rel_diff": self.max_rel_diff(timing),
            "max_rel_diff_realizable": self.max_rel_diff("realizable"),
            "units": {
                "B_A1 columns": "N or N m per rad/s (delta, d_omega), per rad (eta)",
                "B_A2": "d(G)/d(eta_prev), N or N m per rad",
                "kL, kD": "N s^2/rad^2: lift kL phidot^2, drag kD phidot^2 (also kL_N_s2, kD_N_s2)",
                "condition_number": "1: of B_A1 in SI units (depends on the units)",
                "condition_number_scaled": "1: of B_A1, inputs over their admissible ranges, outputs over "
                "weight and weight x body height (as flapcli rank)",
                "stability": "rows Fx..Mz (N, N m) per column u, v, w (m/s) or p, q, r (rad/s)",
            },
        }
        return jsonable(out)

    def summary(self, timing: Timing = DEFAULT_TIMING) -> str:
        """A few lines: the hover frequency, the rank and condition number of B_A1 and how
        well the two routes agree."""
        rank, sv = self.rank(timing)
        cond = f"{sv[0] / sv[-1]:.4g}" if sv[-1] > 0 else "inf"
        diff = self.max_rel_diff(timing)
        agree = "not computed" if math.isnan(diff) else f"agree to {diff:.2g} (largest relative difference)"
        return (
            f"{self.vehicle_name}: hover at omega0 = {self.omega0:.6g} rad/s "
            f"({self.hover_frequency_hz:.5g} Hz)\n"
            f"B_A1 ({timing} timing): rank {rank} of 6, condition number {cond} (SI)\n"
            f"closed form and numerical derivatives: {agree}"
        )

    def __repr__(self) -> str:
        return short_repr(
            self,
            vehicle=self.vehicle_name,
            hover_frequency_hz=self.hover_frequency_hz,
            rank=self.rank()[0],
            timing=DEFAULT_TIMING,
        )

    def to_pandas(self, timing: Timing = DEFAULT_TIMING):
        """:meth:`records` as a DataFrame."""
        import pandas as pd

        return pd.DataFrame(self.records(timing))

    def records(self, timing: Timing = DEFAULT_TIMING) -> list[dict]:
        """One row per entry: output, input, closed_form, numerical, abs_diff, rel_diff, unit,
        structural_zero, timing.

        ``rel_diff`` is relative to the entry; for structural zeros (closed form below 1e-12
        of its row's largest entry) it is relative to the row's largest entry instead.
        """
        cf = np.hstack([self.B_A1[timing]["closed_form"], self.B_A2[timing]["closed_form"]])
        nu = np.hstack([self.B_A1[timing]["numerical"], self.B_A2[timing]["numerical"]])
        rows = []
        for i, out in enumerate(WRENCH_NAMES):
            row_max = np.max(np.abs(cf[i]))
            for j, inp in enumerate(INPUTS + PREV_INPUTS):
                diff = abs(cf[i, j] - nu[i, j])
                structural = abs(cf[i, j]) <= 1e-12 * row_max
                ref = row_max if structural else abs(cf[i, j])
                rows.append(
                    {
                        "output": out,
                        "input": inp,
                        "closed_form": cf[i, j],
                        "numerical": nu[i, j],
                        "abs_diff": diff,
                        "rel_diff": diff / ref if ref > 0 else 0.0,
                        "unit": f"{WRENCH_UNITS[i]}/({INPUT_UNITS[inp]})",
                        "structural_zero": bool(structural),
                        "timing": timing,
                    }
                )
        return rows

    def max_rel_diff(self, timing: Timing = DEFAULT_TIMING) -> float:
        """Largest closed-form vs numerical relative difference over non-structural entries."""
        return float(max(r["rel_diff"] for r in self.records(timing) if not r["structural_zero"]))


def control_derivatives(
    vehicle: Vehicle,
    op: OperatingPoint | None = None,
    numerical: bool = True,
    rank_rtol: float = RANK_RTOL,
) -> DerivativesResult:
    """Closed-form (and, if ``numerical``, quadrature) control derivatives of ``vehicle``.

    ``op`` defaults to hover (both wings at omega0, no split cycle, no bias).
    """
    from . import checks

    checks.spec_argument(vehicle, Vehicle, "vehicle", checks.VEHICLE_HINT)
    if op is not None:
        if not isinstance(op, OperatingPoint):
            raise TypeError(f"op: expected an OperatingPoint or None, got {type(op).__name__}")
        for name in op.__dataclass_fields__:
            checks.real(getattr(op, name), f"op.{name}")
        checks.real(op.omega_R, "op.omega_R", gt=0)
        checks.real(op.omega_L, "op.omega_L", gt=0)
    checks.boolean(numerical, "numerical")
    checks.real(rank_rtol, "rank_rtol", gt=0, lt=1)
    k = QuasiSteadyConstants.from_vehicle(vehicle)
    omega0 = hover_frequency(vehicle, k)
    op = op or OperatingPoint.hover(omega0)
    B1, B2 = {}, {}
    for timing in TIMINGS:
        b1c, b2c = control_matrices_closed(k, op, timing)
        B1[timing] = {"closed_form": b1c}
        B2[timing] = {"closed_form": b2c}
        if numerical:
            b1n, b2n = control_matrices_numerical(k, op, timing)
            B1[timing]["numerical"] = b1n
            B2[timing]["numerical"] = b2n
        else:
            B1[timing]["numerical"] = np.full_like(b1c, np.nan)
            B2[timing]["numerical"] = np.full_like(b2c, np.nan)
    return DerivativesResult(
        vehicle_name=vehicle.name,
        omega0=omega0,
        IA=k.IA,
        xcp=k.xcp,
        ycp=k.ycp,
        kL=k.kL,
        kD=k.kD,
        operating_point=op,
        B_A1=B1,
        B_A2=B2,
        rank_rtol=rank_rtol,
        vehicle=vehicle,
    )


# --------------------------------------------------------------------------- batches
def _basis_batch(kL, kD, ycp, xcp, alpha, dx, hw, dz, side: int, s: float) -> np.ndarray:
    """:func:`_wrench_basis` for arrays of designs: (N, 6, 3)."""
    K = kL * xcp * np.cos(alpha) + kD * (dx + xcp * np.sin(alpha))
    z = np.zeros_like(kL)
    rows = [
        [kL, z, z],
        [z, z, kD * s * side],
        [z, -kD * s, z],
        [-kD * s * side * ycp, -kD * s * side * hw, -kD * s * side * dz],
        [kL * dz, s * K, kL * ycp],
        [-side * kL * hw, -side * kL * ycp, side * s * K],
    ]
    return np.stack([np.stack(r, axis=-1) for r in rows], axis=-2)


def hover_matrices_batch(
    kL, kD, ycp, xcp, alpha, dx, hw, dz, omega0, timing: Timing = DEFAULT_TIMING, left=None
):
    """B_A1 (N, 6, 6) and B_A2 (N, 6, 2) at hover for arrays of designs (closed form).

    At hover (delta = 0, offset = 0, dA = 0) the phase integrals are constants, so the
    derivatives are the per-design basis coefficients times fixed vectors; this is the same
    algebra as :func:`cycle_partials_closed`, vectorised over designs (tested equal).

    The arguments are the right wing's (the root in the mirrored form ``(dx, hw, dz)``, see
    :class:`~flapcli.aero.quasi_steady.QuasiSteadyConstants`); ``left`` gives the left wing's
    ``(kL, kD, ycp, xcp, alpha, dx, hw, dz)`` when it differs (None: the mirror image).
    """
    right = (kL, kD, ycp, xcp, alpha, dx, hw, dz)
    wings = {1: right, -1: right if left is None else tuple(left)}
    arrs = [np.atleast_1d(np.asarray(a, float)) for a in (*wings[1], *wings[-1], omega0)]
    *per, w = np.broadcast_arrays(*arrs)
    consts = {1: per[:8], -1: per[8:]}
    ints, d_ints = _phase_integrals(1.0)
    d_rot = np.zeros_like(ints)
    d_rot[:, 1] = -ints[:, 2]
    d_rot[:, 2] = ints[:, 1]
    out = {}
    for side in SIDES:
        cL, cD, cy, cx, ca, rx, rh, rz = consts[side]
        bu = _basis_batch(cL, cD, cy, cx, ca, rx, rh, rz, side, -1.0)
        bd = _basis_batch(cL, cD, cy, cx, ca, rx, rh, rz, side, +1.0)
        q_up = bu @ ints[0]
        q_dn = bd @ (ints[1] + ints[2])
        ww = w[:, None]
        p = {
            "omega": ww / np.pi * (q_up + q_dn),
            "delta": ww / (2 * np.pi) * (-q_up + q_dn),
            "offset": ww**2 / (2 * np.pi) * (bu @ d_rot[0] + bd @ (d_rot[1] + d_rot[2])),
            "dA": ww**2 / (2 * np.pi) * (bd @ d_ints[2]),
        }
        out[side] = _chain(p, timing)
    R, L = out[1], out[-1]
    B1 = np.stack([R["delta"], L["delta"], R["omega"], L["omega"], R["eta"], L["eta"]], axis=-1)
    B2 = np.stack([R["eta_prev"], L["eta_prev"]], axis=-1)
    return B1, B2
