"""Design studies: designs (grid, LHS, random), batched evaluation, executors, resume.

Each design is a set of values (SI) for dotted paths into the vehicle (``wing.length``,
``mass``, ``wing_root.x``, ...). Its ``design_id`` is a stable hash of those values, so a
resumed or re-run sweep recognises the designs it has done. Evaluation of the closed-form
metrics is vectorised over a batch of designs; executors run batches in local processes or
on a Dask cluster, and every finished batch is handed back at once, so nothing finished is
lost when a sweep is interrupted.
"""

from __future__ import annotations

import csv
import hashlib
import io
import itertools
import json
import math
import traceback
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from .aero.quasi_steady import WRENCH_NAMES, QuasiSteadyConstants
from .analysis import output_scales
from .averaging import hover_matrices_batch
from .geometry import planform
from .vehicle import Vehicle, vehicle_problems

#: Sweepable dotted paths and the kind of quantity each takes.
PARAMETER_KINDS = {
    "mass": "mass",
    "wing.chord": "length",
    "wing.taper_start": "length",
    "wing.length": "length",
    "wing.alpha": "angle",
    "wing_root.x": "length",
    "wing_root.y": "length",
    "wing_root.z": "length",
    "body.height": "length",
    "body.width": "length",
    "body.depth": "length",
    "air_density": "density",
    "gravity": "acceleration",
    "limits.eta_max": "angle",
    "limits.delta_max_fraction": "dimensionless",
    "limits.omega_range_fraction": "dimensionless",
}
METRICS = ("derivatives", "rank", "fly")
SCHEME_NAMES = ("sccpfm", "bobweight", "bias")


@dataclass(frozen=True)
class ParameterSpec:
    """One swept parameter (SI): explicit ``values``, or a linear ``start/stop/num``, or
    bounds ``low/high`` (uniform) or ``mean/std`` (normal) for lhs and random designs."""

    path: str
    values: tuple | None = None
    low: float | None = None
    high: float | None = None
    distribution: str = "uniform"
    mean: float | None = None
    std: float | None = None

    def grid(self) -> tuple:
        if self.values is not None:
            return self.values
        raise ValueError(f"{self.path}: a grid design needs values or start/stop/num")

    def from_unit(self, u: np.ndarray) -> np.ndarray:
        """Map uniform samples on (0, 1) to this parameter (SI)."""
        if self.distribution == "normal":
            from scipy.stats import norm

            return self.mean + self.std * norm.ppf(np.clip(u, 1e-12, 1 - 1e-12))
        if self.low is not None:
            return self.low + (self.high - self.low) * u
        vals = np.asarray(self.grid(), float)
        return vals[np.minimum((u * len(vals)).astype(int), len(vals) - 1)]


@dataclass(frozen=True)
class SweepSpec:
    """A design study: base vehicle, parameters, design type, metrics (SI)."""

    name: str
    base: Vehicle
    parameters: tuple[ParameterSpec, ...]
    design: str = "grid"
    samples: int = 100
    seed: int = 1
    metrics: tuple[str, ...] = ("derivatives", "rank")
    mission: object | None = None  # a flapcli.config.Mission when metrics has "fly"
    batch_size: int = 0  # 0: automatic

    @property
    def paths(self) -> tuple[str, ...]:
        return tuple(p.path for p in self.parameters)


def design_id(params: dict) -> str:
    """Stable 12-hex hash of a design's parameter values (paths sorted, floats as repr)."""
    key = json.dumps({k: repr(float(v)) for k, v in sorted(params.items())}, sort_keys=True)
    return hashlib.sha1(key.encode()).hexdigest()[:12]


def generate_designs(spec: SweepSpec) -> list[dict]:
    """The designs of a sweep, in a fixed order (the same seed gives the same designs)."""
    paths = spec.paths
    if spec.design == "grid":
        combos = itertools.product(*(p.grid() for p in spec.parameters))
        return [dict(zip(paths, map(float, c), strict=True)) for c in combos]
    n, d = spec.samples, len(spec.parameters)
    if spec.design == "lhs":
        from scipy.stats import qmc

        u = qmc.LatinHypercube(d=d, seed=np.random.default_rng(spec.seed)).random(n)
    elif spec.design == "random":
        u = np.random.default_rng(spec.seed).random((n, d))
    else:
        raise ValueError(f"unknown design {spec.design!r}")
    cols = [p.from_unit(u[:, j]) for j, p in enumerate(spec.parameters)]
    return [{paths[j]: float(cols[j][i]) for j in range(d)} for i in range(n)]


