"""Optimisation outputs: optimum.yaml (a vehicle file), history.csv, summary.json,
pareto.csv, and figures (convergence, objective landscape, Pareto front).

Figures draw result objects only; every number shown was computed by :mod:`flapcli.study.optimize`.
Axes use the units a designer thinks in (mm, mg, deg, Hz, mW), see :func:`metric_display`.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .columns import metric_column
from .io import atomic_savefig, atomic_write_csv, atomic_write_json, atomic_write_text

# --------------------------------------------------------------------------- display units
#: Dotted-path kinds (as flapcli.study.parameters.PARAMETER_KINDS) -> (unit, factor from SI).
KIND_DISPLAY = {
    "length": ("mm", 1e3),
    "mass": ("mg", 1e6),
    "angle": ("deg", 180.0 / math.pi),
    "density": ("kg/m³", 1.0),
    "acceleration": ("m/s²", 1.0),
    "dimensionless": ("", 1.0),
    "number": ("", 1.0),
    "frequency": ("Hz", 1.0 / (2 * math.pi)),
    "viscosity": ("µPa s", 1e6),
    "force": ("mN", 1e3),
    "moment": ("µN m", 1e6),
}
#: Dotted parameter path -> its name on a figure's axis, with its symbol (mathtext): the one
#: place a path gets a physical name (``wing.chord`` -> ``wing chord c``); a path not listed
#: is named by its words (``body.width`` -> ``body width``).
PARAMETER_NAMES = {
    "mass": "mass $m$",
    "wing.chord": "wing chord $c$",
    "wing.taper_start": "taper start $b$",
    "wing.length": "wing length $R$",
    "wing.alpha": r"hinge angle $\alpha$",
    "wing_left.chord": "left wing chord $c_L$",
    "wing_left.taper_start": "left taper start $b_L$",
    "wing_left.length": "left wing length $R_L$",
    "wing_left.alpha": r"left hinge angle $\alpha_L$",
    "wing_root.x": "wing root $x_r$",
    "wing_root.y": "wing root $y_r$",
    "wing_root.z": "wing root $z_r$",
    "wing_root_left.x": "left wing root $x_{r,L}$",
    "wing_root_left.y": "left wing root $y_{r,L}$",
    "wing_root_left.z": "left wing root $z_{r,L}$",
    "cg.x": "centre of mass $x_{cg}$",
    "cg.y": "centre of mass $y_{cg}$",
    "cg.z": "centre of mass $z_{cg}$",
    "air_density": r"air density $\rho$",
    "air_viscosity": r"air viscosity $\mu$",
    "gravity": "gravity $g$",
    "limits.eta_max": r"bias limit $\eta_{max}$",
    "limits.delta_max_fraction": r"split-cycle limit $\delta_{max}/\omega$",
}


def parameter_name(path: str) -> str:
    """The display name of a dotted parameter path (:data:`PARAMETER_NAMES`)."""
    return PARAMETER_NAMES.get(path) or path.replace(".", " ").replace("_", " ")


def variable_display(path: str) -> tuple[str, str, float]:
    """(label, unit, factor from SI) of a dotted path: its physical name and symbol
    (:func:`parameter_name`), a designer's unit."""
    from ..study.parameters import PARAMETER_KINDS

    unit, factor = KIND_DISPLAY.get(PARAMETER_KINDS.get(path, ""), ("", 1.0))
    return parameter_name(path), unit, factor


def metric_display(name: str) -> tuple[str, str, float]:
    """(label, unit, factor from SI) of a metric column, as its metric declares it
    (:class:`flapcli.study.metrics.Column`: ``label`` with the pattern's placeholders filled,
    ``shown``); a name no metric declares is shown bare, in SI."""
    found = metric_column(name)
    if found is None:
        return name, "", 1.0
    column, groups = found
    unit, factor = column.shown
    return (column.label.format(**groups) if column.label else name), unit, factor


