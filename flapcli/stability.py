"""Stability derivatives at hover: how the cycle-averaged loads change with body motion.

Cycle averages of an aerodynamic model's wrench with the body moving at small constant
velocities (u, v, w along body x, y, z) and rates (p, q, r), both wings in phase at omega0,
by Gauss quadrature in time on each stroke segment and central differences. Generic over the
models of :data:`flapcli.aero.models.AERO_MODELS`: a model whose loads do not depend on body
motion has zero derivatives, returned without computation. Result object only, no I/O.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .aero.models import AERO_MODELS
from .aero.quasi_steady import WRENCH_NAMES, hover_frequency
from .geometry import gauss_legendre
from .kinematics import StrokeCycle
from .result import jsonable, short_repr
from .vehicle import Vehicle

STABILITY_COLUMNS = ("u", "v", "w", "p", "q", "r")
STABILITY_UNITS = {
    "u": ("N/(m/s)", "N m/(m/s)"),
    "v": ("N/(m/s)", "N m/(m/s)"),
    "w": ("N/(m/s)", "N m/(m/s)"),
    "p": ("N/(rad/s)", "N m/(rad/s)"),
    "q": ("N/(rad/s)", "N m/(rad/s)"),
    "r": ("N/(rad/s)", "N m/(rad/s)"),
}


def model_cycle_average(
    vehicle: Vehicle,
    v_body,
    w_body,
    omega: float | None = None,
    model: str = "truth",
    n_elements: int = 24,
    nodes_per_segment: int = 48,
) -> np.ndarray:
    """Cycle-averaged wrench (6,) (N, N m) of ``model`` with the body moving at a constant body
    velocity (m/s) and rate (rad/s); both wings at ``omega`` (rad/s, default omega0), no split
    cycle, no bias. Each wing is averaged over its own cycle (a phase lag between the wings
    leaves the per-wing means unchanged)."""
    omega = omega or hover_frequency(vehicle)
    from .dynamics import kernel_args, wrench_at  # numba: only where a model is evaluated

    kargs = kernel_args(vehicle, model, n_elements)
    cyc = StrokeCycle(omega)
    b = cyc.segment_bounds()
    x, wq = gauss_legendre(nodes_per_segment)
    y = np.zeros(13)
    y[3:6] = v_body
    y[6] = 1.0
    y[10:13] = w_body
    out = np.zeros(6)
    w = np.empty(6)
    seg_params = [
        [1.0, omega, 0.0, 0.0, 0.0, -1.0],
        [1.0, omega, 0.0, 0.0, 0.0, 1.0],
        [1.0, omega, 0.0, 0.0, 0.0, 1.0],
    ]
    for side_row in (0, 1):
        for s in range(3):
            ta, tb = b[s], b[s + 1]
            wings = np.zeros((2, 6))
            wings[side_row] = seg_params[s]
            wings[1 - side_row] = [0.0, 0.0, 0.0, 0.0, 0.0, -1.0]  # A = 0: no load
            for xi, wi in zip(x, wq, strict=True):
                tau = ta + (tb - ta) * (xi + 1) / 2
                wrench_at(tau, y, wings, kargs, np.zeros(6), w)
                out += (tb - ta) / 2 * wi * w
    return out / cyc.period


@dataclass(frozen=True)
class StabilityDerivatives:
    """d(wrench)/d(body velocity, rate) at hover (6x6; rows Fx..Mz, columns u, v, w, p, q, r).

    Units: N/(m/s), N/(rad/s), N m/(m/s), N m/(rad/s) (see :data:`STABILITY_UNITS`)."""

    matrix: np.ndarray
    columns: tuple = STABILITY_COLUMNS
    model: str = "truth"

    def to_dict(self) -> dict:
        """The keys ``flapcli derivatives --stability --json`` gives them: ``stability`` (the
        matrix, rows Fx..Mz, SI), ``stability_rows`` and ``stability_columns``."""
        return jsonable(
            {
                "stability": self.matrix,
                "stability_rows": list(WRENCH_NAMES),
                "stability_columns": list(self.columns),
            }
        )

    def summary(self) -> str:
        """The damping terms (the diagonal) and the couplings of the fore/aft and sideways
        speeds into the moments (dMy/dw, dMz/dv: what makes the open-loop hover unstable)."""
        m = np.asarray(self.matrix, float)
        cols = list(self.columns)
        diag = ", ".join(
            f"d{o}/d{c} {m[i, i]:.4g}" for i, (o, c) in enumerate(zip(WRENCH_NAMES, cols, strict=True))
        )
        return (
            f"stability derivatives at hover ({self.model} model; N or N m per m/s or rad/s)\n"
            f"damping: {diag}\n"
            f"speed into moment: dMy/dw {m[4, cols.index('w')]:.4g}, dMz/dv {m[5, cols.index('v')]:.4g}"
        )

    def __repr__(self) -> str:
        m = np.asarray(self.matrix, float)
        c = list(self.columns)
        return short_repr(
            self,
            model=self.model,
            dFx_du=m[0, c.index("u")],
            dMy_dw=m[4, c.index("w")],
            dMz_dv=m[5, c.index("v")],
        )

    def to_pandas(self):
        """:meth:`records` as a DataFrame."""
        import pandas as pd

        return pd.DataFrame(self.records())

    def records(self) -> list[dict]:
        """One row per output (Fx..Mz), one column per velocity or rate (units: see the class)."""
        return [
            {"output": out, **{c: float(self.matrix[i, j]) for j, c in enumerate(self.columns)}}
            for i, out in enumerate(WRENCH_NAMES)
        ]


def stability_derivatives(
    vehicle: Vehicle,
    dv: float = 1e-5,
    dw: float = 1e-3,
    n_elements: int = 24,
    nodes_per_segment: int = 48,
    model: str = "truth",
) -> StabilityDerivatives:
    """Central differences of a model's cycle average about hover.

    Steps: ``dv`` m/s for velocities, ``dw`` rad/s for rates. The truth model is not smooth at
    rest (the lift direction jumps where the relative wind crosses the plate normal near stroke
    reversal), which leaves an O(step) error; at these steps it is below 1e-5 relative, and the
    cross terms that vanish by symmetry stay below 1e-5 of their row (docs/theory/model.md).

    Examples
    --------
    >>> from flapcli import paper_vehicle, stability_derivatives
    >>> S = stability_derivatives(paper_vehicle()).matrix
    >>> f"{S[0, 0]:.4e}"  # dFx/du, N/(m/s): the lift falls as the body climbs
    '-1.9508e-04'
    """
    from . import checks

    checks.spec_argument(vehicle, Vehicle, "vehicle", checks.VEHICLE_HINT)
    checks.real(dv, "dv", gt=0, le=1.0)
    checks.real(dw, "dw", gt=0, le=10.0)
    checks.integer(n_elements, "n_elements", ge=2, le=400)
    checks.integer(nodes_per_segment, "nodes_per_segment", ge=4, le=10_000)
    checks.one_of(model, "model", AERO_MODELS)
    if not AERO_MODELS[model].body_motion_loads:
        return StabilityDerivatives(np.zeros((6, 6)), model=model)
    S = np.zeros((6, 6))
    for j in range(6):
        h = dv if j < 3 else dw
        e = np.zeros(6)
        e[j] = h
        plus = model_cycle_average(vehicle, e[:3], e[3:], None, model, n_elements, nodes_per_segment)
        minus = model_cycle_average(vehicle, -e[:3], -e[3:], None, model, n_elements, nodes_per_segment)
        S[:, j] = (plus - minus) / (2 * h)
    return StabilityDerivatives(S, model=model)