def apply_parameters(base: Vehicle, params: dict) -> Vehicle:
    """The base vehicle with dotted-path values replaced (SI)."""
    v = base
    for path, val in params.items():
        head, _, tail = path.partition(".")
        if not tail:
            v = replace(v, **{head: float(val)})
        elif head == "wing_root":
            root = list(v.wing_root)
            root["xyz".index(tail)] = float(val)
            v = replace(v, wing_root=tuple(root))
        else:
            v = replace(v, **{head: replace(getattr(v, head), **{tail: float(val)})})
    return v


# --------------------------------------------------------------------------- evaluation
def _closed_form_metrics(vehicles: list[Vehicle], metrics) -> list[dict]:
    """Derivative and rank metrics of many designs at once (closed forms, no quadrature)."""
    n = len(vehicles)
    ks = [QuasiSteadyConstants.from_vehicle(v) for v in vehicles]
    col = {f: np.array([getattr(k, f) for k in ks]) for f in ("kL", "kD", "ycp", "xcp", "alpha", "IA")}
    root = np.array([k.root for k in ks])
    mass_g = np.array([v.mass * v.gravity for v in vehicles])
    w0 = np.sqrt(mass_g / col["kL"])
    cols: dict[str, list] = {
        "omega0_rad_s": w0,
        "hover_frequency_hz": w0 / (2 * math.pi),
        "IA_m4": col["IA"],
        "kL": col["kL"],
        "kD": col["kD"],
        "xcp_m": col["xcp"],
        "ycp_m": col["ycp"],
        "area_m2": np.array([planform(v.wing).area for v in vehicles]),
    }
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
        "realizable",
    )
    if "derivatives" in metrics:
        sv = np.linalg.svd(B1, compute_uv=False)
        cols["condition_number"] = sv[:, 0] / sv[:, -1]
        cols["dMy_deta_persistent"] = B1[:, 4, 4] + B2[:, 4, 0]
        cols["dFx_domega"] = B1[:, 0, 2]
        cols["dMz_domega"] = B1[:, 5, 2]
        cols["dMx_ddelta"] = B1[:, 3, 0]
    if "rank" in metrics:
        # input ranges and output scales (as flapcli.analysis)
        lim = [v.limits for v in vehicles]
        dmax = np.array([li.delta_max_fraction for li in lim]) * w0
        bounds = [li.omega_bounds(w) for li, w in zip(lim, w0, strict=True)]
        wr = np.array([max(w - b[0], b[1] - w) for b, w in zip(bounds, w0, strict=True)])
        emax = np.array([li.eta_max for li in lim])
        zmax = np.array([v.scaling_bobweight_travel for v in vehicles])
        ys = np.stack([output_scales(v) for v in vehicles])
        bob = np.zeros((n, 6, 1))
        bob[:, 4, 0] = -mass_g
        schemes = {
            "sccpfm": (B1[:, :, :4], np.stack([dmax, dmax, wr, wr], -1)),
            "bobweight": (
                np.concatenate([B1[:, :, :4], bob], axis=2),
                np.stack([dmax, dmax, wr, wr, zmax], -1),
            ),
            "bias": (B1, np.stack([dmax, dmax, wr, wr, emax, emax], -1)),
        }
        for name, (B, rng) in schemes.items():
            Bs = B / ys[:, :, None] * rng[:, None, :]
            sv = np.linalg.svd(Bs, compute_uv=False)
            cols[f"rank_{name}"] = np.sum(sv > 1e-8 * sv[:, :1], axis=1)
            with np.errstate(divide="ignore"):
                cols[f"condition_number_scaled_{name}"] = np.where(
                    sv[:, -1] > 0, sv[:, 0] / np.where(sv[:, -1] > 0, sv[:, -1], 1), np.inf
                )
            for j in range(sv.shape[1]):
                cols[f"sv_{name}_{j + 1}"] = sv[:, j]
        # attainable wrench of the bias scheme along each axis (pseudoinverse allocation)
        Bp = np.linalg.pinv(B1)
        rng = schemes["bias"][1]
        names_in = ("delta_R", "delta_L", "d_omega_R", "d_omega_L", "eta_R", "eta_L")
        for a, axis in enumerate(WRENCH_NAMES):
            u = Bp[:, :, a]  # inputs per unit of this axis
            with np.errstate(divide="ignore"):
                ratio = np.where(np.abs(u) > 0, rng / np.where(np.abs(u) > 0, np.abs(u), 1), np.inf)
            j = np.argmin(ratio, axis=1)
            unit = "N" if axis.startswith("F") else "Nm"
            cols[f"attainable_{axis}_{unit}"] = ratio[np.arange(n), j]
            cols[f"saturates_{axis}"] = [names_in[k] for k in j]
    lists = {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in cols.items()}
    keys = list(lists)
    return [dict(zip(keys, vals, strict=True)) for vals in zip(*lists.values(), strict=True)]


