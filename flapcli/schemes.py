"""The registry of actuation schemes: one definition serves ``flapcli rank`` and the sweeps.

A scheme maps the hover control derivatives of a batch of designs to its own inputs: control
effectiveness B (N, 6, m), the effectiveness of inputs held cycle after cycle, the admissible
input ranges (for scaling) and the increment bounds about hover. Everything is vectorised over
designs; a single vehicle is a batch of one. Adding a scheme is one entry in :data:`SCHEMES`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .aero.quasi_steady import QuasiSteadyConstants
from .averaging import hover_matrices_batch
from .vehicle import Vehicle


@dataclass(frozen=True)
class HoverBatch:
    """Hover quantities of N designs (SI): what a scheme needs to build its matrices.

    Attributes
    ----------
    B1, B2 : ndarray (N, 6, 6), (N, 6, 2)
        B_A1 and B_A2 = dG/d(eta_prev) at hover, closed form, in ``timing``.
    omega0 : ndarray (N,)
        Hover frequency (rad/s).
    delta_max, omega_lo, omega_hi, eta_max : ndarray (N,)
        Input bounds: largest |delta| (rad/s), frequency increments below and above hover
        (rad/s, negative and positive), largest |bias| (rad).
    bobweight_travel : ndarray (N,)
        Largest CG shift of the bobweight (m).
    weight : ndarray (N,)
        m g (N).
    timing : str
        Bias timing of B1, B2.
    """

    B1: np.ndarray
    B2: np.ndarray
    omega0: np.ndarray
    delta_max: np.ndarray
    omega_lo: np.ndarray
    omega_hi: np.ndarray
    eta_max: np.ndarray
    bobweight_travel: np.ndarray
    weight: np.ndarray
    timing: str

    @classmethod
    def from_vehicles(cls, vehicles: list[Vehicle], timing: str = "realizable") -> HoverBatch:
        ks = [QuasiSteadyConstants.from_vehicle(v) for v in vehicles]
        col = {f: np.array([getattr(k, f) for k in ks]) for f in ("kL", "kD", "ycp", "xcp", "alpha")}
        root = np.array([k.root for k in ks])
        weight = np.array([v.weight for v in vehicles])
        w0 = np.sqrt(weight / col["kL"])
        B1, B2 = hover_matrices_batch(
            col["kL"],
            col["kD"],
            col["ycp"],
            col["xcp"],
            col["alpha"],
            root[:, 0],
            root[:, 1],
            root[:, 2],
            w0,
            timing,
        )
        bounds = np.array([v.limits.omega_bounds(w) for v, w in zip(vehicles, w0, strict=True)])
        return cls(
            B1=B1,
            B2=B2,
            omega0=w0,
            delta_max=np.array([v.limits.delta_max_fraction for v in vehicles]) * w0,
            omega_lo=bounds[:, 0] - w0,
            omega_hi=bounds[:, 1] - w0,
            eta_max=np.array([v.limits.eta_max for v in vehicles]),
            bobweight_travel=np.array([v.scaling_bobweight_travel for v in vehicles]),
            weight=weight,
            timing=timing,
        )


@dataclass(frozen=True)
class SchemeMatrices:
    """A scheme's matrices for N designs: ``B`` (N, 6, m), ``persistent`` (N, 6, m),
    ``ranges`` (N, m) admissible |input| for scaling, ``bounds`` (N, m, 2) increments."""

    B: np.ndarray
    persistent: np.ndarray
    ranges: np.ndarray
    bounds: np.ndarray


@dataclass(frozen=True)
class SchemeDef:
    """One actuation scheme: its inputs (with units) and how it builds its matrices."""

    name: str
    inputs: tuple[str, ...]
    input_units: tuple[str, ...]
    description: str
    build: Callable[[HoverBatch], SchemeMatrices]


def _sccpfm_parts(h: HoverBatch):
    wr = np.maximum(-h.omega_lo, h.omega_hi)
    ranges = np.stack([h.delta_max, h.delta_max, wr, wr], -1)
    lo = np.stack([-h.delta_max, -h.delta_max, h.omega_lo, h.omega_lo], -1)
    hi = np.stack([h.delta_max, h.delta_max, h.omega_hi, h.omega_hi], -1)
    return h.B1[:, :, :4], ranges, np.stack([lo, hi], -1)


def _sccpfm(h: HoverBatch) -> SchemeMatrices:
    B, ranges, bounds = _sccpfm_parts(h)
    return SchemeMatrices(B, B, ranges, bounds)


def _bobweight(h: HoverBatch) -> SchemeMatrices:
    B4, r4, b4 = _sccpfm_parts(h)
    col = np.zeros((B4.shape[0], 6, 1))
    col[:, 4, 0] = -h.weight  # dMy/dz_cg = -m g: the only hover effect of a CG shift along z
    B = np.concatenate([B4, col], axis=2)
    z = h.bobweight_travel
    bounds = np.concatenate([b4, np.stack([-z, z], -1)[:, None, :]], axis=1)
    return SchemeMatrices(B, B, np.concatenate([r4, z[:, None]], axis=1), bounds)


def _bias(h: HoverBatch) -> SchemeMatrices:
    B4, r4, b4 = _sccpfm_parts(h)
    e = h.eta_max
    persistent = h.B1.copy()
    persistent[:, :, 4:] += h.B2  # a bias held cycle after cycle: B_A1 + B_A2 on its columns
    ranges = np.concatenate([r4, np.stack([e, e], -1)], axis=1)
    bounds = np.concatenate([b4, np.stack([np.stack([-e, e], -1)] * 2, axis=1)], axis=1)
    return SchemeMatrices(h.B1, persistent, ranges, bounds)


SCHEMES: dict[str, SchemeDef] = {
    s.name: s
    for s in (
        SchemeDef(
            "sccpfm",
            ("delta_R", "delta_L", "d_omega_R", "d_omega_L"),
            ("rad/s",) * 4,
            "split cycle and frequency per wing",
            _sccpfm,
        ),
        SchemeDef(
            "bobweight",
            ("delta_R", "delta_L", "d_omega_R", "d_omega_L", "z_cg"),
            ("rad/s",) * 4 + ("m",),
            "sccpfm plus a mass shifting the CG along body z",
            _bobweight,
        ),
        SchemeDef(
            "bias",
            ("delta_R", "delta_L", "d_omega_R", "d_omega_L", "eta_R", "eta_L"),
            ("rad/s",) * 4 + ("rad", "rad"),
            "sccpfm plus a wing bias per wing (the paper's six inputs)",
            _bias,
        ),
    )
}
