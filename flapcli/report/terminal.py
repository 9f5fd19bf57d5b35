"""The terminal: what each command prints for a person (``--json`` prints the SI numbers).

Text is escaped before it is printed (:func:`safe`), consoles print with markup off, tables are
compact and borderless (80 columns hold every number in full), and long runs show one kind of
progress display (:func:`progress`), on a terminal only. Every number shown was computed by the
library; this module only formats it, in a designer's units (mm, deg, Hz). Functions that end a
command's output return its exit status (0: success).

rich is imported on use: ``flapcli --help`` and ``validate`` start without it.
"""

from __future__ import annotations

import contextlib
import math
import os
import re
import sys
import time
import warnings

import typer

from ..errors import EXIT_BAD_INPUT, EXIT_INTERRUPTED, EXIT_OK, EXIT_RUN_FAILED

# control characters (newlines too: every message is one line) and the bidirectional overrides
# that make a terminal show text in another order than it is written
# and the line and paragraph separators (U+2028, U+2029) and invisible marks that would forge a
# second line or hide text
_CONTROL = re.compile(r"[\x00-\x1f\x7f-\x9f\u200b-\u200f\u2028-\u202e\u2066-\u2069\ufeff]")


def _escape(m: re.Match) -> str:
    c = ord(m.group())
    return f"\\x{c:02x}" if c < 0x100 else f"\\u{c:04x}"


def safe(text: object) -> str:
    """Text a terminal shows as it is: control characters (escape sequences included) become
    visible escapes. Consoles print with markup off, so brackets in names stay brackets."""
    return _CONTROL.sub(_escape, str(text))


_WARNINGS_PRINTED = [0]  # how many "warning:" lines this command printed


def reset_warnings() -> None:
    """A command starts: no ``warning:`` line printed yet."""
    _WARNINGS_PRINTED[0] = 0


def warnings_printed() -> int:
    """How many ``warning:`` lines this command printed (an error can point at them)."""
    return _WARNINGS_PRINTED[0]


def err(msg: str) -> None:
    """One line on stderr, escaped (``warning:`` lines are counted)."""
    if msg.startswith("warning:"):
        _WARNINGS_PRINTED[0] += 1
    typer.echo(safe(msg), err=True)


def echo(text: str) -> None:
    """Text (a line, a JSON document) on stdout, as it is."""
    typer.echo(text)


def console():
    """The terminal's console: its width on a terminal or when ``COLUMNS`` says it, else 150
    (piped output is not wrapped at 80). Markup off: brackets in names stay brackets."""
    from rich.console import Console

    width = None if sys.stdout.isatty() or os.environ.get("COLUMNS", "").isdigit() else 150
    return Console(highlight=False, markup=False, width=width)


def fold(name: str, width: int) -> str:
    """A column header longer than ``width`` broken after a ``_`` or ``.`` near its middle
    (``attainable_My_Nm`` -> ``attainable_`` / ``My_Nm``), whole otherwise."""
    if len(name) <= width:
        return name
    cuts = [i + 1 for i, ch in enumerate(name[:-1]) if ch in "_."]
    if not cuts:
        return name
    i = min(cuts, key=lambda c: max(c, len(name) - c))
    return f"{name[:i]}\n{name[i:]}"


def metric_cell(label: str, width: int = 24) -> str:
    """A metric's ``name [unit]`` for a table's first column: a long one with its unit on a
    second line (never a unit cut in two)."""
    if len(label) <= width or " [" not in label:
        return label
    name, unit = label.rsplit(" [", 1)
    return f"{name}\n[{unit}"


def rate(per_s: float) -> str:
    """``256 designs/s``, ``1 design/s``, or below one a second ``2.8 s per design``."""
    if per_s <= 0:
        return "0 designs/s"
    if per_s < 1:
        return f"{1 / per_s:.2g} s per design"
    return f"{count(round(per_s), 'design')}/s"


def count(n: int, noun: str) -> str:
    """``1 design``, ``2 designs``, ``0 designs``."""
    return f"{n} {noun}" if n == 1 else f"{n} {noun}s"


def table(title: str | None = None, **kw):
    """A compact table (no borders, so that 80 columns hold every number in full); its title is
    printed as a line of its own, wrapped to the terminal, not to the table."""
    from rich.table import Table

    if title:
        console().print(title)
    return Table(box=None, pad_edge=False, header_style="bold", **kw)


