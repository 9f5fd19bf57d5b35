"""Figures of a flight, like the paper's Figs. 6-11: trajectory, position, attitude, controls,
and the loads within a wingbeat.

Every figure is drawn from :class:`flapcli.flightdata.FlightData` (computed by
:func:`flapcli.flightdata.flight_data`); nothing here computes physics. Each figure's title names
the mission and the flight's status; an open-loop flight gets the same five figures (without
commanded traces). Quantities that vary by less than a floor (round-off) are drawn as the flat
line they are, in a window of that floor, never with an offset notation over the axis.
"""

from __future__ import annotations

import numpy as np

from ..flightdata import ANGLE_NAMES, FlightData, flight_data
from .figures import lay_out, plt, user_text
from .fmt import si_scale, wrench_tex

#: Display floors: a panel whose data vary by less than this is drawn flat (round-off).
FLOORS = {
    "mm": 1e-3,
    "deg": 1e-3,
    "Hz": 1e-3,
    "rad/s": 1e-3,
    "rad": 1e-3,
    "mN": 1e-4,
    "µN m": 1e-4,
}
#: Smallest half-width (mm) of a trajectory view: a hover is a point, not a blob of round-off.
MIN_VIEW_HALF_MM = 1.0
C_FLOWN, C_CMD, C_RIGHT, C_LEFT, C_LIMIT, C_SAT = "C0", "k", "C0", "C1", "C3", "C3"


_TALL = {"height_ratios": [1, 1, 1, 1.2]}
#: The resolution the figures are made at and saved with (one renderer then measures their
#: layout and draws them: every text is laid out once, not once per resolution).
FIGURE_DPI = 120
#: Each figure's grid of panels (the arguments of ``plt.subplots``).
GRIDS = {
    "trajectory": ((1, 3), {"figsize": (13.5, 5.0)}),
    "position": ((4, 1), {"sharex": True, "figsize": (8.5, 9.0), "gridspec_kw": _TALL}),
    "attitude": ((4, 1), {"sharex": True, "figsize": (8.5, 9.5), "gridspec_kw": _TALL}),
    "controls": ((5, 1), {"sharex": True, "figsize": (8.5, 11.0)}),
    "wing_forces": ((3, 2), {"figsize": (13.0, 8.5), "gridspec_kw": {"width_ratios": [1.25, 1]}}),
}
for _args, _kwargs in GRIDS.values():
    _kwargs["dpi"] = FIGURE_DPI
#: Major ticks per axis made ahead by :func:`prepare` (the paper mission's panels draw 5 to 11).
PREPARED_TICKS = 10
_PREPARED: dict[str, list] = {}  # figure name -> empty (fig, axs) made ahead by prepare()
#: The labels in mathtext that do not depend on the flight, and their font sizes (None: the
#: default): :func:`prepare` parses them for the figure's renderer ahead of the flight's data
PHI_LABEL = r"stroke angle $\varphi$ [deg]"
MEAN_FX_LABEL, LIFT_LABEL = "cycle-mean $F_x$ [mN]", "$F_x$ (lift)"
MATHTEXT: dict[str, tuple[tuple[str, float | None], ...]] = {
    "attitude": tuple((name, 8) for name in ANGLE_NAMES),
    "wing_forces": (
        (PHI_LABEL, None),
        (MEAN_FX_LABEL, None),
        (LIFT_LABEL, 7),
        *((wrench_tex(n), 7) for n in ("Fx", "Fy", "Fz", "Mx", "My", "Mz")),
    ),
}


_WARM: list[bool] = []  # whether warm_up() ran in this process (or the one it was forked from)


def warm_up() -> None:
    """Load the fonts and the mathtext parser the figures' labels use (once per process; a
    process forked after it has them)."""
    if _WARM:
        return
    fig = plt.figure(figsize=(1, 1), dpi=FIGURE_DPI)  # (mathtext is parsed per resolution)
    fig.text(0.5, 0.5, r"$F_x$ $\varphi$", fontsize=7)
    fig.canvas.draw()
    plt.close(fig)
    _WARM.append(True)


