"""The registry of sweep metrics: one object per metric, with its columns and its evaluation.

A metric turns a batch of vehicles into columns of results.csv. Closed-form metrics are
vectorised over the batch (no quadrature per design); per-design metrics (a flight) run one
design at a time so that one failing design does not take the batch with it.

Each metric declares its columns once (:class:`Column`: name, unit, meaning, smoothness, display
name). Adding a metric is one entry in :data:`METRICS`, in this file: ``flapcli sweep`` writes its
columns, ``flapcli optimize`` may name them as objectives and constraints (and picks its method by
their smoothness), and the column registry (:mod:`flapcli.report.columns`, so ``columns.json`` and
the output reference), the figures' axis names and the configuration reference read them here.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import Any

import numpy as np

from ..vehicle import Vehicle


class BatchContext:
    """A batch of N designs as arrays, and the quantities the metrics share (computed once).

    ``value(path)`` is the (N,) array of a dotted path into the vehicle: the swept column, or the
    base vehicle's value broadcast. ``vehicles`` builds the :class:`Vehicle` objects, for the
    metrics that need whole vehicles (flights).
    """

    def __init__(self, base: Vehicle, columns: dict[str, np.ndarray], n: int, vehicles=None, controller=None):
        self.base = base
        self.columns = columns
        self.n = n
        self._vehicles = vehicles
        #: the nominal controller every design flies (``fly_design: nominal``), or None
        self.controller = controller

    @classmethod
    def from_vehicles(cls, vehicles: list[Vehicle]) -> BatchContext:
        from ..schemes import vehicle_values
        from .parameters import sweepable_parameters

        value = vehicle_values(vehicles)
        cols = {p: value(p) for p in sweepable_parameters()}
        return cls(vehicles[0], cols, len(vehicles), vehicles)

    def value(self, path: str) -> np.ndarray:
        if path in self.columns:
            return self.columns[path]
        head, _, tail = path.partition(".")
        # a left-wing key the base does not set follows the right wing's (swept or not)
        if head == "wing_left" and (
            self.base.wing_left is None or math.isnan(getattr(self.base.wing_left, tail))
        ):
            return self.value(f"wing.{tail}")
        if head == "wing_root_left" and self.base.wing_root_left is None:
            mirror = self.value(f"wing_root.{tail}")
            return -mirror if tail == "y" else mirror
        from ..schemes import vehicle_values

        return np.broadcast_to(vehicle_values([self.base])(path), (self.n,))

    @cached_property
    def vehicles(self) -> list[Vehicle]:
        if self._vehicles is not None:
            return self._vehicles
        from .parameters import apply_parameters, vehicle_parameters

        cols = {p: c.tolist() for p, c in vehicle_parameters(self.columns).items()}
        return [apply_parameters(self.base, {p: c[i] for p, c in cols.items()}) for i in range(self.n)]

    @cached_property
    def hover(self):
        """:class:`flapcli.schemes.HoverBatch` in the realizable timing (the one flown)."""
        from ..schemes import HoverBatch

        return HoverBatch.from_values(self.value, "realizable")

    @cached_property
    def constants(self) -> dict[str, np.ndarray]:
        """kL, kD, ycp, xcp, IA, I3, area of the simplified model per design."""
        from ..schemes import quasi_steady_batch

        return quasi_steady_batch(self.value)


@dataclass(frozen=True)
class Column:
    """One column a metric writes, declared once.

    Attributes
    ----------
    name : str
        The column's name, or a pattern with placeholders of the column registry
        (``rank_{scheme}``, ``sv_{scheme}_{i}``, ``attainable_{force}_N``, ``saturates_{axis}``).
    unit : str
        Its unit as written (SI; ``1`` dimensionless, ``count``, ``text``).
    meaning : str
        One line for ``columns.json`` and the output reference.
    smooth : bool
        A smooth (analytic) closed form of every sweepable parameter: the optimiser's ``auto``
        method uses the gradient method only when every metric it reads is smooth.
    label : str
        Its name on a figure's axis (the placeholders filled in); empty: the column's name.
    shown : (str, float)
        The unit a figure shows it in and the factor from SI (``("mW", 1e3)``).
    sometimes : bool
        Written only by some designs (a flight whose controller reports it): not among a
        per-design metric's fixed columns.
    """

    name: str
    unit: str
    meaning: str
    smooth: bool = False
    label: str = ""
    shown: tuple[str, float] = ("", 1.0)
    sometimes: bool = False


@dataclass(frozen=True)
class Metric:
    """One sweep metric.

    Attributes
    ----------
    name : str
        Its name in a sweep file's ``metrics:``.
    description : str
        One line for the documentation.
    evaluate : callable
        ``evaluate(ctx, spec) -> {column: values}`` for the batch ``ctx`` (one value per
        design, in order); ``spec`` is the sweep spec.
    columns : tuple of Column
        Every column it writes, in the order it writes them.
    per_design : bool
        Evaluated one design at a time (a flight), each in its own try.
    key_columns : tuple
        The columns a sweep draws by default (its ``plots:`` picks others).
    """

    name: str
    description: str
    evaluate: Callable[[BatchContext, Any], dict[str, Any]]
    columns: tuple[Column, ...] = field(default=())
    per_design: bool = False
    key_columns: tuple = field(default=())

    @property
    def fixed_columns(self) -> tuple[str, ...]:
        """Columns known without evaluating: a per-design metric's declared columns (those every
        design writes); a closed-form metric's are probed on the base design instead."""
        return tuple(c.name for c in self.columns if not c.sometimes) if self.per_design else ()

    @property
    def smooth(self) -> bool:
        """Whether every column it declares is smooth."""
        return all(c.smooth for c in self.columns)