def axis_label(label: str, unit: str) -> str:
    return f"{label} [{unit}]" if unit else label


# --------------------------------------------------------------------------- vehicle file
def vehicle_yaml(vehicle, description: str | None = None, header: str | None = None) -> str:
    """A complete vehicle file (the project's YAML format, units written out) for
    :func:`flapcli.config.load_vehicle`: every field of the vehicle spec, 12 significant digits."""
    from dataclasses import replace

    from ..config.reader import spec_to_yaml

    if description is not None:
        vehicle = replace(vehicle, description=description)
    return spec_to_yaml(vehicle, header=header)


def _problem_text(problem) -> str:
    o = problem.objective
    parts = [f"{o.sense} {o.metric}"]
    cons = []
    for c in problem.constraints:
        if c.min is not None:
            cons.append(f"{c.metric} >= {c.min:g}")
        if c.max is not None:
            cons.append(f"{c.metric} <= {c.max:g}")
    if cons:
        parts.append("subject to " + ", ".join(cons))
    return " ".join(parts)


def optimum_yaml(result) -> str:
    """optimum.yaml of a result: the base vehicle with the reported design applied."""
    from dataclasses import replace

    if result.vehicle is None:
        raise ValueError(
            "the result has no vehicle (no base vehicle, or variables that are not vehicle paths)"
        )
    p = result.problem
    header = [
        f"Optimum of '{p.name}' ({result.method}, status {result.status}): {_problem_text(p)}.",
        "Design: " + ", ".join(f"{k} = {_fmt_si(k, v)}" for k, v in result.x.items()) + ".",
        f"{p.objective.metric} = {result.objective_value:.6g}; {result.evaluations} evaluations.",
    ]
    if result.status == "infeasible":
        viol = [c.metric for c in result.constraints if c.violation > 0]
        header.append("INFEASIBLE: this is the least-violating design; it violates " + ", ".join(viol) + ".")
    v = replace(result.vehicle, name=f"{p.name}-optimum")
    return vehicle_yaml(
        v, description=f"{p.name}: {_problem_text(p)} ({result.status})", header="\n".join(header)
    )


def _fmt_si(path: str, value: float, digits: int = 6) -> str:
    label, unit, factor = variable_display(path)
    return f"{value * factor:.{digits}g} {unit}".strip()


# --------------------------------------------------------------------------- tables
def pareto_table(result):
    """pareto.csv as a DataFrame (None without a front)."""
    if result.pareto is None:
        return None
    return result.pareto.to_pandas()


def _fmt_metric(name: str, value, digits: int = 6) -> str:
    if value is None or not math.isfinite(float(value)):
        return "-"
    label, unit, factor = metric_display(name)
    return f"{float(value) * factor:.{digits}g} {unit}".strip()


def display_rows(result) -> list[tuple[str, str, str, str, str]]:
    """The optimum in a designer's units, one row per objective, variable and constraint:
    (kind, name, value, bounds, note), for the terminal summary of ``flapcli optimize``."""
    p = result.problem
    o = p.objective
    rows = [("objective", o.metric, _fmt_metric(o.metric, result.objective_value), "", o.sense)]
    for v in p.variables:
        x = result.x.get(v.path)
        _label, unit, factor = variable_display(v.path)
        bounds = f"[{v.low * factor:.6g}, {v.high * factor:.6g}] {unit}".strip()
        side = result.active_bounds.get(v.path)
        value = _fmt_si(v.path, x) if x is not None else "-"
        rows.append(("variable", v.path, value, bounds, f"at its {side} bound" if side else ""))
    for c in result.constraints:
        lo = f">= {_fmt_metric(c.metric, c.min)}" if c.min is not None else ""
        hi = f"<= {_fmt_metric(c.metric, c.max)}" if c.max is not None else ""
        note = "active" if c.active else ("VIOLATED" if c.violation > 0 else "inactive")
        rows.append(
            (
                "constraint",
                c.metric,
                _fmt_metric(c.metric, c.value),
                ", ".join(x for x in (lo, hi) if x),
                note,
            )
        )
    return rows