def print_matrix_table(title: str, B, rows, cols, row_units, col_units, round_off: float = 1e-9) -> None:
    """A matrix with engineering-notation entries; units in the headers: each row's output unit,
    each column's input unit (an entry is d(row)/d(column), its SI prefix in the cell)."""
    from .derivatives import format_matrix
    from .fmt import INPUT_LABELS

    t = table(title)
    t.add_column("", no_wrap=True)
    for c, u in zip(cols, col_units, strict=True):
        t.add_column(f"{INPUT_LABELS.get(c, c)}\nper {u}", justify="right", no_wrap=True)
    for r, u, cells in zip(rows, row_units, format_matrix(B, rows, cols, round_off=round_off), strict=True):
        t.add_row(f"{r} [{u}]", *cells[1:])
    console().print(t)


@contextlib.contextmanager
def progress(label: str, unit: str, total: float | None = None, quiet: bool = False):
    """The one progress display of every long run, on stderr, on a terminal only, gone when done.
    With a ``total``: a bar, the count (``s``: simulated seconds, two decimals; else a count of
    ``unit`` with its rate) and the time left; without one: a spinner, the running count of
    ``unit`` and the time taken. Yields ``update(done)`` (which does nothing when quiet or off
    a terminal: rich is then not even imported, a tenth of a second of start-up)."""
    if quiet or not sys.stderr.isatty():
        yield lambda done: None
        return
    from rich.console import Console
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        SpinnerColumn,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    if total is None:
        cols: tuple = (SpinnerColumn(), TextColumn(label), TextColumn("{task.completed} " + unit))
        cols += (TimeElapsedColumn(),)
    elif unit == "s":
        cols = (TextColumn(label), BarColumn(), TextColumn("{task.completed:.2f}/{task.total:.2f} s"))
        cols += (TimeRemainingColumn(),)
    else:
        cols = (TextColumn(label), BarColumn(), MofNCompleteColumn())
        cols += (TextColumn("{task.fields[rate]:.0f} " + unit + "/s"), TimeElapsedColumn())
        cols += (TextColumn("ETA"), TimeRemainingColumn())
    t0 = time.time()
    with Progress(*cols, console=Console(stderr=True), transient=True) as prog:
        task = prog.add_task(label, total=total, rate=0.0)
        yield lambda done: prog.update(task, completed=done, rate=done / max(time.time() - t0, 1e-9))