def prepare(names: tuple[str, ...] | None = None) -> None:
    """Make the empty panels of the figures in ``names`` (default: all) ahead of their data,
    with their usual ticks, and load the fonts and the mathtext parser their labels use
    (:func:`warm_up`): what a figure child does while the flight it will draw is still flying.
    A figure drawn later takes its panels from here (the same calls, made earlier: the same
    file)."""
    from matplotlib.font_manager import FontProperties

    warm_up()
    for name in names or tuple(GRIDS):
        args, kwargs = GRIDS[name]
        fig, axs = plt.subplots(*args, **kwargs)
        for ax in fig.axes:  # the ticks a panel usually draws (made as drawing would make them)
            ax.xaxis.get_major_ticks(PREPARED_TICKS)
            ax.yaxis.get_major_ticks(PREPARED_TICKS)
        renderer = fig.canvas.get_renderer()  # the one that lays the figure out and saves it
        for text, size in MATHTEXT.get(name, ()):  # (each renderer parses its own mathtext)
            renderer.get_text_width_height_descent(text, FontProperties(size=size), ismath=True)
        _PREPARED.setdefault(name, []).append((fig, axs))


def _subplots(name: str):
    """The figure ``name``'s empty panels: made ahead by :func:`prepare`, or now."""
    ready = _PREPARED.get(name)
    if ready:
        return ready.pop()
    args, kwargs = GRIDS[name]
    return plt.subplots(*args, **kwargs)


# --------------------------------------------------------------------------- axis helpers
def _extent(*arrays) -> tuple[float, float]:
    parts = [np.ravel(np.asarray(a, float)) for a in arrays if a is not None and np.size(a)]
    vals = np.concatenate(parts) if parts else np.zeros(0)
    vals = vals[np.isfinite(vals)]
    return (float(vals.min()), float(vals.max())) if vals.size else (0.0, 1.0)


def no_offset(ax) -> None:
    """Plain tick labels: no offset ('1e-7 + 120') or multiplier ('1e-5') text over an axis."""
    for axis in (ax.xaxis, ax.yaxis):
        fmt = axis.get_major_formatter()
        if hasattr(fmt, "set_useOffset"):
            fmt.set_useOffset(False)
            fmt.set_scientific(False)


def fit_y(ax, lo: float, hi: float, floor: float) -> bool:
    """y-limits about [lo, hi] with margins; when the data vary by less than ``floor`` (or
    1e-6 of their size) a window of that width about their middle, where they show as the flat
    line they are. Returns whether the data were flat."""
    mid = 0.5 * (lo + hi)
    width = max(floor, 1e-6 * abs(mid))
    flat = not hi - lo >= width
    if flat:
        ax.set_ylim(mid - width / 2, mid + width / 2)
    else:
        m = 0.06 * (hi - lo)
        ax.set_ylim(lo - m, hi + m)
    no_offset(ax)
    return flat


def limit_lines(
    ax, lo: float | None, hi: float | None, data: tuple[float, float], unit: str, what: str
) -> None:
    """The limits of an input as horizontal lines. They are kept in view when the data use at
    least a quarter of the room up to them, or come close to one (within a fifth of the range
    between them, or half of a symmetric limit); otherwise the view stays on the data and a note
    over the panel names the limits and how much of them the data use."""
    ymin, ymax = ax.get_ylim()
    vals = [v for v in (lo, hi) if v is not None]
    d_lo, d_hi = data
    full_lo, full_hi = min([d_lo, *vals]), max([d_hi, *vals])
    for v in vals:
        ax.axhline(v, color=C_LIMIT, ls="-.", lw=1.1, gid="limit")
    symmetric = lo is not None and hi is not None and np.isclose(lo, -hi)
    if symmetric:
        near = max(abs(d_lo), abs(d_hi)) >= 0.5 * hi
    else:
        near = any(abs(d - v) <= 0.2 * (full_hi - full_lo) for v in vals for d in (d_lo, d_hi))
    if near or (d_hi - d_lo) >= 0.25 * (full_hi - full_lo):
        m = 0.06 * (full_hi - full_lo)
        ax.set_ylim(min(ymin, full_lo - m), max(ymax, full_hi + m))
        ax.plot([], [], color=C_LIMIT, ls="-.", lw=1.1, label="limit")
        return
    ax.set_ylim(ymin, ymax)
    if symmetric:
        peak = max(abs(d_lo), abs(d_hi))
        text = (
            f"limits ±{hi:.3g} {unit} (off scale; largest |{what}| {peak:.3g} {unit}, "
            f"{100 * peak / hi:.2g} % of it)"
        )
    else:
        text = f"limits {lo:.4g} and {hi:.4g} {unit} (off scale)"
    ax.set_title(text, loc="right", fontsize=7, color=C_LIMIT, pad=3, gid="limit-note")


