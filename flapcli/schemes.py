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

from .aero.coefficients import drag_coefficient, lift_coefficient
from .averaging import DEFAULT_TIMING, Timing, hover_matrices_batch
from .geometry import planform_moments
from .vehicle import Vehicle


def vehicle_value(v: Vehicle, path: str) -> float:
    """The value (SI) of a dotted path of a vehicle, as a sweep sees it: ``wing_left.*`` the
    left wing's (the right one's where it is not overridden), ``wing_root_left.*`` the left root
    in its own coordinates (the mirror of ``wing_root`` by default), ``cg.*`` zero by default."""
    head, _, tail = path.partition(".")
    if head == "wing_left":
        return float(getattr(v.wing_of(-1), tail))
    if head == "wing_root_left":
        if v.wing_root_left is None:
            return float(v.wing_root["xyz".index(tail)] * (-1.0 if tail == "y" else 1.0))
        return float(v.wing_root_left["xyz".index(tail)])
    if head == "cg":
        return 0.0 if v.cg is None else float(v.cg["xyz".index(tail)])
    if head == "wing_root":
        return float(v.wing_root["xyz".index(tail)])
    if tail:
        return float(getattr(getattr(v, head), tail))
    return float(getattr(v, head))


def vehicle_values(vehicles: list[Vehicle]) -> Callable[[str], np.ndarray]:
    """``value(path)`` over a list of vehicles: the (N,) array of a dotted path's values
    (:func:`vehicle_value`)."""

    def value(path: str) -> np.ndarray:
        return np.array([vehicle_value(v, path) for v in vehicles], dtype=float)

    return value


def quasi_steady_batch(value: Callable[[str], np.ndarray], wing: str = "wing") -> dict[str, np.ndarray]:
    """kL, kD (N s^2/rad^2), ycp, xcp (m), IA (m^4), I3 (m^5), area (m^2) of the simplified
    model over a batch (as :class:`flapcli.aero.quasi_steady.QuasiSteadyConstants`), of the
    right wing (``wing``) or of the left (``wing_left``)."""
    m = planform_moments(value(f"{wing}.chord"), value(f"{wing}.taper_start"), value(f"{wing}.length"))
    alpha, rho = value(f"{wing}.alpha"), value("air_density")
    q = 0.5 * rho * m["IA"]
    return {
        "kL": q * lift_coefficient(alpha),
        "kD": q * drag_coefficient(alpha),
        "ycp": m["I3"] / m["IA"],
        "xcp": -0.5 * m["I2c2"] / m["IA"],
        "IA": m["IA"],
        "I3": m["I3"],
        "area": m["area"],
    }


def output_scales_batch(value: Callable[[str], np.ndarray]) -> np.ndarray:
    """Scales (N, 6) of [Fx, Fy, Fz, Mx, My, Mz]: the weight (N) and the weight times the body
    height (N m), unless ``scaling.force`` / ``scaling.moment`` override them."""
    weight = value("mass") * value("gravity")
    f, m = value("scaling.force"), value("scaling.moment")
    fs = np.where(np.isfinite(f), f, weight)
    ms = np.where(np.isfinite(m), m, weight * value("body.height"))
    return np.stack([fs, fs, fs, ms, ms, ms], axis=-1)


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
    def from_values(cls, value: Callable[[str], np.ndarray], timing: Timing = DEFAULT_TIMING) -> HoverBatch:
        """From ``value(path)``: the (N,) values of a vehicle's dotted path (``wing.chord``,
        ``limits.eta_max`` ...) over the batch."""
        k = quasi_steady_batch(value)
        kl = quasi_steady_batch(value, "wing_left")
        weight = value("mass") * value("gravity")
        w0 = np.sqrt(2 * weight / (k["kL"] + kl["kL"]))  # sqrt(m g / kL) for mirror-image wings
        cg = [value(f"cg.{a}") for a in "xyz"]
        rx, ry, rz = (value(f"wing_root.{a}") - c for a, c in zip("xyz", cg, strict=True))
        lx, ly, lz = (value(f"wing_root_left.{a}") - c for a, c in zip("xyz", cg, strict=True))
        B1, B2 = hover_matrices_batch(
            k["kL"],
            k["kD"],
            k["ycp"],
            k["xcp"],
            value("wing.alpha"),
            rx,
            ry,
            rz,
            w0,
            timing,
            # the mirrored form: the left root lies at (dx, -hw, dz)
            left=(kl["kL"], kl["kD"], kl["ycp"], kl["xcp"], value("wing_left.alpha"), lx, -ly, lz),
        )
        frac = value("limits.omega_range_fraction")
        lo = np.where(np.isfinite(value("limits.omega_min")), value("limits.omega_min"), w0 * (1 - frac))
        hi = np.where(np.isfinite(value("limits.omega_max")), value("limits.omega_max"), w0 * (1 + frac))
        return cls(
            B1=B1,
            B2=B2,
            omega0=w0,
            delta_max=value("limits.delta_max_fraction") * w0,
            omega_lo=lo - w0,
            omega_hi=hi - w0,
            eta_max=value("limits.eta_max"),
            bobweight_travel=value("scaling.bobweight_travel"),
            weight=weight,
            timing=timing,
        )

    @classmethod
    def from_vehicles(cls, vehicles: list[Vehicle], timing: Timing = DEFAULT_TIMING) -> HoverBatch:
        return cls.from_values(vehicle_values(vehicles), timing)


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
    """One actuation scheme: its inputs (with units) and how it builds its matrices;
    ``held_differs``: an input held cycle after cycle acts differently from one wingbeat's
    (its persistent matrix is not B_A1: the rank report adds the persistent rank)."""

    name: str
    inputs: tuple[str, ...]
    input_units: tuple[str, ...]
    description: str
    build: Callable[[HoverBatch], SchemeMatrices]
    held_differs: bool = False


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
            held_differs=True,
        ),
    )
}