def _fly_metrics(vehicle: Vehicle, mission) -> dict:
    from .control.health import assess
    from .missions import build_controller
    from .sim import simulate

    m = replace(mission, vehicle=vehicle)
    ctl = build_controller(m)
    res = simulate(m.vehicle, ctl, m.duration, m.initial, m.settings)
    summary = ctl.summary(res) if hasattr(ctl, "summary") else {}
    summary.update(assess(res, summary))
    out = {
        "fly_status": summary["status"],
        "fly_reason": res.reason,
        "fly_simulated_time_s": res.simulated_time,
    }
    for k, v in summary.items():
        if isinstance(v, (int, float)) and not isinstance(v, bool):
            out[f"fly_{k}"] = v
    out["fly_warnings"] = "; ".join(summary["warnings"])
    return out


def evaluate_batch(base: Vehicle, batch: list[tuple[int, dict]], metrics: tuple, mission=None) -> list[dict]:
    """Evaluate designs; every design becomes one row (``ok``, ``invalid`` or ``failed``)."""
    rows, valid, vehicles = [], [], []
    for index, params in batch:
        row = {"design_index": index, "design_id": design_id(params), **params, "status": "ok", "reason": ""}
        try:
            v = apply_parameters(base, params)
            probs = vehicle_problems(v)
        except Exception as exc:  # noqa: BLE001 - a broken design must not stop the sweep
            probs = [("", f"{type(exc).__name__}: {exc}")]
        if probs:
            row["status"] = "invalid"
            row["reason"] = "; ".join(f"{p}: {m}" if p else m for p, m in probs)
        else:
            valid.append(len(rows))
            vehicles.append(v)
        rows.append(row)
    fast = tuple(m for m in metrics if m in ("derivatives", "rank"))
    if fast and vehicles:
        try:
            vals = _closed_form_metrics(vehicles, fast)
        except Exception:  # noqa: BLE001 - isolate the failing designs one by one
            vals = []
            for v in vehicles:
                try:
                    vals.append(_closed_form_metrics([v], fast)[0])
                except Exception as exc:  # noqa: BLE001
                    vals.append({"__failed__": f"{type(exc).__name__}: {exc}"})
        for i, val in zip(valid, vals, strict=True):
            if "__failed__" in val:
                rows[i]["status"], rows[i]["reason"] = "failed", val["__failed__"]
            else:
                if not all(math.isfinite(x) for x in val.values() if type(x) is float):
                    rows[i]["status"], rows[i]["reason"] = "failed", "non-finite metric"
                rows[i].update(val)
    if "fly" in metrics and mission is not None:
        for i, v in zip(valid, vehicles, strict=True):
            if rows[i]["status"] != "ok":
                continue
            try:
                rows[i].update(_fly_metrics(v, mission))
            except Exception as exc:  # noqa: BLE001
                rows[i]["status"] = "failed"
                rows[i]["reason"] = f"{type(exc).__name__}: {exc}"
                rows[i]["traceback"] = traceback.format_exc(limit=3).replace("\n", " | ")
    return rows