def _spans(mask: np.ndarray, edges: np.ndarray) -> list[tuple[float, float]]:
    """Runs of consecutive true cycles as (start, end) times."""
    out = []
    i, n = 0, len(mask)
    while i < n:
        if mask[i]:
            j = i
            while j + 1 < n and mask[j + 1]:
                j += 1
            out.append((float(edges[i]), float(edges[j + 1])))
            i = j + 1
        else:
            i += 1
    return out


def held_steps(ax, values: np.ndarray, edges: np.ndarray, **style):
    """Values held from ``edges[i]`` to ``edges[i + 1]`` as one step line (a Line2D drawn
    ``steps-post``, gid ``held``: much cheaper to lay out than a StepPatch of 2,000 steps)."""
    y = np.r_[values, values[-1:]]
    return ax.plot(edges, y, drawstyle="steps-post", gid="held", **style)


def _title(fig, d: FlightData, what: str) -> None:
    text = f"{user_text(d.title, 120)}: {what}"
    if d.warnings:  # the cause of a degraded status, each in its first words
        text += "\n" + user_text("warnings: " + "; ".join(str(w).split(":")[0] for w in d.warnings), 140)
    fig.suptitle(text, fontsize=11)


def _waypoint_labels(ax, xs, ys, fontsize=8, same_scale=False) -> None:
    """Number the waypoints; waypoints that coincide in this view share one label ("0, 5")."""
    xs, ys = np.asarray(xs, float), np.asarray(ys, float)
    span = max(np.ptp(xs), np.ptp(ys), 1e-9) if same_scale else None
    tx = 1e-3 * (span or max(np.ptp(xs), 1e-9))
    ty = 1e-3 * (span or max(np.ptp(ys), 1e-9))
    done = np.zeros(len(xs), bool)
    for i in range(len(xs)):
        if done[i]:
            continue
        same = (np.abs(xs - xs[i]) <= tx) & (np.abs(ys - ys[i]) <= ty) & ~done
        done |= same
        text = ", ".join(str(k) for k in np.flatnonzero(same))
        ax.annotate(text, (xs[i], ys[i]), xytext=(8, 7), textcoords="offset points", fontsize=fontsize,
                    color="0.15", gid="waypoint-label", zorder=7,
                    bbox={"boxstyle": "round,pad=0.15", "fc": "w", "ec": "none", "alpha": 0.8})  # fmt: skip


def heading_arrow_points(d: FlightData, arrows: int = 14) -> tuple[np.ndarray, np.ndarray]:
    """Where the top view draws the heading: sample indices about ``arrows`` equal steps of
    path length apart in the horizontal plane (or of time, for a hover), and the horizontal
    direction (dY, dZ) body z faces there: (-sin psi, cos psi) for the heading psi."""
    if d.attitude_deg is None or len(d.t) < 2:
        return np.zeros(0, int), np.zeros((0, 2))
    yz = d.position[:, 1:3]
    s = np.r_[0.0, np.cumsum(np.hypot(*np.diff(yz, axis=0).T))]
    if s[-1] < 1e-4:  # a hover (less than 0.1 mm of path): by time
        s = d.t - d.t[0]
    marks = np.linspace(0.0, s[-1], arrows + 1)[:-1]
    idx = np.unique(np.clip(np.searchsorted(s, marks), 0, len(s) - 1))
    psi = np.deg2rad(d.attitude_deg[idx, 0])
    return idx, np.stack([-np.sin(psi), np.cos(psi)], 1)


