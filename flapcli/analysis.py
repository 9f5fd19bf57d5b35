"""What the vehicle can control: ranks, stability derivatives, hover modes, controllability.

Result objects only (``to_pandas``/``to_dict``); no plotting, no files. SI throughout.

Hover linear model (12 states, cycle-averaged): ``x = [X, Y, Z, u, v, w, phi_x, phi_y, phi_z,
p, q, r]``: inertial position (m), body velocity (m/s), small rotations about body x, y, z
(rad), body rates (rad/s). At hover body and inertial frames coincide, so
``d(pos)/dt = v``, ``dv/dt = (S_v v + S_w w + B_F u)/m + g [0, phi_z, -phi_y]``,
``d(phi)/dt = w``, ``dw/dt = I^-1 (S_Mv v + S_Mw w + B_M u)``, with ``S`` the truth model's
stability derivatives and ``B`` the scheme's control effectiveness.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from . import linalg
from .aero.quasi_steady import WRENCH_NAMES
from .averaging import DEFAULT_TIMING, RANK_RTOL, Timing, matrix_rank
from .geometry import gauss_legendre
from .result import jsonable, short_repr
from .schemes import SCHEMES, HoverBatch, output_scales_batch, vehicle_values
from .stability import (  # noqa: F401 - re-exported: the hover model's derivatives
    STABILITY_COLUMNS,
    StabilityDerivatives,
    stability_derivatives,
)
from .vehicle import Vehicle

STATE_NAMES = ("X", "Y", "Z", "u", "v", "w", "phi_x", "phi_y", "phi_z", "p", "q", "r")
DEFAULT_RTOL = RANK_RTOL  # (the one definition: flapcli.averaging.RANK_RTOL)


# --------------------------------------------------------------------------- schemes
@dataclass(frozen=True)
class Scheme:
    """An actuation scheme's control effectiveness at hover.

    Attributes
    ----------
    name : str
    inputs : tuple of str
    B : ndarray (6, m)
        d(cycle-averaged wrench)/d(input), rows Fx..Mz (N, N m per input unit).
    input_ranges : ndarray (m,)
        Admissible |input| used to scale (rad/s, rad, m).
    persistent_B : ndarray (6, m)
        Effect of an input held constant cycle after cycle (for the bias: B_A1 + B_A2).
    """

    name: str
    inputs: tuple
    B: np.ndarray
    input_ranges: np.ndarray
    input_units: tuple
    persistent_B: np.ndarray
    input_bounds: np.ndarray  # (m, 2): lower, upper increments about hover


def actuation_schemes(vehicle: Vehicle, timing: Timing = DEFAULT_TIMING) -> dict[str, Scheme]:
    """The schemes of :data:`flapcli.schemes.SCHEMES` at hover for one vehicle: ``sccpfm``
    (delta, omega per wing), ``bobweight`` (sccpfm plus a CG shift along body z: dMy/dz_cg =
    -m g), ``bias`` (the paper's 6 inputs)."""
    h = HoverBatch.from_vehicles([vehicle], timing)
    out = {}
    for name, d in SCHEMES.items():
        m = d.build(h)
        out[name] = Scheme(name, d.inputs, m.B[0], m.ranges[0], d.input_units, m.persistent[0], m.bounds[0])
    return out


def output_scales(vehicle: Vehicle) -> np.ndarray:
    """Scales of [Fx, Fy, Fz, Mx, My, Mz]: weight (N) and weight x body height (N m), unless
    the vehicle's ``scaling`` overrides them."""
    return output_scales_batch(vehicle_values([vehicle]))[0]


def input_output_scales(vehicle: Vehicle) -> tuple[dict[str, float], np.ndarray]:
    """The admissible range of each input (rad/s, rad, m; the bias's also for eta_prev) and the
    scale of each wrench axis (N, N m): what makes control derivatives comparable."""
    h = HoverBatch.from_vehicles([vehicle])
    ranges: dict[str, float] = {}
    for d in SCHEMES.values():
        m = d.build(h)
        ranges.update(zip(d.inputs, (float(x) for x in m.ranges[0]), strict=True))
    ranges["eta_prev_R"], ranges["eta_prev_L"] = ranges["eta_R"], ranges["eta_L"]
    return ranges, output_scales(vehicle)


def numerical_rank(M: np.ndarray, rtol: float = DEFAULT_RTOL) -> tuple[int, np.ndarray]:
    """Rank: the number of singular values above ``rtol`` times the largest
    (:func:`flapcli.averaging.matrix_rank`)."""
    return matrix_rank(M, rtol)


def condition_numbers(
    B: np.ndarray, input_ranges: np.ndarray, output_scales: np.ndarray
) -> tuple[float, float]:
    """The condition number of a control-effectiveness matrix as flapcli reports it: (scaled, SI).

    *Scaled* (the one to compare): the largest over the smallest singular value of ``B`` with
    each input over its admissible range and each output over its scale (weight for forces,
    weight x body height for moments; :func:`input_output_scales`), the matrix of
    :func:`numerical_rank` in ``flapcli rank``. *SI*: the same of ``B`` in SI units, which
    depends on the units chosen (rad/s against rad, N against N m). ``inf`` when the smallest
    singular value is 0. ``flapcli derivatives`` and ``flapcli rank`` both show both, labelled.
    """
    B = np.asarray(B, float)
    Bs = B / np.asarray(output_scales, float)[:, None] * np.asarray(input_ranges, float)[None, :]

    def cond(M):
        sv = np.linalg.svd(M, compute_uv=False)
        return float(sv[0] / sv[-1]) if sv.size and sv[-1] > 0 else math.inf

    return cond(Bs), cond(B)


def name_directions(null_basis: np.ndarray, names=WRENCH_NAMES, tol: float = 1e-6) -> list[str]:
    """Name the directions spanned by ``null_basis`` (6, k): lone axes first ("Fy"), then each
    remaining combination by its two largest parts ("My independently of Fz")."""
    N = np.array(null_basis, dtype=float)
    out = []
    if N.size == 0:
        return out
    Q, _ = np.linalg.qr(N)
    for i, name in enumerate(names):
        e = np.zeros(len(names))
        e[i] = 1.0
        if np.linalg.norm(e - Q @ (Q.T @ e)) < 1e-6:
            out.append(name)
    axes = [i for i, n in enumerate(names) if n in out]
    # remove the lone axes from the basis and name what is left
    P = np.eye(len(names))
    for i in axes:
        P[i, i] = 0.0
    R = P @ Q
    if R.size:
        U, s, _ = np.linalg.svd(R, full_matrices=False)
        for j in range(int(np.sum(s > 1e-6))):
            v = U[:, j]
            order = np.argsort(-np.abs(v))
            big = [i for i in order if abs(v[i]) > tol * np.abs(v).max() and abs(v[i]) > 1e-3]
            if len(big) >= 2:
                out.append(f"{names[big[0]]} independently of " + ", ".join(names[i] for i in big[1:]))
            elif big:
                out.append(names[big[0]])
    return out


@dataclass(frozen=True)
class HoverModel:
    """Cycle-averaged linear hover dynamics ``dx/dt = A x + B u`` (12 states, see module)."""

    A: np.ndarray
    B: np.ndarray
    inputs: tuple
    states: tuple = STATE_NAMES

    @property
    def eigenvalues(self) -> np.ndarray:
        ev = np.linalg.eigvals(self.A)
        return ev[np.lexsort((ev.imag, -ev.real))]


def hover_model(
    vehicle: Vehicle, B_wrench: np.ndarray, stability: StabilityDerivatives, inputs=()
) -> HoverModel:
    """Linearise the rigid body about hover with the stability derivatives and a wrench input
    matrix (6, m)."""
    m = vehicle.mass
    g = vehicle.gravity
    Iinv = 1.0 / vehicle.inertia_diag
    S = stability.matrix
    A = np.zeros((12, 12))
    A[0:3, 3:6] = np.eye(3)
    A[3:6, 3:6] = S[:3, :3] / m
    A[3:6, 9:12] = S[:3, 3:] / m
    A[4, 8] = g  # dv/dt = g phi_z
    A[5, 7] = -g  # dw/dt = -g phi_y
    A[6:9, 9:12] = np.eye(3)
    A[9:12, 3:6] = Iinv[:, None] * S[3:, :3]
    A[9:12, 9:12] = Iinv[:, None] * S[3:, 3:]
    B = np.zeros((12, B_wrench.shape[1]))
    B[3:6] = B_wrench[:3] / m
    B[9:12] = Iinv[:, None] * B_wrench[3:]
    return HoverModel(A, B, tuple(inputs))


class StateSpace(NamedTuple):
    """A continuous-time linear model ``dx/dt = A x + B u``, ``y = C x + D u`` with names.

    ``StateSpace(*ss[:4])`` of ``scipy.signal`` or ``control.ss(*ss[:4])`` of python-control
    take it directly.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    states: tuple
    inputs: tuple
    outputs: tuple


def _check_stability(stability) -> None:
    """A ``stability`` argument: None or StabilityDerivatives with a finite 6x6 matrix."""
    if stability is None:
        return
    if not isinstance(stability, StabilityDerivatives):
        raise TypeError(
            f"stability: expected StabilityDerivatives (flapcli.stability_derivatives) or None, "
            f"got {type(stability).__name__}"
        )
    m = np.asarray(stability.matrix)
    if m.shape != (6, 6):
        raise ValueError(f"stability: the matrix must be 6 x 6, got shape {m.shape}")
    if not np.all(np.isfinite(m)):
        raise ValueError("stability: the matrix must be finite (it holds NaN or inf)")


def hover_state_space(
    vehicle: Vehicle,
    scheme: str = "bias",
    timing: Timing = DEFAULT_TIMING,
    stability: StabilityDerivatives | None = None,
) -> StateSpace:
    """The cycle-averaged linear hover model of a vehicle under an actuation scheme.

    States ``X, Y, Z`` (m, inertial), ``u, v, w`` (m/s, body), ``phi_x, phi_y, phi_z`` (rad,
    small rotations about body x, y, z), ``p, q, r`` (rad/s); inputs the scheme's
    (:data:`flapcli.schemes.SCHEMES`: rad/s, rad or m); outputs the full state.

    Examples
    --------
    >>> import scipy.signal
    >>> from flapcli import hover_state_space, paper_vehicle
    >>> ss = hover_state_space(paper_vehicle(), "bias")
    >>> ss.A.shape, ss.B.shape, ss.inputs[:2]
    ((12, 12), (12, 6), ('delta_R', 'delta_L'))
    >>> sys = scipy.signal.StateSpace(*ss[:4])
    """
    from . import checks
    from .averaging import TIMINGS

    checks.spec_argument(vehicle, Vehicle, "vehicle", checks.VEHICLE_HINT)
    checks.one_of(scheme, "scheme", SCHEMES)
    checks.one_of(timing, "timing", TIMINGS)
    _check_stability(stability)
    stab = stability or stability_derivatives(vehicle)
    sch = actuation_schemes(vehicle, timing)[scheme]
    model = hover_model(vehicle, sch.B, stab, sch.inputs)
    n, m = model.B.shape
    return StateSpace(model.A, model.B, np.eye(n), np.zeros((n, m)), STATE_NAMES, sch.inputs, STATE_NAMES)


def state_scales(vehicle: Vehicle, tau: float = 0.1) -> np.ndarray:
    """State scales for the Gramian: body height h for positions, h / tau for velocities,
    1 rad for angles, 1/tau for rates (tau = 0.1 s, a manoeuvre time)."""
    h = vehicle.body.height
    return np.array([h] * 3 + [h / tau] * 3 + [1.0] * 3 + [1.0 / tau] * 3)


def controllability(
    A: np.ndarray,
    B: np.ndarray,
    x_scale: np.ndarray,
    u_scale: np.ndarray,
    horizon: float = 0.5,
    rtol: float = DEFAULT_RTOL,
) -> dict:
    """Kalman rank, smallest eigenvalue of the scaled finite-horizon Gramian, PBH modes.

    The Gramian ``W(T) = int_0^T e^{At} B B^T e^{A^T t} dt`` (composite Gauss quadrature of
    matrix exponentials; Van Loan's block exponential loses all precision here because the
    roll damping makes e^{-AT} huge) is taken in scaled
    coordinates ``x_s = x / x_scale``, ``u_s = u / u_scale``; its smallest eigenvalue is the
    least scaled state energy reachable with unit scaled input energy over ``horizon`` (s).
    """
    n = A.shape[0]
    Dx = np.diag(1.0 / x_scale)
    As = Dx @ A @ np.diag(x_scale)
    Bs = Dx @ B @ np.diag(u_scale)
    C = np.hstack([np.linalg.matrix_power(As, i) @ Bs for i in range(n)])
    # normalise the Krylov blocks column-wise so one scale does not swamp the rank test
    Cn = C / np.maximum(np.linalg.norm(C, axis=0), 1e-300)
    rank, _ = numerical_rank(Cn, rtol)
    xg, wg = gauss_legendre(8)
    panels = 16
    W = np.zeros((n, n))
    BBt = Bs @ Bs.T
    for k in range(panels):
        a, b = horizon * k / panels, horizon * (k + 1) / panels
        for xi, wi in zip(xg, wg, strict=True):
            E = linalg.expm(As * (a + (b - a) * (xi + 1) / 2))
            W += (b - a) / 2 * wi * (E @ BBt @ E.T)
    W = 0.5 * (W + W.T)
    gram_min = float(np.min(np.linalg.eigvalsh(W)))
    modes = []
    for lam in np.linalg.eigvals(As):
        pbh = np.hstack([As - lam * np.eye(n), Bs.astype(complex)])
        r, _ = numerical_rank(pbh, 1e-9)
        if r < n:
            modes.append(complex(lam))
    return {"rank": rank, "gramian_min_eig": gram_min, "uncontrollable_modes": modes, "horizon_s": horizon}


def attainable_wrench(B: np.ndarray, bounds: np.ndarray, names=WRENCH_NAMES) -> list[dict]:
    """Largest increment of each wrench axis (both signs) under the input bounds.

    ``pinv``: along the pseudoinverse allocation u = B^+ e_i (what the controller does), scaled
    until the first input reaches its bound (named). ``optimal``: the linear programme's
    optimum over all allocations that produce only that axis.
    """
    from scipy.optimize import linprog

    Bp = np.linalg.pinv(B)
    out = []
    m = B.shape[1]
    for i, name in enumerate(names):
        e = np.zeros(B.shape[0])
        e[i] = 1.0
        for sign in (1.0, -1.0):
            u = Bp @ (sign * e)
            achieved = B @ u
            if np.linalg.norm(achieved - sign * e) > 1e-6 or np.allclose(u, 0):
                out.append({"axis": name, "sign": int(sign), "pinv": 0.0, "saturates": None, "optimal": 0.0})
                continue
            with np.errstate(divide="ignore"):
                lim = np.where(u > 0, bounds[:, 1] / u, np.where(u < 0, bounds[:, 0] / u, np.inf))
            j = int(np.argmin(lim))
            # LP: maximise t with B u = t sign e, bounds on u
            c = np.zeros(m + 1)
            c[-1] = -1.0
            A_eq = np.hstack([B, -(sign * e)[:, None]])
            res = linprog(
                c,
                A_eq=A_eq,
                b_eq=np.zeros(B.shape[0]),
                bounds=[tuple(b) for b in bounds] + [(0, None)],
                method="highs",
            )
            out.append(
                {
                    "axis": name,
                    "sign": int(sign),
                    "pinv": float(lim[j]),
                    "saturates": j,
                    "optimal": float(res.x[-1]) if res.success else math.nan,
                }
            )
    return out


@dataclass
class SchemeReport:
    """Rank and controllability of one scheme (result object)."""

    scheme: Scheme
    rank: int
    singular_values: np.ndarray
    singular_values_scaled: np.ndarray
    condition_number: float
    condition_number_scaled: float
    uncontrollable_directions: list
    hover: dict
    attainable: list
    persistent: dict = field(default_factory=dict)
    five_dof: dict | None = None

    def to_dict(self) -> dict:
        names = self.scheme.inputs
        att = []
        for a in self.attainable:
            att.append(
                {
                    "axis": a["axis"],
                    "sign": a["sign"],
                    "max_pinv": a["pinv"],
                    "max_optimal": a["optimal"],
                    "saturates_first": names[a["saturates"]] if a["saturates"] is not None else None,
                    "unit": "N" if a["axis"].startswith("F") else "N m",
                }
            )
        d = {
            "inputs": list(names),
            "input_units": list(self.scheme.input_units),
            "rank": self.rank,
            "singular_values": self.singular_values,
            "singular_values_scaled": self.singular_values_scaled,
            "condition_number": self.condition_number,
            "condition_number_scaled": self.condition_number_scaled,
            "uncontrollable_directions": self.uncontrollable_directions,
            "hover_controllability_rank": self.hover["rank"],
            "gramian_min_eig": self.hover["gramian_min_eig"],
            "uncontrollable_modes": [[z.real, z.imag] for z in self.hover["uncontrollable_modes"]],
            "attainable": att,
        }
        if self.persistent:
            d["persistent"] = self.persistent
        if self.five_dof is not None:
            d["five_dof"] = self.five_dof
        return d


@dataclass
class RankResult:
    """What a vehicle can control, per scheme, and its open-loop hover modes."""

    vehicle_name: str
    rtol: float
    schemes: dict
    hover_modes: np.ndarray
    stability: StabilityDerivatives
    timing: str
    explanation: list
    output_scales: np.ndarray = field(default_factory=lambda: np.ones(6))  # N, N m

    def to_dict(self) -> dict:
        out = {name: rep.to_dict() for name, rep in self.schemes.items()}
        out["hover_modes"] = [[z.real, z.imag] for z in self.hover_modes]
        out["unstable_modes"] = [
            {"eigenvalue": [z.real, z.imag], "doubling_time_s": math.log(2) / z.real}
            for z in self.hover_modes
            if z.real > 1e-9
        ]
        out["rank_rtol"] = self.rtol
        out["timing"] = self.timing
        out["stability"] = self.stability.matrix
        out["explanation"] = self.explanation
        return jsonable(out)

    def summary(self) -> str:
        """One line per scheme (rank, scaled condition number, what it cannot produce), then
        the open-loop hover's unstable modes."""
        lines = [f"{self.vehicle_name}: what each actuation scheme controls at hover ({self.timing} timing)"]
        for name, rep in self.schemes.items():
            missing = ", ".join(rep.uncontrollable_directions)
            lines.append(
                f"  {name}: rank {rep.rank} of 6, condition number {rep.condition_number_scaled:.4g} "
                f"(scaled), hover controllability rank {rep.hover['rank']}; "
                + (f"cannot produce {missing}" if missing else "produces every axis")
            )
        unstable = [z for z in self.hover_modes if z.real > 1e-9]
        if unstable:
            modes = ", ".join(f"{z.real:.4g}{z.imag:+.4g}j 1/s" for z in unstable)
            lines.append(f"open-loop hover: {len(unstable)} unstable modes ({modes})")
        else:
            lines.append("open-loop hover: no unstable mode")
        return "\n".join(lines)

    def __repr__(self) -> str:
        ranks = {name: rep.rank for name, rep in self.schemes.items()}
        unstable = sum(1 for z in self.hover_modes if z.real > 1e-9)
        return short_repr(
            self, vehicle=self.vehicle_name, ranks=ranks, unstable_modes=unstable, timing=self.timing
        )

    def to_pandas(self):
        """:meth:`records` as a DataFrame."""
        import pandas as pd

        return pd.DataFrame(self.records())

    def records(self) -> list[dict]:
        """One row per scheme and singular value."""
        rows = []
        for name, rep in self.schemes.items():
            for i, sv in enumerate(rep.singular_values):
                rows.append(
                    {
                        "scheme": name,
                        "index": i,
                        "singular_value": sv,
                        "singular_value_scaled": rep.singular_values_scaled[i],
                        "rank": rep.rank,
                        "condition_number": rep.condition_number,
                        "condition_number_scaled": rep.condition_number_scaled,
                        "hover_controllability_rank": rep.hover["rank"],
                        "gramian_min_eig": rep.hover["gramian_min_eig"],
                        "uncontrollable_directions": "; ".join(rep.uncontrollable_directions),
                    }
                )
        return rows


def _scheme_report(vehicle, sch: Scheme, stab, rtol, y_scale, x_scale) -> SchemeReport:
    Bs = (sch.B / y_scale[:, None]) * sch.input_ranges[None, :]
    rank, sv = numerical_rank(sch.B, rtol)
    rank_s, sv_s = numerical_rank(Bs, rtol)
    U, s, _ = np.linalg.svd(Bs)
    null = U[:, rank_s:] if rank_s < 6 else np.zeros((6, 0))
    directions = name_directions(null)
    model = hover_model(vehicle, sch.B, stab, sch.inputs)
    ctrb = controllability(model.A, model.B, x_scale, sch.input_ranges, rtol=rtol)
    cond_scaled, cond_si = condition_numbers(sch.B, sch.input_ranges, y_scale)
    rep = SchemeReport(
        scheme=sch,
        rank=rank_s,
        singular_values=sv,
        singular_values_scaled=sv_s,
        condition_number=cond_si,
        condition_number_scaled=cond_scaled,
        uncontrollable_directions=directions,
        hover=ctrb,
        attainable=attainable_wrench(sch.B, sch.input_bounds),
    )
    if SCHEMES[sch.name].held_differs:
        Ps = (sch.persistent_B / y_scale[:, None]) * sch.input_ranges[None, :]
        pr, psv = numerical_rank(Ps, rtol)
        Up, _, _ = np.linalg.svd(Ps)
        pm = hover_model(vehicle, sch.persistent_B, stab, sch.inputs)
        pc = controllability(pm.A, pm.B, x_scale, sch.input_ranges, rtol=rtol)
        rep.persistent = {
            "rank": pr,
            "singular_values_scaled": psv,
            "uncontrollable_directions": name_directions(Up[:, pr:]),
            "hover_controllability_rank": pc["rank"],
            "gramian_min_eig": pc["gramian_min_eig"],
        }
        # the paper's 5-DOF controller commands Fx, Fz, Mx, My, Mz and never Fy
        sel = np.delete(np.eye(6), 1, axis=1) * y_scale[:, None]
        fm = hover_model(vehicle, sel, stab, ("Fx", "Fz", "Mx", "My", "Mz"))
        fc = controllability(fm.A, fm.B, x_scale, np.ones(5), rtol=rtol)
        rep.five_dof = {
            "commands": ["Fx", "Fz", "Mx", "My", "Mz"],
            "hover_controllability_rank": fc["rank"],
            "gramian_min_eig": fc["gramian_min_eig"],
            "uncontrollable_modes": [[z.real, z.imag] for z in fc["uncontrollable_modes"]],
        }
    return rep


def rank_analysis(
    vehicle: Vehicle,
    schemes: tuple[str, ...] = tuple(SCHEMES),
    rtol: float = DEFAULT_RTOL,
    timing: Timing = DEFAULT_TIMING,
    stability: StabilityDerivatives | None = None,
) -> RankResult:
    """Ranks, conditioning, named missing directions, hover modes and controllability."""
    from . import checks
    from .averaging import TIMINGS

    checks.spec_argument(vehicle, Vehicle, "vehicle", checks.VEHICLE_HINT)
    schemes = checks.names(schemes, "schemes", SCHEMES)
    checks.real(rtol, "rtol", gt=0, lt=1)
    checks.one_of(timing, "timing", TIMINGS)
    _check_stability(stability)
    stab = stability or stability_derivatives(vehicle)
    all_s = actuation_schemes(vehicle, timing)
    y_scale = output_scales(vehicle)
    x_scale = state_scales(vehicle)
    reps = {name: _scheme_report(vehicle, all_s[name], stab, rtol, y_scale, x_scale) for name in schemes}
    hm = hover_model(vehicle, np.zeros((6, 1)), stab)
    modes = hm.eigenvalues
    motions = mode_motions(hm.A, x_scale)
    return RankResult(vehicle.name, rtol, reps, modes, stab, timing, explain(reps, modes, motions), y_scale)


#: The hover states that move together in each kind of mode (indices of :data:`STATE_NAMES`):
#: body x is vertical, z fore/aft (where the wings sweep), y lateral.
MOTIONS = {
    "fore/aft translation and pitch (dMy/dw)": (2, 5, 7, 10),
    "lateral translation and rotation about body z (dMz/dv)": (1, 4, 8, 11),
    "vertical translation and rotation about body x": (0, 3, 6, 9),
}


def mode_motions(A: np.ndarray, x_scale: np.ndarray) -> dict[complex, str]:
    """For each eigenvalue of ``A`` (12 hover states), the motion (:data:`MOTIONS`) that holds
    most of its eigenvector, the states scaled by ``x_scale``."""
    lam, vec = np.linalg.eig(A)
    out = {}
    for k, z in enumerate(lam):
        share = np.abs(vec[:, k] / x_scale) ** 2
        out[complex(z)] = max(MOTIONS, key=lambda m: share[list(MOTIONS[m])].sum())
    return out


def explain(reps: dict, modes: np.ndarray, motions: dict | None = None) -> list[str]:
    """Plain-language reading of the numbers; ``motions`` (:func:`mode_motions`) names what
    each unstable mode moves."""
    lines = []
    for name, rep in reps.items():
        miss = ", ".join(rep.uncontrollable_directions) or "none"
        lines.append(
            f"{name}: B has rank {rep.rank} of 6 (cannot produce: {miss}); hover "
            f"dynamics controllability rank {rep.hover['rank']} of 12."
        )
    unstable = [z for z in modes if z.real > 1e-9]
    if unstable:
        fastest = max(z.real for z in unstable)
        what = sorted({(motions or {}).get(complex(z), "") for z in unstable} - {""})
        lines.append(
            f"Open-loop hover has {len(unstable)} unstable mode(s); the fastest doubles "
            f"in {math.log(2) / fastest * 1e3:.0f} ms"
            + (f" (pendulum-like: {'; '.join(what)})." if what else ".")
        )
    if "bias" in reps and reps["bias"].persistent:
        p = reps["bias"].persistent
        lines.append(
            "bias: B_A1 is rank 6 per wingbeat, but only the pitching moment of the bias "
            "persists when it is held: held cycle after cycle the bias gives rank "
            f"{p['rank']} (missing: {', '.join(p['uncontrollable_directions']) or 'none'}). "
            "Fy from the bias comes only from changing it, one wingbeat at a time."
        )
    if any(rep.rank < 6 and rep.hover["rank"] == 12 for rep in reps.values()):
        lines.append(
            "Kalman controllability and wrench rank disagree: a scheme that cannot produce "
            "every force and moment independently can still steer all 12 hover states, because "
            "gravity couples attitude into translation (tilting body x toward Y or Z turns the "
            "lift into a side or fore/aft force). Rank of B counts instantaneous independent "
            "wrench axes; controllability counts what can be reached over time, and the Gramian "
            "says at what cost."
        )
    return lines