def _fmt(v) -> str:
    t = type(v)
    if t is float:
        return repr(v) if math.isfinite(v) else ("inf" if v > 0 else "-inf" if v < 0 else "nan")
    if t is int or t is str:
        return str(v)
    if v is None:
        return ""
    if isinstance(v, (float, np.floating)):
        return _fmt(float(v))
    if isinstance(v, (np.integer,)):
        return str(int(v))
    return str(v)


def format_rows(rows: list[dict], columns: list[str]) -> str:
    """CSV lines of rows in a fixed column order (floats as repr: exact round trip)."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    for r in rows:
        w.writerow([_fmt(r.get(c)) for c in columns])
    return buf.getvalue()


# --------------------------------------------------------------------------- execution
def batches(designs: list[tuple[int, dict]], size: int) -> list[list[tuple[int, dict]]]:
    return [designs[i : i + size] for i in range(0, len(designs), size)]


def auto_batch_size(spec: SweepSpec, n_designs: int, workers: int) -> int:
    if spec.batch_size:
        return spec.batch_size
    if "fly" in spec.metrics:
        return 1
    # a few batches per worker keep them busy; large enough to amortise the task overhead
    return int(min(4096, max(64, math.ceil(n_designs / (4 * max(1, workers))))))


@dataclass
class SweepRun:
    """Bookkeeping of a running sweep (rows so far, counts)."""

    total: int
    done: int = 0
    rows: list = field(default_factory=list)


def evaluate_batch_csv(base, batch, metrics, mission, columns) -> tuple[int, str]:
    """:func:`evaluate_batch`, formatted as CSV lines where it runs (in the worker)."""
    rows = evaluate_batch(base, batch, metrics, mission)
    return len(rows), format_rows(rows, columns)


def run_sweep(
    spec: SweepSpec,
    pending: list[tuple[int, dict]],
    on_rows: Callable,
    workers: int = 1,
    dask_address: str | None = None,
    dask_client=None,
    progress: Callable[[int], None] | None = None,
    columns: list | None = None,
) -> None:
    """Evaluate ``pending`` designs, calling ``on_rows`` with each finished batch.

    ``on_rows`` receives the batch's CSV text when ``columns`` is given (formatted in the
    worker), else its list of row dicts. ``workers`` local processes (1: in this process), or a
    Dask scheduler at ``dask_address`` (or an existing ``dask_client``). The rows depend on
    neither.
    """
    size = auto_batch_size(spec, len(pending), workers)
    todo = batches(pending, size)
    if columns is not None:
        fn, args = evaluate_batch_csv, (spec.metrics, spec.mission, columns)
    else:
        fn, args = evaluate_batch, (spec.metrics, spec.mission)

    def handle(result):
        n = result[0] if columns is not None else len(result)
        on_rows(result[1] if columns is not None else result)
        if progress:
            progress(n)

    if dask_address or dask_client is not None:
        from dask.distributed import Client, as_completed

        client = dask_client or Client(dask_address)
        try:
            base = client.scatter(spec.base, broadcast=True)
            futs = [client.submit(fn, base, b, *args, pure=False) for b in todo]
            for fut in as_completed(futs):
                handle(fut.result())
        finally:
            if dask_client is None:
                client.close()
        return
    if workers <= 1:
        for b in todo:
            handle(fn(spec.base, b, *args))
        return
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor, as_completed

    ctx = mp.get_context("spawn" if "fly" in spec.metrics else "fork")
    with ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as ex:
        futs = [ex.submit(fn, spec.base, b, *args) for b in todo]
        try:
            for fut in as_completed(futs):
                handle(fut.result())
        except BaseException:
            for f in futs:
                f.cancel()
            raise


def summarize(df, metrics_cols: list[str]) -> list[dict]:
    """Best and worst design per numeric metric (among status ok) of a results table."""
    ok = df[df["status"] == "ok"]
    out = []
    for c in metrics_cols:
        col = ok[c].replace([np.inf, -np.inf], np.nan).dropna()
        if col.empty:
            continue
        i, j = col.idxmin(), col.idxmax()
        out.append(
            {
                "metric": c,
                "min": float(col[i]),
                "min_design": str(ok.at[i, "design_id"]),
                "max": float(col[j]),
                "max_design": str(ok.at[j, "design_id"]),
            }
        )
    return out