# --------------------------------------------------------------------------- closed forms
def _hover_columns(ctx: BatchContext) -> dict[str, Any]:
    k, h = ctx.constants, ctx.hover
    return {
        "omega0_rad_s": h.omega0,
        "hover_frequency_hz": h.omega0 / (2 * math.pi),
        "IA_m4": k["IA"],
        "kL": k["kL"],
        "kD": k["kD"],
        "xcp_m": k["xcp"],
        "ycp_m": k["ycp"],
        "area_m2": k["area"],
    }


def _derivatives(ctx: BatchContext, spec) -> dict[str, Any]:
    h = ctx.hover
    B1, B2 = h.B1, h.B2
    sv = np.linalg.svd(B1, compute_uv=False)
    return {
        **_hover_columns(ctx),
        "condition_number": sv[:, 0] / sv[:, -1],
        "dMy_deta_persistent": B1[:, 4, 4] + B2[:, 4, 0],
        "dFx_domega": B1[:, 0, 2],
        "dMz_domega": B1[:, 5, 2],
        "dMx_ddelta": B1[:, 3, 0],
    }


def _rank(ctx: BatchContext, spec) -> dict[str, Any]:
    from ..aero.quasi_steady import WRENCH_NAMES
    from ..analysis import DEFAULT_RTOL
    from ..schemes import SCHEMES, output_scales_batch

    cols = _hover_columns(ctx)
    n = ctx.n
    ys = output_scales_batch(ctx.value)
    built = {name: d.build(ctx.hover) for name, d in SCHEMES.items()}
    for name, m in built.items():
        Bs = m.B / ys[:, :, None] * m.ranges[:, None, :]
        sv = np.linalg.svd(Bs, compute_uv=False)
        cols[f"rank_{name}"] = np.sum(sv > DEFAULT_RTOL * sv[:, :1], axis=1)
        with np.errstate(divide="ignore"):
            cols[f"condition_number_scaled_{name}"] = np.where(
                sv[:, -1] > 0, sv[:, 0] / np.where(sv[:, -1] > 0, sv[:, -1], 1), np.inf
            )
        for j in range(sv.shape[1]):
            cols[f"sv_{name}_{j + 1}"] = sv[:, j]
    # attainable wrench of the bias scheme along each axis (pseudoinverse allocation)
    bias = built["bias"]
    Bp = np.linalg.pinv(bias.B)
    rng = bias.ranges
    names_in = SCHEMES["bias"].inputs
    for a, axis in enumerate(WRENCH_NAMES):
        u = Bp[:, :, a]  # inputs per unit of this axis
        with np.errstate(divide="ignore"):
            ratio = np.where(np.abs(u) > 0, rng / np.where(np.abs(u) > 0, np.abs(u), 1), np.inf)
        j = np.argmin(ratio, axis=1)
        unit = "N" if axis.startswith("F") else "Nm"
        cols[f"attainable_{axis}_{unit}"] = ratio[np.arange(n), j]
        cols[f"saturates_{axis}"] = [names_in[k] for k in j]
    return cols