def _heading_arrows(ax, d: FlightData, p_mm: np.ndarray, half_mm: float) -> None:
    idx, uv = heading_arrow_points(d)
    if not len(idx):
        return
    length = 0.09 * half_mm
    ax.quiver(p_mm[idx, 1], p_mm[idx, 2], uv[:, 0] * length, uv[:, 1] * length, angles="xy",
              scale_units="xy", scale=1, color="C1", width=0.006, zorder=4, gid="heading",
              label="heading (body z)")  # fmt: skip


# --------------------------------------------------------------------------- figures
def trajectory_figure(d: FlightData):
    """Top, side and front views with equal axes: commanded (dashed) and flown, the waypoints
    numbered in order, start and end marked (Fig. 6)."""
    views = (
        ("top view (from +X, looking down)", 1, 2, "Y [mm]", "Z [mm]"),
        ("side view (from +Y)", 2, 0, "Z [mm]", "X (up) [mm]"),
        ("front view (from -Z)", 1, 0, "Y [mm]", "X (up) [mm]"),
    )
    p = d.position * 1e3
    c = d.position_cmd * 1e3 if d.position_cmd is not None else None
    w = d.waypoints * 1e3 if d.waypoints is not None else None
    fig, axs = _subplots("trajectory")
    for ax, (name, i, j, xl, yl) in zip(axs, views, strict=True):
        if c is not None:
            ax.plot(c[:, i], c[:, j], "--", color=C_CMD, lw=1.2, label="commanded")
        ax.plot(p[:, i], p[:, j], "-", color=C_FLOWN, lw=1.4, label="flown", alpha=0.85)
        if w is not None:
            ax.plot(
                w[:, i], w[:, j], "o", mfc="w", mec="k", ms=6, label="waypoints (in order)", gid="waypoint"
            )
            _waypoint_labels(ax, w[:, i], w[:, j], same_scale=True)
        ax.plot(p[0, i], p[0, j], "o", color="C2", ms=11, alpha=0.8, label="start", gid="start", zorder=5)
        ax.plot(p[-1, i], p[-1, j], "x", color="C3", ms=9, mew=2.2, label="end", gid="end", zorder=6)
        xs = [p[:, i]] + ([c[:, i]] if c is not None else []) + ([w[:, i]] if w is not None else [])
        ys = [p[:, j]] + ([c[:, j]] if c is not None else []) + ([w[:, j]] if w is not None else [])
        (x0, x1), (y0, y1) = _extent(*xs), _extent(*ys)
        half = max(0.5 * (x1 - x0), 0.5 * (y1 - y0), MIN_VIEW_HALF_MM) * 1.12
        xm, ym = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
        ax.set_xlim(xm - half, xm + half)
        ax.set_ylim(ym - half, ym + half)
        ax.set_aspect("equal", adjustable="box")
        if i == 1 and j == 2:  # the top view: where body z faces
            _heading_arrows(ax, d, p, half)
        no_offset(ax)
        ax.set_xlabel(xl)
        ax.set_ylabel(yl)
        ax.set_title(name, fontsize=9)
        ax.grid(alpha=0.3)
    axs[0].legend(fontsize=7, loc="best")
    err = d.position_error_norm
    note = (
        f"largest tracking error {1e3 * float(np.max(err)):.3g} mm (position.png)"
        if err is not None and len(err)
        else "open loop: no commanded path"
    )
    fig.text(0.5, 0.01, f"inertial frame, X up; {note}", ha="center", fontsize=8, color="0.3")
    _title(fig, d, "trajectory")
    lay_out(fig, rect=(0, 0.05, 1, 1))
    return fig