# --------------------------------------------------------------------------- derivatives
def derivatives(veh, res, timing: str, power, stab, scales, trim, folder) -> None:
    """``flapcli derivatives``: the hover, the trim, the power, B_A1 and B_A2 (and the stability
    derivatives) with SI prefixes, rank and conditions, both routes compared."""
    from ..aero.quasi_steady import WRENCH_NAMES, WRENCH_UNITS
    from ..averaging import INPUT_UNITS, INPUTS, PREV_INPUTS
    from .derivatives import condition_numbers_of
    from .fmt import PREFIX_LEGEND

    rank, sv = res.rank(timing)
    cond_scaled, cond_si = condition_numbers_of(res, timing, scales)
    other = "paper" if timing == "realizable" else "realizable"
    con = console()
    con.print(
        f"{safe(veh.name)}: hover frequency {res.hover_frequency_hz:.2f} Hz (omega0 = {res.omega0:.2f} rad/s)"
    )
    con.print(f"planform: IA = {res.IA:.4e} m^4, ycp = {res.ycp * 1e3:.4f} mm, xcp = {res.xcp * 1e3:.5f} mm")
    con.print(f"lift and drag constants kL = {res.kL:.5e}, kD = {res.kD:.5e} N s^2/rad^2")
    if not veh.symmetric:
        from ..aero.quasi_steady import QuasiSteadyConstants

        kl = QuasiSteadyConstants.of_wing(veh, -1)
        r_l, r_r = veh.root(-1) * 1e3, veh.root(1) * 1e3
        con.print(
            "asymmetric vehicle: the numbers above are the right wing's; the left wing has "
            f"IA = {kl.IA:.4e} m^4, ycp = {kl.ycp * 1e3:.4f} mm, xcp = {kl.xcp * 1e3:.5f} mm, "
            f"kL = {kl.kL:.5e}, kD = {kl.kD:.5e} N s^2/rad^2; roots from the CG: right "
            f"[{r_r[0]:.4g}, {r_r[1]:.4g}, {r_r[2]:.4g}] mm, "
            f"left [{r_l[0]:.4g}, {r_l[1]:.4g}, {r_l[2]:.4g}] mm"
        )
    u = [0.0 if abs(x) < 1e-12 * trim.omega0 else float(x) for x in trim.u]  # round-off of the solve
    con.print("trim (closed form, mean lift = weight, no mean moment):")  # values on lines of their own
    con.print(
        f"  Δω_R = {u[2]:+.4g}, Δω_L = {u[3]:+.4g} rad/s "
        f"(right {(trim.omega0 + u[2]) / (2 * math.pi):.3f} Hz, "
        f"left {(trim.omega0 + u[3]) / (2 * math.pi):.3f} Hz)"
    )
    con.print(
        f"  δ_R = {u[0]:+.3g}, δ_L = {u[1]:+.3g} rad/s, "
        f"η_R = {math.degrees(u[4]):+.4g}, η_L = {math.degrees(u[5]):+.4g} deg"
    )
    con.print(
        f"hover power {power.hover_power_W * 1e3:.4f} mW (profile {power.profile_power_W * 1e3:.4f} mW "
        f"+ induced {power.induced_power_W * 1e3:.4f} mW), "
        f"power loading {power.power_loading_N_per_W:.4f} N/W, "
        f"{power.specific_power_W_per_kg:.2f} W/kg; Reynolds number {power.reynolds_number:.0f} "
        f"(mean chord {power.mean_chord_m * 1e3:.3f} mm at {power.reference_speed_m_s:.2f} m/s, the "
        "centre of pressure's mean flapping speed)"
    )
    for name, B, inputs in (
        ("B_A1 = dG/du", res.B_A1, INPUTS),
        ("B_A2 = dG/d(eta_prev)", res.B_A2, PREV_INPUTS),
    ):
        route = " (closed form)" if name.startswith("B_A1") else ""
        print_matrix_table(
            f"{name}, {timing} timing{route}",
            B[timing]["closed_form"],
            WRENCH_NAMES,
            inputs,
            WRENCH_UNITS,
            [INPUT_UNITS[i] for i in inputs],
        )
    con.print(
        f"entries d(row)/d(column) with an SI prefix ({PREFIX_LEGEND}); δ split cycle, "
        "Δω frequency change, η bias; 10 digits in derivatives.csv and summary.json"
    )
    con.print(
        f"rank B_A1 = {rank} (singular values above {res.rank_rtol:g} x largest); condition number "
        f"{cond_scaled:.3g} scaled (inputs over their admissible ranges, outputs over the weight and "
        f"weight x body height: as flapcli rank), {cond_si:.3g} in SI units"
    )
    con.print(
        f"closed form vs numerical averaging: max relative difference "
        f"{res.max_rel_diff(timing):.2e} ({timing} timing), {res.max_rel_diff(other):.2e} ({other} timing)"
    )
    if timing == "paper":
        con.print(
            "timing: paper (Sec. VI: offset = eta, dA = eta - eta_prev; reproduces the "
            "printed derivatives). The simulator flies --timing realizable, the default."
        )
    else:
        con.print(
            "timing: realizable (Sec. II: offset = eta_prev, dA = eta - eta_prev; the wing "
            "position is continuous; what the simulator flies). --timing paper for the printed ones."
        )
    if stab is not None:
        print_matrix_table(
            "Stability derivatives at hover (truth model)",
            stab.matrix,
            WRENCH_NAMES,
            stab.columns,
            WRENCH_UNITS,
            ["m/s" if c in "uvw" else "rad/s" for c in stab.columns],
            round_off=1e-7,
        )
        con.print(
            "~0: below 1e-7 of the row's largest entry (round-off of the central differences; "
            "the values are in stability.csv and summary.json)"
        )
    written = [
        "derivatives.csv",
        "summary.json",
        "B_A1.png",
        *(["stability.csv"] if stab is not None else []),
    ]
    con.print(f"wrote {safe(folder)}/{', '.join([*written, 'columns.json'])}")