def _power(ctx: BatchContext, spec) -> dict[str, Any]:
    from ..power import power_metrics_batch

    v = ctx.value
    return power_metrics_batch(
        v("wing.chord"),
        v("wing.taper_start"),
        v("wing.length"),
        v("wing.alpha"),
        v("mass"),
        v("gravity"),
        v("air_density"),
        v("air_viscosity"),
        left=tuple(v(f"wing_left.{k}") for k in ("chord", "taper_start", "length", "alpha"))
        if ctx.base.wing_left is not None or any(p.startswith("wing_left.") for p in ctx.columns)
        else None,
        induced_power_factor=v("aero.induced_power_factor"),
    )


# --------------------------------------------------------------------------- flights
def apply_mission_parameters(mission, params: dict):
    """The flown mission with the sweep's mission parameters (:data:`flapcli.sweep.
    MISSION_PARAMETERS`) of one design applied: ``fly.wind_heading`` turns its steady wind,
    ``fly.seed`` seeds its sensor noise and turbulence."""
    from .parameters import MISSION_PARAMETERS

    for path, val in params.items():
        if path not in MISSION_PARAMETERS:
            continue
        env = getattr(mission, "environment", None)
        if path == "fly.wind_heading":
            if env is None:
                raise ValueError("fly.wind_heading: the flown mission has no environment.wind to turn")
            wx, wy, wz = env.wind
            h = math.hypot(wy, wz)
            wind = (wx, -h * math.sin(val), h * math.cos(val))
            mission = replace(mission, environment=replace(env, wind=wind))
        elif path == "fly.seed":
            seed = int(math.floor(val))
            sensors = getattr(mission, "sensors", None)
            if sensors is not None:
                mission = replace(mission, sensors=replace(sensors, seed=seed))
            if env is not None and getattr(env, "turbulence", None) is not None:
                env = replace(env, turbulence=replace(env.turbulence, seed=seed))
                mission = replace(mission, environment=env)
    return mission


#: A flown row keeps its flight's first and last recorded states only: its columns come from
#: the cycle records and from the observers the loop hands every recorded row (tracking errors,
#: rocking), and the final position from the last state (a test checks the row is the same as
#: with the whole history kept)
ROW_KEEP_EVERY = 2**62


def _fly(ctx: BatchContext, spec) -> dict[str, Any]:
    import copy

    from ..fly_mission import fly
    from .parameters import MISSION_PARAMETERS

    mission_cols = {p: c.tolist() for p, c in ctx.columns.items() if p in MISSION_PARAMETERS}
    rows = []
    for i, vehicle in enumerate(ctx.vehicles):
        mission = replace(spec.mission, vehicle=vehicle)
        if mission_cols:
            mission = apply_mission_parameters(mission, {p: c[i] for p, c in mission_cols.items()})
        # a nominal controller is copied fresh for every flight: a flight changes its state
        ctl = None if ctx.controller is None else copy.deepcopy(ctx.controller)
        sensors = getattr(mission, "sensors", None)
        if ctl is not None and sensors is not None and getattr(ctl, "sensors", sensors) != sensors:
            # a controller reading through sensors, this design's own (fly.seed): read through them
            ctl = type(ctl)(ctl.inner, sensors)
        res = fly(mission, controller=ctl, keep_every=ROW_KEEP_EVERY)
        out = {
            "fly_status": res.status,
            "fly_reason": res.reason,
            "fly_simulated_time_s": res.simulated_time,
            "fly_warnings": "; ".join(res.warnings),
        }
        for k, v in res.controller_summary.items():
            if isinstance(v, (int, float)) and not isinstance(v, bool):
                out[f"fly_{k}"] = v
        rows.append(out)
    keys = list(dict.fromkeys(k for r in rows for k in r))
    return {k: [r.get(k) for r in rows] for k in keys}