def position_figure(d: FlightData):
    """X, Y, Z against time: within the wingbeat (light), the cycle means, the commanded
    position (dashed) and the waypoints at their times; the tracking error in mm: the cycle
    means' per axis and the largest instantaneous one (Fig. 7). In open loop, the drift from
    the start."""
    fig, axs = _subplots("position")
    t, cm = d.t, d.cycle_means
    names = ("X (up)", "Y", "Z")
    for k, ax in enumerate(axs[:3]):
        y = d.position[:, k] * 1e3
        ax.plot(t, y, color="0.65", lw=0.5, alpha=0.8, label="within the wingbeat")
        arrays = [y]
        if len(cm.t_mid):
            ax.plot(cm.t_mid, cm.position[:, k] * 1e3, color=C_FLOWN, lw=1.5, label="flown, cycle mean")
        if d.position_cmd is not None:
            yc = d.position_cmd[:, k] * 1e3
            ax.plot(t, yc, "--", color=C_CMD, lw=1.0, label="commanded")
            arrays.append(yc)
        if d.waypoints is not None:
            wy = d.waypoints[:, k] * 1e3
            ax.plot(d.waypoint_times, wy, "o", mfc="w", mec="k", ms=5, label="waypoints", gid="waypoint")
            _waypoint_labels(ax, d.waypoint_times, wy, fontsize=7)
            arrays.append(wy)
        fit_y(ax, *_extent(*arrays), FLOORS["mm"])
        ax.set_ylabel(f"{names[k]} [mm]")
        ax.grid(alpha=0.3)
    axs[0].legend(fontsize=7, loc="best", ncol=2)
    ax = axs[3]
    err, cerr = d.position_error_norm, cm.position_error
    if err is not None:
        inst = err * 1e3
        ax.plot(
            t,
            inst,
            color="0.65",
            lw=0.5,
            alpha=0.8,
            label=f"|error| within the wingbeat (largest {inst.max():.3g} mm)",
        )
        arrays = [inst]
        if cerr is not None and len(cerr):
            for k, (n, col) in enumerate(zip(names, ("C0", "C1", "C2"), strict=True)):
                ax.plot(cm.t_mid, cerr[:, k] * 1e3, color=col, lw=1.3, label=f"{n.split()[0]}, cycle mean")
            arrays.append(cerr * 1e3)
        ax.set_ylabel("tracking error [mm]\n(flown - commanded)", fontsize=9)
    else:
        e = (d.position - d.position[:1]) * 1e3
        for k, (n, col) in enumerate(zip(names, ("C0", "C1", "C2"), strict=True)):
            ax.plot(t, e[:, k], color=col, lw=1.0, label=n.split()[0])
        arrays = [e]
        ax.set_ylabel("drift from the start [mm]\n(open loop: no command)", fontsize=9)
    fit_y(ax, *_extent(*arrays), FLOORS["mm"])
    ax.legend(fontsize=7, loc="best", ncol=2)
    ax.grid(alpha=0.3)
    ax.set_xlabel("time [s]")
    _title(fig, d, "position (inertial frame, X up)")
    lay_out(fig)
    return fig