# --------------------------------------------------------------------------- rank
def rank(veh, res, timing: str, rtol: float, folder) -> None:
    """``flapcli rank``: each scheme's rank, conditions and controllability, what it cannot
    produce, the attainable wrench and the open-loop hover modes."""
    from ..aero.quasi_steady import WRENCH_NAMES, WRENCH_UNITS
    from .fmt import INPUT_LABELS, eng_prefix

    con = console()
    t = table(
        f"{safe(veh.name)}: control effectiveness at hover ({timing} timing; rank: scaled singular "
        f"values above {rtol:g} x largest)"
    )
    for c in ("scheme", "inputs", "rank", "cond (scaled)", "cond (SI)", "ctrb rank", "Gramian min"):
        t.add_column(c, no_wrap=True, justify="left" if c == "scheme" else "right")
    for name, rep in res.schemes.items():
        t.add_row(
            name,
            str(len(rep.scheme.inputs)),
            f"{rep.rank}/6",
            f"{rep.condition_number_scaled:.3g}",
            f"{rep.condition_number:.3g}",
            f"{rep.hover['rank']}/12",
            f"{rep.hover['gramian_min_eig']:.3g}",
        )
    con.print(t)
    for name, rep in res.schemes.items():
        missing = ", ".join(rep.uncontrollable_directions)
        con.print(f"  {name} cannot produce: {missing}" if missing else f"  {name} produces every axis")
    con.print(
        "cond: largest / smallest singular value, scaled (inputs over their admissible ranges, "
        "outputs over the weight and weight x body height; as flapcli derivatives) and in SI units "
        "(depends on the units); ctrb rank: Kalman rank of the 12-state hover model; Gramian min: "
        "smallest eigenvalue of its scaled 0.5 s controllability Gramian"
    )
    t2 = table("Attainable wrench increments about hover (pseudoinverse allocation)")
    t2.add_column("axis", no_wrap=True)
    for name in res.schemes:
        t2.add_column(name, justify="right", no_wrap=True)
    for i, ax in enumerate(WRENCH_NAMES):
        cells = []
        for rep in res.schemes.values():
            a = rep.to_dict()["attainable"][2 * i]
            first = INPUT_LABELS.get(a["saturates_first"], a["saturates_first"])
            cells.append(f"{eng_prefix(a['max_pinv'], 4)} ({first})" if a["max_pinv"] > 0 else "-")
        t2.add_row(f"{ax} [{WRENCH_UNITS[i]}]", *cells)
    con.print(t2)
    con.print(
        "(in brackets: the first input to saturate; δ split cycle, Δω frequency change, η bias, "
        "_R/_L the wing, z_cg the bobweight; SI prefixes µ 1e-6, n 1e-9, m 1e-3)"
    )
    modes = ", ".join(f"{z.real:.3g}{z.imag:+.3g}j" for z in res.hover_modes)
    con.print(f"open-loop hover modes (1/s): {modes}")
    for line in res.explanation:
        con.print(f"- {line}")
    con.print(f"wrote {safe(folder)}/rank.csv, summary.json, singular_values.png, columns.json")