#: The phases whose starts lead to the reported design (a front's main design is objective
#: 1's anchor).
_MAIN_PHASES = ("start", "anchor 1")


def start_lines(result) -> list[str]:
    """Each start's outcome toward the reported design, one line each (under 80 columns):
    converged or not, feasible or not, its objective and which distinct optimum it reached;
    then a line saying whether the starts found distinct local optima (objectives apart by
    more than :data:`flapcli.study.optimize.OBJECTIVE_TIE_TOL` of the objective's scale)."""
    from ..study.optimize import OBJECTIVE_TIE_TOL

    metric = result.problem.objective.metric
    starts = [o for o in result.starts if o.get("phase") in _MAIN_PHASES]
    lines = []
    for o in starts:
        conv = "converged" if o.get("success") else "not converged"
        feas = "feasible" if o.get("feasible") else "infeasible"
        opt = f", optimum {o['optimum']}" if "optimum" in o else ""
        lines.append(f"  {o['start']}: {conv}, {feas}, {_fmt_metric(metric, o.get('objective'))}{opt}")
    n = max((o.get("optimum", 0) for o in starts), default=0)
    if n > 1:
        tol = f"{OBJECTIVE_TIE_TOL:g}"
        lines.append(f"  {n} distinct local optima (objectives apart by > {tol} of the scale)")
    elif n == 1 and len(starts) > 1:
        lines.append("  every feasible start reached the same optimum")
    return lines


def no_effect_warnings(result) -> list[str]:
    """One line per variable without effect on the objective and the active constraints."""
    return [f"{path} has no effect; its value is arbitrary" for path in result.no_effect]


def pareto_rows(result) -> list[list[str]]:
    """The front in a designer's units: header, then one row per level (point, status, both
    objectives, the variables, dominated)."""
    o1, o2 = result.pareto.objectives
    paths = [v.path for v in result.problem.variables]
    out = [["point", "status", o1.metric, o2.metric, *paths, "dominated"]]
    for pt in result.pareto.points:
        out.append(
            [
                str(pt["point"]),
                pt["status"],
                _fmt_metric(o1.metric, pt.get(o1.metric), 5),
                _fmt_metric(o2.metric, pt.get(o2.metric), 5),
                *(_fmt_si(k, pt[k], 5) if k in pt else "-" for k in paths),
                "yes" if pt.get("dominated") else "",
            ]
        )
    return out