def attitude_figure(d: FlightData):
    """Heading about inertial X (unwrapped) and the tilts about body y (fore/aft) and body z
    (sideways), whatever the heading (:func:`flapcli.dynamics.heading_tilt`): within the
    wingbeat (light), the cycle means and the commanded attitude; the attitude error of the
    cycle means about each body axis (Fig. 8)."""
    fig, axs = _subplots("attitude")
    cm = d.cycle_means
    att, att_cmd = d.attitude_deg, d.attitude_cmd_deg
    if att is None:  # (FlightData built by hand without them)
        att, att_cmd = d.euler_deg, d.euler_cmd_deg
    cm_att = cm.attitude_deg if cm.attitude_deg is not None else cm.euler_deg
    for k, ax in enumerate(axs[:3]):
        inst = att[:, k]
        ax.plot(d.t, inst, color="0.65", lw=0.5, alpha=0.8, label="within the wingbeat", gid="within")
        arrays = [inst]
        if len(cm.t_mid):
            ax.plot(cm.t_mid, cm_att[:, k], color=C_FLOWN, lw=1.5, label="flown, cycle mean", gid="mean")
            arrays.append(cm_att[:, k])
        if att_cmd is not None:
            ax.plot(d.t, att_cmd[:, k], "--", color=C_CMD, lw=1.1, label="commanded", gid="commanded")
            arrays.append(att_cmd[:, k])
        fit_y(ax, *_extent(*arrays), FLOORS["deg"])
        ax.set_ylabel(f"{ANGLE_NAMES[k]}\n[deg]", fontsize=8)
        ax.grid(alpha=0.3)
    axs[0].legend(fontsize=7, loc="best", ncol=3)
    ax = axs[3]
    err = cm.attitude_error_deg
    if err is not None and len(err):
        names = ("about body x", "about body y", "about body z")
        for k, (n, col) in enumerate(zip(names, ("C0", "C1", "C2"), strict=True)):
            ax.plot(cm.t_mid, err[:, k], color=col, lw=1.0, label=n)
        norm = np.linalg.norm(err, axis=1)
        ax.plot(cm.t_mid, norm, color="k", lw=0.9, alpha=0.7, label=f"|error| (largest {norm.max():.3g} deg)")
        fit_y(ax, *_extent(err, norm), FLOORS["deg"])
        ax.legend(fontsize=7, loc="best", ncol=4)
        ax.set_ylabel("attitude error of the\ncycle means [deg]", fontsize=8)
    else:
        fit_y(ax, 0.0, 0.0, FLOORS["deg"])
        ax.text(0.5, 0.5, "open loop: no commanded attitude", transform=ax.transAxes, ha="center",
                va="center", fontsize=9, color="0.3")  # fmt: skip
        ax.set_ylabel("attitude error [deg]", fontsize=8)
    ax.grid(alpha=0.3)
    ax.set_xlabel("time [s]")
    _title(fig, d, "attitude (heading about the vertical, tilts about the body axes; body x up)")
    lay_out(fig)
    return fig