# --------------------------------------------------------------------------- fly
def fly_lines(res, summary: dict) -> list[str]:
    """The flight in a designer's units (mm, deg, Hz): what ``--json`` gives in SI."""
    cs = res.controller_summary
    lines = [
        f"status {res.status}{' (' + safe(res.reason) + ')' if res.reason else ''}; "
        f"{res.simulated_time:.3f} s simulated in {res.wall_time:.2f} s "
        f"({summary['real_time_factor'] or 0:.1f}x real time), {summary['cycles']} wingbeats"
    ]
    p = summary["final_position_m"]
    h = round(float(summary["final_heading_deg"]), 2) + 0.0  # no "-0.00"
    ty, tz = (round(float(x), 2) + 0.0 for x in summary["final_tilt_deg"])
    lines.append(f"final position X, Y, Z = {p[0] * 1e3:.3f}, {p[1] * 1e3:.3f}, {p[2] * 1e3:.3f} mm")
    lines.append(  # the last wingbeat's mean attitude (flapcli.dynamics.heading_tilt)
        f"final heading {h:.2f} deg, tilt {ty:.2f} deg about body y, {tz:.2f} deg about body z"
    )
    shown = {"tolerance", "allocation", "design_model"}
    if "max_position_error_m" in cs:
        tol = cs.get("tolerance") or {}
        tol_text = ""
        if tol:
            tol_text = f" (tolerance {tol['position'] * 1e3:.3g} mm, {math.degrees(tol['attitude']):.3g} deg)"
        lines.append(
            f"tracking: position error rms {cs['rms_position_error_m'] * 1e3:.3g} mm, largest "
            f"{cs['max_position_error_m'] * 1e3:.3g} mm, final {cs['final_position_error_m'] * 1e3:.3g} "
            f"mm; attitude error up to {cs['max_attitude_error_deg']:.3g} deg{tol_text}"
        )
        shown |= {"rms_position_error_m", "max_position_error_m", "final_position_error_m"}
        shown |= {"max_attitude_error_deg"}
    parts = []
    if "trim_frequency_hz" in cs:
        parts.append(f"trim {cs['trim_frequency_hz']:.2f} Hz")
    if "mean_frequency_hz" in cs:
        parts.append(f"mean {cs['mean_frequency_hz']:.2f} Hz over the first second")
    parts.append(f"|bias| up to {summary['max_abs_bias_deg']:.3g} deg")
    if "saturated_fraction" in cs:
        parts.append(f"inputs at a limit in {100 * cs['saturated_fraction']:.3g} % of the wingbeats")
    if "limit_cycle_ratio" in cs:
        ratio = f"limit-cycle ratio {cs['limit_cycle_ratio']:.2g}"
        if "limit_cycle_coherence" in cs:
            ratio += f" (coherence {cs['limit_cycle_coherence']:.2g})"
        parts.append(ratio)
    lines.append("wingbeats: " + ", ".join(parts))
    shown |= {"trim_frequency_hz", "mean_frequency_hz", "max_abs_bias_deg", "saturated_fraction"}
    shown |= {"limit_cycle_ratio", "limit_cycle_coherence"}
    if "closed_loop_spectral_radius" in cs:
        lines.append(
            f"controller: {cs.get('design_model', '?')} design model, {cs.get('allocation', '?')} "
            f"allocation; spectral radius of the loop as flown {cs['closed_loop_spectral_radius']:.4g} "
            f"(designed {cs.get('designed_spectral_radius', math.nan):.4g})"
        )
        shown |= {"closed_loop_spectral_radius", "designed_spectral_radius"}
    if "max_rocking_deg" in cs and "max_phase_difference_rad" in cs:
        lines.append(
            f"health: rocking within the wingbeat up to {cs['max_rocking_deg']:.3g} deg peak to "
            f"peak, wing phase difference up to {cs['max_phase_difference_rad']:.3g} rad"
        )
        shown |= {"max_rocking_deg", "max_phase_difference_rad"}
    rest = [f"{k} = {v:.6g}" for k, v in cs.items() if k not in shown and isinstance(v, float)]
    if rest:  # a controller's own numbers, as it names them (SI)
        lines.append("also: " + ", ".join(rest))
    env = summary.get("environment")
    if env:  # the air and the sensors, when the mission has them
        w = ", ".join(f"{x:.3g}" for x in env["wind"])
        tb = env.get("turbulence")
        turb = f", turbulence {tb['intensity']:.3g} m/s rms, {tb['correlation_time_s']:.3g} s" if tb else ""
        lines.append(f"air: wind [{w}] m/s (inertial X, Y, Z), {len(env['gusts'])} gust(s){turb}")
    sen = summary.get("sensors")
    if sen:
        lines.append(
            f"sensors: noise {sen['position_noise'] * 1e3:.3g} mm, {sen['velocity_noise']:.3g} m/s, "
            f"{math.degrees(sen['attitude_noise']):.3g} deg, {math.degrees(sen['rate_noise']):.3g} deg/s; "
            f"delay {sen['delay_cycles']} wingbeat(s); filter {'on' if sen['filter'] else 'off'}"
        )
    if "mean_aero_power_W" in summary:
        lines.append(
            f"mean aerodynamic power {summary['mean_aero_power_W'] * 1e3:.4g} mW, energy "
            f"{summary['aero_energy_J'] * 1e3:.4g} mJ over {res.simulated_time:.3f} s (truth model"
            + (
                f", after the fact: the flight flew {res.settings.model})"
                if "aero_power_note" in summary
                else ")"
            )
        )
    return lines