def write_optimize_report(
    folder: Path, result, figures: bool = True, formats: tuple[str, ...] = ("png",)
) -> list[str]:
    """Write a result's files into ``folder`` (atomically, one by one); returns their names.

    ``optimum.yaml`` (when the result has a vehicle), ``history.csv`` (every evaluation),
    ``convergence.csv``, ``summary.json`` (:meth:`OptimizeResult.to_dict` with ``full``),
    ``pareto.csv`` (with a front) and the figures ``convergence.png``, ``landscape.png``,
    ``pareto.png``.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    names = []
    if result.vehicle is not None:
        atomic_write_text(folder / "optimum.yaml", optimum_yaml(result))
        names.append("optimum.yaml")
    atomic_write_csv(folder / "history.csv", result.history_to_pandas())
    atomic_write_csv(folder / "convergence.csv", result.convergence_to_pandas())
    atomic_write_json(folder / "summary.json", result.to_dict(full=True))
    names += ["history.csv", "convergence.csv", "summary.json"]
    if result.pareto is not None:
        atomic_write_csv(folder / "pareto.csv", pareto_table(result))
        names.append("pareto.csv")
    if figures:
        from .figures import close

        for name, fig in optimize_figures(result):
            names += atomic_savefig(folder / f"{name}.png", fig, formats)
            close(fig)
    return names


# --------------------------------------------------------------------------- figures
def optimize_figures(result):
    """Yield (name, figure) for every figure the result supports."""
    if result.convergence:
        yield "convergence", convergence_figure(result)
    if result.landscape is not None:
        yield "landscape", landscape_figure(result)
    if result.pareto is not None and any(
        p["status"] in ("optimal", "not_converged") for p in result.pareto.points
    ):
        yield "pareto", pareto_figure(result)


def convergence_figure(result):
    """Objective, its relative gap to the reported design and the largest constraint violation
    against iteration, one line per start (or per generation of the global method)."""
    from matplotlib.ticker import MaxNLocator

    from .figures import plt, user_text

    df = result.convergence_to_pandas()
    p = result.problem
    front = result.pareto is not None
    if front:  # the other phases optimise other objectives or levels: pareto.png shows them
        df = df[df["phase"] == "anchor 1"]
    label, unit, factor = metric_display(p.objective.metric)
    has_cons = bool(p.constraints)
    n = 3 if has_cons else 2
    fig, axs = plt.subplots(n, 1, figsize=(7.5, 2.5 * n + 0.6), sharex=True)
    groups = list(df.groupby(["phase", "start"], sort=False))
    legend = len(groups) <= 12
    ref = result.objective_value
    floor = 1e-16
    for (phase, start), g in groups:
        name = str(start) if phase in ("start", "anchor 1") else f"{phase}: {start}"
        obj = g["objective"].to_numpy(float)
        axs[0].plot(g["iteration"], obj * factor, "o-", ms=3, lw=1, label=name)
        if math.isfinite(ref):
            gap = np.abs(obj - ref) / max(abs(ref), 1e-300)
            axs[1].semilogy(g["iteration"], np.clip(gap, floor, None), "o-", ms=3, lw=1)
        if has_cons:
            v = np.clip(g["max_violation"].to_numpy(float), floor, None)
            axs[2].semilogy(g["iteration"], v, "o-", ms=3, lw=1)
    if math.isfinite(ref):
        axs[0].axhline(ref * factor, color="k", ls=":", lw=1, label="reported design")
    axs[0].set_ylabel(axis_label(label, unit))
    axs[1].set_ylabel("relative gap to the\nreported design")
    if legend:
        axs[0].legend(fontsize=7, ncol=2)
    if has_cons:
        from ..study.optimize import FEASIBILITY_TOL

        axs[2].axhline(FEASIBILITY_TOL, color="k", ls="--", lw=1, label="feasibility tolerance")
        axs[2].set_ylabel("largest constraint violation\n(relative to its bound)")
        axs[2].legend(fontsize=7)
    for ax in axs:
        ax.grid(alpha=0.3, which="major")
    axs[-1].xaxis.set_major_locator(MaxNLocator(integer=True))
    axs[-1].set_xlabel("iteration (gradient starts) / generation (global method); zeros drawn at 1e-16")
    what = "the front's first anchor, " if front else ""
    axs[0].set_title(
        f"Convergence of '{user_text(p.name)}': {p.objective.sense} {label}\n({what}{result.method}, "
        f"{result.evaluations} evaluations{' in all' if front else ''}, status {result.status})",
        fontsize=10,
    )
    fig.tight_layout()
    return fig


def _constraint_levels(c):
    return [(lvl, kind) for lvl, kind in ((c.min, "min"), (c.max, "max")) if lvl is not None]


def landscape_figure(result):
    """The objective over the two most influential variables (the others at the optimum),
    with each constraint's boundary, the infeasible region shaded and the design marked."""
    from .figures import plt, user_text

    L = result.landscape
    p = result.problem
    olabel, ounit, ofac = metric_display(p.objective.metric)
    xl, xu, xf = variable_display(L.x_path)
    others = [v.path for v in p.variables if v.path not in (L.x_path, L.y_path)]
    fixed = ", ".join(f"{k} = {_fmt_si(k, result.x[k])}" for k in others)
    marker = "*" if result.feasible else "X"
    design_label = ("optimum" if result.feasible else "least-violating design") + (
        f": {result.objective_value * ofac:.4g} {ounit}".rstrip()
    )
    if L.y_path is None:
        fig, ax = plt.subplots(figsize=(7, 4.2))
        ax.plot(L.x * xf, L.objective * ofac, "-", color="C0")
        bad = ~L.feasible
        if bad.any():
            ax.fill_between(
                L.x * xf,
                0,
                1,
                where=bad,
                transform=ax.get_xaxis_transform(),
                color="0.6",
                alpha=0.35,
                label="infeasible",
            )
        ax.plot(
            result.x[L.x_path] * xf,
            result.objective_value * ofac,
            marker,
            ms=14,
            color="C3",
            label=design_label,
            clip_on=False,
            zorder=5,
        )
        ax.set_xlabel(axis_label(xl, xu))
        ax.set_ylabel(axis_label(olabel, ounit))
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
    else:
        yl, yu, yf = variable_display(L.y_path)
        X, Y = np.meshgrid(L.x * xf, L.y * yf)
        from matplotlib.ticker import MaxNLocator

        fig, ax = plt.subplots(figsize=(7.5, 6.4))
        Z = np.ma.masked_invalid(L.objective * ofac)
        # levels at round values (steps of 1, 2 or 5 x a power of ten), labelled every other one
        levels = MaxNLocator(nbins=20).tick_values(float(Z.min()), float(Z.max())) if Z.count() else 24
        cs = ax.contourf(X, Y, Z, levels=levels, cmap="viridis")
        lines = ax.contour(X, Y, Z, levels=cs.levels[1::2], colors="w", linewidths=0.6, alpha=0.8)
        ax.clabel(lines, lines.levels[::2], fontsize=7, fmt="%g", inline_spacing=2)
        cb = fig.colorbar(cs, ax=ax, label=axis_label(olabel, ounit))
        cb.set_ticks(MaxNLocator(nbins=8).tick_values(float(cs.levels[0]), float(cs.levels[-1])))
        cb.ax.set_ylim(cs.levels[0], cs.levels[-1])
        # a margin round the variables' bounds, so that an optimum on a bound is drawn whole
        for lim, v, f in ((ax.set_xlim, L.x, xf), (ax.set_ylim, L.y, yf)):
            a, b = float(np.min(v)) * f, float(np.max(v)) * f
            lim(a - 0.04 * (b - a), b + 0.04 * (b - a))
        ax.set_facecolor("0.92")
        ax.add_patch(
            plt.Rectangle((X.min(), Y.min()), X.max() - X.min(), Y.max() - Y.min(), fill=False,
                          ec="0.3", lw=0.8, ls="--", zorder=3, gid="bounds")
        )  # fmt: skip
        handles = []
        shaded = False
        for i, c in enumerate(p.constraints):
            cl, cu, cf = metric_display(c.metric)
            vals = L.constraints.get(c.metric)
            if vals is None or not np.isfinite(vals).any():
                continue
            for lvl, kind in _constraint_levels(c):
                # the violated side, hatched, from the continuous field (smooth boundary)
                viol = (lvl - vals) if kind == "min" else (vals - lvl)
                if np.nanmax(viol) > 0:
                    ax.contourf(X, Y, viol, levels=[0, np.inf], colors=["k"], alpha=0.12)
                    ax.contourf(X, Y, viol, levels=[0, np.inf], colors="none", hatches=["//"])
                    shaded = True
                ax.contour(X, Y, vals, levels=[lvl], colors=[f"C{(i + 1) % 10}"], linewidths=2.2)
                h = plt.Line2D([], [], color=f"C{(i + 1) % 10}", lw=2.2)
                text = f"{cl} = {lvl * cf:g} {cu} ({kind})".replace("  ", " ")
                if not np.nanmin(vals) <= lvl <= np.nanmax(vals):
                    text += ": not reached in this window"
                handles.append((h, text))
        (hopt,) = ax.plot(
            result.x[L.x_path] * xf,
            result.x[L.y_path] * yf,
            marker,
            ms=16,
            color="C3",
            mec="w",
            mew=1.2,
            zorder=5,
        )
        handles.append((hopt, design_label))
        handles.append((plt.Rectangle((0, 0), 1, 1, fill=False, ec="0.3", ls="--"), "variable bounds"))
        if shaded:
            handles.append(
                (plt.Rectangle((0, 0), 1, 1, fc="0.85", ec="k", hatch="//"), "violates a constraint")
            )
        if np.isnan(L.objective).any():
            handles.append((plt.Rectangle((0, 0), 1, 1, fc="w", ec="0.5"), "rejected design (blank)"))
        # under the axes: over them it covered the hatched side
        ax.legend([h for h, _ in handles], [t for _, t in handles], fontsize=8, loc="upper center",
                  bbox_to_anchor=(0.5, -0.11), ncol=2, frameon=False)  # fmt: skip
        ax.set_xlabel(axis_label(xl, xu))
        ax.set_ylabel(axis_label(yl, yu))
    title = f"'{user_text(p.name)}': {olabel} over the two most influential variables"
    if L.y_path is None:
        title = f"'{user_text(p.name)}': {olabel} along {xl}"
    if fixed:
        title += f"\n(others fixed at the optimum: {fixed})"
    ax.set_title(title, fontsize=10)
    fig.tight_layout()
    return fig