def controls_figure(d: FlightData):
    """Per-wingbeat commands as held steps, per wing: frequency, split cycle, bias, the
    differential frequency and the wing phase difference, with the limits and the wingbeats
    whose inputs were at a limit shaded (Figs. 9-11)."""
    cs, lim = d.controls, d.limits
    R, L = cs.right, cs.left
    fig, axs = _subplots("controls")
    panels = (
        ("wingbeat frequency [Hz]", R.frequency_hz, L.frequency_hz, "Hz", "frequency"),
        ("split cycle δ [rad/s]", R.delta_rad_s, L.delta_rad_s, "rad/s", "δ"),
        ("bias η [deg]", R.eta_deg, L.eta_deg, "deg", "η"),
    )
    for k, (ylabel, vr, vl, unit, what) in enumerate(panels):
        ax = axs[k]
        if len(vr):
            held_steps(ax, vr, R.edges, color=C_RIGHT, lw=1.2, label="right wing")
        if len(vl):
            held_steps(ax, vl, L.edges, color=C_LEFT, lw=1.2, ls="--", label="left wing")
        ext = _extent(vr, vl)
        fit_y(ax, *ext, FLOORS[unit])
        if lim is not None:
            if k == 0:
                limit_lines(ax, *lim.frequency_hz, ext, unit, what)
            elif k == 1:
                limit_lines(ax, -lim.delta_rad_s, lim.delta_rad_s, ext, unit, what)
            else:
                limit_lines(ax, -lim.eta_deg, lim.eta_deg, ext, unit, what)
        ax.set_ylabel(ylabel, fontsize=9)
    ax = axs[3]
    edges = R.edges
    if len(cs.differential_hz):
        held_steps(ax, cs.differential_hz, edges, color="C4", lw=1.2)
    fit_y(ax, *_extent(cs.differential_hz), FLOORS["Hz"])
    ax.set_ylabel("differential frequency\nf_R - f_L [Hz]", fontsize=9)
    ax = axs[4]
    if len(cs.phase_difference_rad):
        ax.plot(edges[:-1], cs.phase_difference_rad, ".-", color="C5", ms=2, lw=0.8)
    fit_y(ax, *_extent(cs.phase_difference_rad), FLOORS["rad"])
    ax.set_ylabel("wing phase difference\nright - left [rad]", fontsize=9)
    ax.set_xlabel("time [s] (each step is one wingbeat, held from its start)")
    spans = _spans(cs.saturated, edges) if len(cs.saturated) else []
    n_sat = int(np.sum(cs.saturated)) if len(cs.saturated) else 0
    t_sat = edges[:-1][cs.saturated] if n_sat else np.zeros(0)
    for ax in axs:
        for a, b in spans:
            ax.axvspan(a, b, color=C_SAT, alpha=0.18, lw=0, gid="saturated")
        if n_sat:  # a tick at the top of the panel per wingbeat at a limit (a span may be too thin)
            ax.plot(t_sat, np.full(n_sat, 0.97), "|", color=C_SAT, ms=7, mew=1.2,
                    transform=ax.get_xaxis_transform(), gid="saturated-tick")  # fmt: skip
        ax.grid(alpha=0.3)
    if n_sat:
        axs[0].axvspan(
            np.nan, np.nan, color=C_SAT, alpha=0.18, lw=0, label=f"inputs at a limit ({n_sat} wingbeats)"
        )
    else:
        src = {"controller": "", "limits": "", "none": " (no limits known)"}[cs.saturation_source]
        axs[0].plot([], [], " ", label=f"no wingbeat at a limit{src}")
    axs[0].legend(fontsize=7, loc="best", ncol=2)
    _title(fig, d, "per-wingbeat controls")
    lay_out(fig)
    return fig


def _load_floor(unit: str) -> float:
    """The display floor (SI) of a force (N) or moment (N m) panel (:data:`FLOORS`)."""
    return FLOORS["mN"] * 1e-3 if unit == "N" else FLOORS["µN m"] * 1e-6


def _load_unit(values_si: np.ndarray, unit: str) -> tuple[float, str]:
    """(factor from SI, unit with its SI prefix) for a panel of loads, picked from the data:
    cycle means of 4e-9 N m read 4 nN m, not 0.004 µN m (never below the panel's floor)."""
    vals = np.asarray(values_si, float)
    peak = float(np.nanmax(np.abs(vals))) if vals.size and np.isfinite(vals).any() else 0.0
    factor, prefix = si_scale(max(peak, 10 * _load_floor(unit)))
    return factor, f"{prefix}{unit}"


def _legend_above_data(ax, ncol: int = 3) -> None:
    """The legend in a band added over the data (the top 25 % of the panel), so that it hides
    no peak or trough."""
    lo, hi = ax.get_ylim()
    ax.set_ylim(lo, hi + 0.33 * (hi - lo))
    ax.legend(fontsize=7, ncol=ncol, loc="upper right", framealpha=0.9)