def fly(job, name: str, json_: bool, table_format: str, formats: tuple[str, ...]) -> int:
    """``flapcli fly``'s outcome: the flight's warnings, its lines (or its JSON), then how it
    ended; returns the exit status."""
    from .flight import flight_output_names

    folder = job.folder
    if job.status == "not_started":
        err(f"interrupted before the flight began; nothing flown ({folder})")
        return EXIT_INTERRUPTED
    res, summary = job.result, job.summary
    for w in res.warnings:
        err(f"warning: {w}")
    if json_:
        echo(to_json(summary))
    else:
        con = console()
        lines = fly_lines(res, summary)
        con.print(f"{safe(name)}: {lines[0]}")
        for line in lines[1:]:
            con.print(line)
        con.print(f"wrote {safe(folder)}/: {flight_output_names(table_format, formats)}")
    if res.status == "diverged":
        err(f"error: flight diverged: {res.reason}; partial history written to {folder}")
        return EXIT_RUN_FAILED
    if res.status == "interrupted":
        err(f"interrupted: {res.reason}; partial history written to {folder}")
        return EXIT_INTERRUPTED
    if job.stop_while_writing:
        err(f"interrupted while writing the finished flight; every output was completed in {folder}")
        return EXIT_INTERRUPTED
    return EXIT_OK


def to_json(data) -> str:
    """A command's ``--json`` document (:func:`flapcli.report.io.to_json`)."""
    from .io import to_json as dumps

    return dumps(data)


# --------------------------------------------------------------------------- sweep
def sweep(spec, res, json_: bool) -> int:
    """``flapcli sweep``'s outcome: the tally, the statistics, each metric's extremes and the
    Sobol' indices (or the JSON summary); an interrupted sweep says how to resume it. Returns
    the exit status."""
    if res.status == "interrupted":
        err(
            f"interrupted: {res.evaluated} of {res.pending} designs finished this run are in "
            f"{res.results}; rerun with --resume --out {res.folder} to continue"
        )
        return EXIT_INTERRUPTED
    summary = res.summary
    if json_:
        echo(to_json(summary))
        return EXIT_OK
    from .sweep import extremes_rows, parameter_display, statistics_rows

    con = console()
    tally = ", ".join(f"{v} {k}" for k, v in summary["status_counts"].items())
    con.print(
        f"{safe(spec.name)}: {summary['designs']} designs ({tally}); {res.evaluated} "
        f"evaluated in {summary['elapsed_s']:.2f} s "
        f"({rate(summary['designs_per_second'] or 0)})"
    )
    plotted = summary["plotted_metrics"]
    order = ", ".join(
        f"{p.path}" + (f" [{parameter_display(p)[1]}]" if parameter_display(p)[1] else "")
        for p in spec.parameters
    )
    if "statistics" in summary:
        stats = summary["statistics"]  # its records: no pandas to load for them
        t = table(f"statistics over the {summary['status_counts'].get('ok', 0)} designs with status ok")
        for c in ("metric", "mean", "sigma", "5 %", "50 %", "95 %"):
            t.add_column(c, justify="left" if c == "metric" else "right", no_wrap=True)
        for metric, *row in statistics_rows(spec, stats, plotted):
            t.add_row(metric_cell(metric), *row)
        con.print(t)
        con.print("(every metric, with its correlation with each parameter, in statistics.csv)")
    con.print("smallest and largest value of each metric (status ok); designs named by")
    t = table(f"  {safe(order)}")
    for c in ("metric", "", "value", "at"):  # one line per extreme: no value wraps at 80 columns
        t.add_column(c, justify="right" if c == "value" else "left", no_wrap=c != "metric")
    for metric, lo, at_lo, hi, at_hi in extremes_rows(spec, summary, plotted):
        first, _, second = metric_cell(metric).partition("\n")  # a long unit beside max
        t.add_row(first, "min", lo, at_lo)
        t.add_row(second, "max", hi, at_hi)
    con.print(t)
    if summary["constant_metrics"]:
        con.print(
            "constant over the designs (not drawn): "
            + ", ".join(summary["constant_metrics"])
            + "; every metric's extremes are in summary.json (best_worst)"
        )
    sens = summary.get("sensitivity")
    if sens:
        from .sensitivity import BAR_METRICS

        con.print(
            f"Sobol' total indices ST (N = {sens['samples']}, {sens['evaluations']} designs; "
            "all of them, first order too, with 95 % intervals in sensitivity.csv):"
        )
        shown = [m for m in BAR_METRICS if m in sens["total_indices"]][:4]
        for m in shown:
            st = sorted(sens["total_indices"][m].items(), key=lambda kv: -kv[1])
            con.print(f"  {m}: " + ", ".join(f"{p} {v:.2f}" for p, v in st))
        if sens["undefined_metrics"]:
            con.print(
                f"  {len(sens['undefined_metrics'])} metric(s) undefined (not finite for some design): "
                + ", ".join(sens["undefined_metrics"][:6])
            )
    extra = "".join(f", {f}" for f in sens["files"]) if sens else ""
    con.print(f"wrote {res.results}, summary.json{extra}, figures")
    return EXIT_OK