# --------------------------------------------------------------------------- the registry
_MM = ("mm", 1e3)
_HOVER_COLUMNS = (
    Column(
        "omega0_rad_s",
        "rad/s",
        "hover frequency omega0 (closed form, both wings at trim)",
        smooth=True,
        label="hover frequency",
        shown=("rad/s", 1.0),
    ),
    Column(
        "hover_frequency_hz",
        "Hz",
        "hover frequency omega0 / 2 pi",
        smooth=True,
        label="hover frequency",
        shown=("Hz", 1.0),
    ),
    Column(
        "IA_m4",
        "m^4",
        "second moment of one wing's area about its root",
        smooth=True,
        label="second area moment IA",
        shown=("mm⁴", 1e12),
    ),
    Column(
        "kL",
        "N s^2/rad^2",
        "lift constant: cycle-free lift kL phidot^2 of one wing",
        smooth=True,
        shown=("kg m", 1.0),
    ),
    Column(
        "kD", "N s^2/rad^2", "drag constant: drag kD phidot^2 of one wing", smooth=True, shown=("kg m", 1.0)
    ),
    Column(
        "xcp_m",
        "m",
        "chordwise centre of pressure (from the spar)",
        smooth=True,
        label="chordwise centre xcp",
        shown=_MM,
    ),
    Column(
        "ycp_m",
        "m",
        "spanwise centre of pressure (from the root)",
        smooth=True,
        label="centre of pressure ycp",
        shown=_MM,
    ),
    Column("area_m2", "m^2", "area of one wing", smooth=True, label="wing area", shown=("mm²", 1e6)),
)
_DERIVATIVES_COLUMNS = (
    *_HOVER_COLUMNS,
    Column(
        "condition_number",
        "1",
        "condition number of B_A1 (realizable timing) in SI units",
        label="condition number of B_A1",
    ),
    Column(
        "dMy_deta_persistent",
        "N m/rad",
        "pitching moment per bias held cycle after cycle (B_A1 + B_A2)",
        smooth=True,
        label="persistent dMy/d(bias)",
        shown=("µN m/rad", 1e6),
    ),
    Column(
        "dFx_domega",
        "N s/rad",
        "lift per frequency change of one wing",
        smooth=True,
        label="dFx/d(omega)",
        shown=("µN s/rad", 1e6),
    ),
    Column(
        "dMz_domega",
        "N m s/rad",
        "yawing moment per frequency change of the right wing",
        smooth=True,
        label="dMz/d(omega)",
        shown=("nN m s/rad", 1e9),
    ),
    Column(
        "dMx_ddelta",
        "N m s/rad",
        "rolling moment per split cycle of the right wing",
        smooth=True,
        label="dMx/d(delta)",
        shown=("nN m s/rad", 1e9),
    ),
)
_RANK_COLUMNS = (
    *_HOVER_COLUMNS,
    Column("rank_{scheme}", "count", "rank of the scheme's scaled control matrix", label="rank, {scheme}"),
    Column(
        "condition_number_scaled_{scheme}",
        "1",
        "condition number of the scheme's matrix, inputs over their ranges, outputs over their scales",
        label="scaled condition number, {scheme}",
    ),
    Column(
        "sv_{scheme}_{i}",
        "1",
        "i-th singular value (largest first) of the scheme's scaled matrix",
        label="scaled singular value {i}, {scheme}",
    ),
    Column(
        "attainable_{force}_N",
        "N",
        "force increment the bias scheme reaches along the axis (pseudoinverse)",
        label="attainable {force}",
        shown=("mN", 1e3),
    ),
    Column(
        "attainable_{moment}_Nm",
        "N m",
        "moment increment the bias scheme reaches about the axis (pseudoinverse)",
        label="attainable {moment}",
        shown=("µN m", 1e6),
    ),
    Column("saturates_{axis}", "text", "the input that saturates first along the axis"),
)
_POWER_COLUMNS = (
    Column(
        "hover_power_W",
        "W",
        "hover power of both wings: profile plus induced",
        smooth=True,
        label="hover power",
        shown=("mW", 1e3),
    ),
    Column(
        "profile_power_W",
        "W",
        "profile power of both wings at hover (their drag)",
        smooth=True,
        label="profile power",
        shown=("mW", 1e3),
    ),
    Column(
        "induced_power_W",
        "W",
        "induced power at hover (momentum theory times aero.induced_power_factor)",
        smooth=True,
        label="induced power",
        shown=("mW", 1e3),
    ),
    Column(
        "power_loading_N_per_W",
        "N/W",
        "weight / hover power",
        smooth=True,
        label="power loading",
        shown=("N/W", 1.0),
    ),
    Column(
        "specific_power_W_per_kg",
        "W/kg",
        "hover power / mass",
        smooth=True,
        label="specific power",
        shown=("W/kg", 1.0),
    ),
    Column(
        "reynolds_number",
        "1",
        "mean-chord Reynolds number at the centre of pressure's mean speed",
        smooth=True,
        label="Reynolds number",
    ),
)
_FLY_COLUMNS = (
    Column("fly_status", "text", "the flight's status: ok, degraded, diverged"),
    Column("fly_reason", "text", "why the flight stopped early"),
    Column("fly_simulated_time_s", "s", "time flown", label="time flown", shown=("s", 1.0)),
    Column(
        "fly_rms_position_error_m",
        "m",
        "rms position error of the flight",
        label="rms position error",
        shown=_MM,
    ),
    Column(
        "fly_max_position_error_m",
        "m",
        "largest position error of the flight",
        label="max position error",
        shown=_MM,
    ),
    Column(
        "fly_final_position_error_m",
        "m",
        "distance from the last waypoint at the end",
        label="final position error",
        shown=_MM,
    ),
    Column(
        "fly_trim_frequency_hz",
        "Hz",
        "the controller's trim frequency",
        label="trim frequency",
        shown=("Hz", 1.0),
    ),
    Column(
        "fly_max_abs_bias_deg", "deg", "largest |bias| commanded", label="max abs bias", shown=("deg", 1.0)
    ),
    Column(
        "fly_max_attitude_error_deg",
        "deg",
        "largest attitude error of the cycle means",
        label="max attitude error",
        shown=("deg", 1.0),
    ),
    Column(
        "fly_mean_frequency_hz",
        "Hz",
        "mean commanded frequency over the first second",
        label="mean frequency",
        shown=("Hz", 1.0),
    ),
    Column(
        "fly_limit_cycle_ratio",
        "1",
        "mean |omega_i - omega_(i-1)| / mean omega, second half",
        label="limit-cycle ratio",
    ),
    Column(
        "fly_saturated_fraction",
        "1",
        "share of the wingbeats with an input at a limit",
        label="wingbeats at a limit",
        shown=("%", 100.0),
    ),
    Column(
        "fly_closed_loop_spectral_radius",
        "1",
        "spectral radius of the loop as flown",
        label="closed-loop spectral radius",
    ),
    Column(
        "fly_max_phase_difference_rad",
        "rad",
        "largest |cycle-mean wing phase difference| (wrapped to pi; beyond pi/2 out of phase)",
    ),
    Column(
        "fly_max_rocking_deg",
        "deg",
        "largest within-wingbeat attitude rocking, peak to peak",
        label="max rocking",
        shown=("deg", 1.0),
    ),
    Column("fly_warnings", "text", "why the flight is degraded ('; ' between causes)"),
    Column("fly_designed_spectral_radius", "1", "spectral radius of the loop as designed", sometimes=True),
)