def pareto_figure(result):
    """The trade-off front: objective 1 against objective 2, dominated points hollow."""
    from .figures import plt, user_text

    o1, o2 = result.pareto.objectives
    df = result.pareto.to_pandas()
    ok = df[df["status"].isin(["optimal", "not_converged"])]
    l1, u1, f1 = metric_display(o1.metric)
    l2, u2, f2 = metric_display(o2.metric)
    fig, ax = plt.subplots(figsize=(7, 4.8))
    s = ok.sort_values(o2.metric)
    ax.plot(s[o2.metric] * f2, s[o1.metric] * f1, "-", color="0.6", lw=1, zorder=1)
    nd = ok[~ok["dominated"].astype(bool)]
    dm = ok[ok["dominated"].astype(bool)]
    ax.plot(
        nd[o2.metric] * f2, nd[o1.metric] * f1, "o", color="C0", ms=7, label="Pareto-optimal design", zorder=2
    )
    if len(dm):
        ax.plot(dm[o2.metric] * f2, dm[o1.metric] * f1, "o", mfc="none", color="C1", ms=7, label="dominated")
    paths = [v.path for v in result.problem.variables]
    if len(paths) <= 3:
        for _, r in nd.iterrows():
            txt = "\n".join(_fmt_si(k, r[k], 3) for k in paths)
            ax.annotate(
                txt,
                (r[o2.metric] * f2, r[o1.metric] * f1),
                textcoords="offset points",
                xytext=(6, -4),
                fontsize=6.5,
                va="top",
                color="0.25",
            )
        ax.plot([], [], " ", label="labels: " + ", ".join(parameter_name(p) for p in paths))
    bad = df[~df["status"].isin(["optimal", "not_converged"])]
    if len(bad):
        ax.plot([], [], " ", label=f"{len(bad)} level(s) without a feasible design")
    ax.set_xlabel(axis_label(f"{l2} ({o2.sense})", u2))
    ax.set_ylabel(axis_label(f"{l1} ({o1.sense})", u1))
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(
        f"'{user_text(result.problem.name)}': trade-off of {l1} against {l2}\n"
        f"(epsilon-constraint method, {len(df)} levels)",
        fontsize=10,
    )
    fig.tight_layout()
    return fig