# --------------------------------------------------------------------------- optimize
def optimize(job, json_: bool) -> int:
    """``flapcli optimize``'s outcome (:class:`flapcli.report.optimize_job.OptimizeOutcome`): the
    status, the design table, the starts and the Pareto front (or the JSON document), then the
    warnings and how it ended; returns the exit status."""
    from .optimize import display_rows, no_effect_warnings, pareto_rows, start_lines

    spec, result, names, folder = job.spec, job.result, job.names, job.folder
    if job.status == "interrupted":
        err(f"interrupted: the optimisation did not finish and wrote no results ({folder}/manifest.json)")
        return EXIT_INTERRUPTED
    if json_:
        echo(to_json(job.summary))
    else:
        con = console()
        con.print(
            f"{safe(spec.name)}: {result.status} ({result.method}, "
            f"{count(result.evaluations, 'design')} evaluated, "
            f"{count(len(result.convergence), 'iteration')}): {result.message}"
        )
        t = table()  # the one table style of every command (no box, names in full)
        for c in ("", "name", "value", "bounds", "note"):
            t.add_column(c, no_wrap=c != "note")
        for row in display_rows(result):
            t.add_row(*row)
        con.print(t)
        lines = start_lines(result)
        if lines:
            con.print("starts:")
            for line in lines:
                con.print(safe(line))
        if result.pareto is not None:
            head, *body = pareto_rows(result)
            t2 = table("Pareto front (epsilon constraint)")
            for k, c in enumerate(head):  # a long name over two lines, never cut short
                width = max([len(r[k]) for r in body] + [4])
                t2.add_column(fold(c, width), justify="right", no_wrap=True)
            for row in body:
                t2.add_row(*row)
            con.print(t2)
        con.print(f"wrote {safe(folder)}/{', '.join(names)}")
    for w in no_effect_warnings(result):
        err(f"warning: {spec.name}: {w}")
    if not result.feasible:
        where = f"; the least-violating design is in {folder}/optimum.yaml" if "optimum.yaml" in names else ""
        err(f"error: {spec.name}: {result.status}: {result.message}{where}")
        return EXIT_RUN_FAILED
    if result.status == "not_converged":
        err(f"warning: {spec.name}: {result.message}")
    return EXIT_OK


# --------------------------------------------------------------------------- validate
def validated(checked, total: int) -> int:
    """``flapcli validate``: ``ok:`` or ``cannot be flown:`` on stdout for each file checked, its
    problems and warnings on stderr, then the tally of the ``total``; returns the exit status
    (2: a file is invalid, 1: all valid but a vehicle cannot be flown)."""
    bad = unflyable = 0
    for c in checked:
        for w in c.warnings:  # printed as every command prints them, and counted
            warnings.showwarning(w.message, w.category, w.filename, w.lineno)
        if c.problems:
            bad += 1
            for p in c.problems:
                err(f"error: {p}")
        elif c.unflyable:
            unflyable += 1
            echo(safe(f"cannot be flown: {c.file} ({c.kind})"))
        else:
            echo(safe(f"ok: {c.file} ({c.kind})"))
    if bad:
        err(f"{bad} of {total} file(s) invalid")
        return EXIT_BAD_INPUT
    if unflyable:
        n = f"{unflyable} of {total} file(s)"
        err(f"error: {n} valid, but a vehicle cannot be flown (see the warnings)")
        return EXIT_RUN_FAILED
    return EXIT_OK
