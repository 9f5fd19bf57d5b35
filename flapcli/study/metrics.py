"""The registry of sweep metrics: one object per metric, with its columns and its evaluation.

A metric turns a batch of vehicles into columns of results.csv. Closed-form metrics are
vectorised over the batch (no quadrature per design); per-design metrics (a flight) run one
design at a time so that one failing design does not take the batch with it. Adding a metric is
one entry in :data:`METRICS`; ``flapcli sweep``, ``flapcli optimize`` and the documentation pick
it up from there.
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
    smooth : bool
        Whether its numeric columns are smooth closed forms of the parameters (a gradient
        optimiser may use them).
    per_design : bool
        Evaluated one design at a time (a flight), each in its own try.
    fixed_columns : tuple
        Columns known without evaluating (per-design metrics); others are probed on the base
        design.
    key_columns : tuple
        The columns a sweep draws by default (its ``plots:`` picks others).
    """

    name: str
    description: str
    evaluate: Callable[[BatchContext, Any], dict[str, Any]]
    smooth: bool = True
    per_design: bool = False
    fixed_columns: tuple = field(default=())
    key_columns: tuple = field(default=())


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
FLY_COLUMNS = (
    "fly_status",
    "fly_reason",
    "fly_simulated_time_s",
    "fly_rms_position_error_m",
    "fly_max_position_error_m",
    "fly_final_position_error_m",
    "fly_trim_frequency_hz",
    "fly_max_abs_bias_deg",
    "fly_max_attitude_error_deg",
    "fly_mean_frequency_hz",
    "fly_limit_cycle_ratio",
    "fly_saturated_fraction",
    "fly_closed_loop_spectral_radius",
    "fly_max_phase_difference_rad",
    "fly_max_rocking_deg",
    "fly_warnings",
)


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
        res = fly(mission, controller=ctl)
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


METRICS: dict[str, Metric] = {
    m.name: m
    for m in (
        Metric(
            "derivatives",
            "hover frequency, planform, control derivatives and the condition number of B_A1 (SI)",
            _derivatives,
            key_columns=("hover_frequency_hz", "dMy_deta_persistent", "dFx_domega", "dMx_ddelta"),
        ),
        Metric(
            "rank",
            "ranks, scaled singular values and condition numbers of each actuation scheme; attainable wrench",
            _rank,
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
            key_columns=("hover_power_W", "power_loading_N_per_W", "reynolds_number"),
        ),
        Metric(
            "fly",
            "a mission flown with every design (truth model): status and tracking errors",
            _fly,
            smooth=False,
            per_design=True,
            fixed_columns=FLY_COLUMNS,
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