METRICS: dict[str, Metric] = {
    m.name: m
    for m in (
        Metric(
            "derivatives",
            "hover frequency, planform, control derivatives and the condition number of B_A1 (SI)",
            _derivatives,
            columns=_DERIVATIVES_COLUMNS,
            key_columns=("hover_frequency_hz", "dMy_deta_persistent", "dFx_domega", "dMx_ddelta"),
        ),
        Metric(
            "rank",
            "ranks, scaled singular values and condition numbers of each actuation scheme; attainable wrench",
            _rank,
            columns=_RANK_COLUMNS,
            key_columns=(
                "rank_bias",
                "condition_number_scaled_bias",
                "sv_bias_6",
                "condition_number_scaled_sccpfm",
                "attainable_My_Nm",
                "attainable_Fy_N",
            ),
        ),
        Metric(
            "power",
            "hover power of both wings (profile plus induced), power loading, specific power, "
            "Reynolds number",
            _power,
            columns=_POWER_COLUMNS,
            key_columns=("hover_power_W", "power_loading_N_per_W", "reynolds_number"),
        ),
        Metric(
            "fly",
            "a mission flown with every design (truth model): status and tracking errors",
            _fly,
            columns=_FLY_COLUMNS,
            per_design=True,
            key_columns=(
                "fly_max_position_error_m",
                "fly_final_position_error_m",
                "fly_max_attitude_error_deg",
                "fly_limit_cycle_ratio",
                "fly_saturated_fraction",
            ),
        ),
    )
}

#: The columns every flown design writes, in results.csv's order.
FLY_COLUMNS = METRICS["fly"].fixed_columns


def metric_columns() -> tuple[Column, ...]:
    """Every metric column of the registry, each name once (the first metric declaring it), in
    the registry's order: what the column registry and the figures read."""
    seen: dict[str, Column] = {}
    for m in METRICS.values():
        for c in m.columns:
            seen.setdefault(c.name, c)
    return tuple(seen.values())


def smooth_columns() -> frozenset[str]:
    """The metric columns declared smooth (:attr:`Column.smooth`): those the optimiser's
    ``auto`` method may treat as smooth closed forms."""
    return frozenset(c.name for c in metric_columns() if c.smooth)