def wing_forces_figure(d: FlightData):
    """Left: stroke angles and the body-frame loads within the first wingbeats, at a
    resolution that shows the waveform. Right: the loads' means over every wingbeat of the
    flight (the lift against the weight)."""
    ld = d.loads
    fig, axs = _subplots("wing_forces")
    tm = ld.t * 1e3
    style = "-" if ld.dense else ".-"
    ax = axs[0, 0]
    ax.plot(tm, np.rad2deg(ld.phi[:, 0]), style, color=C_RIGHT, lw=1.2, ms=3, label="right")
    ax.plot(tm, np.rad2deg(ld.phi[:, 1]), "--", color=C_LEFT, lw=1.2, label="left")
    ax.set_ylabel(PHI_LABEL)
    _legend_above_data(ax, ncol=2)
    for row, (rng, unit, names) in enumerate(
        ((slice(0, 3), "N", ("Fx", "Fy", "Fz")), (slice(3, 6), "N m", ("Mx", "My", "Mz"))), start=1
    ):
        ax = axs[row, 0]
        scale, shown = _load_unit(ld.wrench[:, rng], unit)
        vals = ld.wrench[:, rng] * scale
        for k, n in enumerate(names):
            ax.plot(tm, vals[:, k], style, lw=1.1, ms=3, label=wrench_tex(n))
        fit_y(ax, *_extent(vals), _load_floor(unit) * scale)
        ax.set_ylabel(f"{'force' if row == 1 else 'moment'} [{shown}]")
        _legend_above_data(ax)
    axs[2, 0].set_xlabel("time [ms]")
    how = (
        f"{ld.samples_per_cycle} points per wingbeat along the flight"
        if ld.dense
        else f"the recorded samples ({ld.recorded_per_cycle:.0f} per wingbeat)"
    )
    axs[0, 0].set_title(f"within the first {ld.cycles} wingbeats ({d.model} model; {how})", fontsize=9)
    for ax in axs[:, 0]:
        ax.grid(alpha=0.3)
        no_offset(ax)
    # cycle means over the flight
    t, mw = d.mean_wrench_t, d.mean_wrench
    ax = axs[0, 1]
    if len(t):
        ax.plot(t, mw[:, 0] * 1e3, color="C0", lw=1.2, label=LIFT_LABEL)
    arrays = [mw[:, 0] * 1e3]
    if d.weight_N is not None:
        ax.axhline(d.weight_N * 1e3, color="k", ls=":", lw=1, label=f"weight {d.weight_N * 1e3:.4g} mN")
        arrays.append(np.array([d.weight_N * 1e3]))
    fit_y(ax, *_extent(*arrays), FLOORS["mN"])
    ax.set_ylabel(MEAN_FX_LABEL)
    _legend_above_data(ax, ncol=2)
    ax.set_title("means over each wingbeat (right wing's cycles)", fontsize=9)
    for row, (cols, unit, names) in enumerate(
        (((1, 2), "N", ("Fy", "Fz")), ((3, 4, 5), "N m", ("Mx", "My", "Mz"))), start=1
    ):
        ax = axs[row, 1]
        scale, shown = _load_unit(mw[:, list(cols)], unit)
        vals = mw[:, list(cols)] * scale
        for k, n in enumerate(names):
            ax.plot(t, vals[:, k], lw=1.1, label=wrench_tex(n), color=f"C{cols[k] % 3}")
        fit_y(ax, *_extent(vals), _load_floor(unit) * scale)
        ax.set_ylabel(f"cycle-mean {'force' if row == 1 else 'moment'} [{shown}]")
        _legend_above_data(ax)
    axs[2, 1].set_xlabel("time [s]")
    for ax in axs[:, 1]:
        ax.grid(alpha=0.3)
        no_offset(ax)
    _title(fig, d, "aerodynamic loads in the body frame (x up, y toward the right wing, z fore/aft)")
    lay_out(fig)
    return fig


FIGURES = (
    ("trajectory", trajectory_figure),
    ("position", position_figure),
    ("attitude", attitude_figure),
    ("controls", controls_figure),
    ("wing_forces", wing_forces_figure),
)


def flight_figures(data, mission=None, names: tuple[str, ...] | None = None):
    """Yield (name, figure) for a flight: the same five for every flight (or those in
    ``names``). ``data`` is a :class:`~flapcli.flightdata.FlightData`, or a FlightResult (with
    its ``mission`` for the name, waypoints, limits and the loads' close-up)."""
    d = data if isinstance(data, FlightData) else flight_data(data, mission)
    for name, make in FIGURES:
        if names is None or name in names:
            yield name, make(d)
