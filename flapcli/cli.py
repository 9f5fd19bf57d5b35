"""Command-line interface: thin typer commands that hand off to library functions."""

from __future__ import annotations

import functools
import sys
from importlib import resources
from pathlib import Path
from typing import Annotated

import typer

from . import __version__

app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    help="Design studies of flapping-wing MAVs controlled by biased split-cycle wingbeats.",
)

EXIT_OK, EXIT_RUN_FAILED, EXIT_BAD_INPUT = 0, 1, 2


def default_vehicle_path() -> Path:
    """The shipped paper vehicle (Table 2)."""
    return Path(str(resources.files("flapcli") / "data" / "paper_vehicle.yaml"))


def _err(msg: str) -> None:
    typer.echo(msg, err=True)


def handle_errors(fn):
    """Bad input -> one line per problem on stderr, exit 2, no traceback."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        from .config import ConfigError
        from .report.io import OutputError

        try:
            return fn(*args, **kwargs)
        except ConfigError as exc:
            for p in exc.problems:
                _err(f"error: {p}")
            raise typer.Exit(EXIT_BAD_INPUT) from None
        except OutputError as exc:
            _err(f"error: {exc}")
            raise typer.Exit(EXIT_BAD_INPUT) from None

    return wrapper


def _console():
    from rich.console import Console

    return Console(highlight=False, width=None if sys.stdout.isatty() else 150)


def _print_matrix_table(title: str, B, rows, cols) -> None:
    from rich.table import Table

    from .report.derivatives import format_matrix

    t = Table(title=title, title_justify="left")
    t.add_column("")
    for c in cols:
        t.add_column(c, justify="right")
    for r in format_matrix(B, rows, cols):
        t.add_row(*r)
    _console().print(t)


def _vehicle_run(vehicle: Path | None, out: Path | None, command: str, force: bool, inputs: dict):
    """Load the vehicle (the paper's by default), choose the output folder and start the
    manifest: the shared first steps of ``derivatives`` and ``rank``."""
    from .config import load_vehicle, vehicle_to_dict
    from .report.io import Manifest, plan_output

    path = vehicle or default_vehicle_path()
    veh = load_vehicle(path)
    folder = plan_output(out, command, veh.name, force=force)
    manifest = Manifest(
        folder, command, {"vehicle": vehicle_to_dict(veh)}, inputs={"vehicle": str(path), **inputs}
    ).start()
    return veh, folder, manifest


OutOpt = Annotated[
    Path | None, typer.Option("--out", help="Output folder (default: a new folder under reports/).")
]
JsonOpt = Annotated[bool, typer.Option("--json", help="Print one JSON object to stdout.")]
ForceOpt = Annotated[bool, typer.Option("--force", help="Overwrite an --out folder that holds another run.")]


@app.command()
@handle_errors
def derivatives(
    vehicle: Annotated[
        Path | None, typer.Argument(help="Vehicle YAML (default: the paper's Table 2 vehicle).")
    ] = None,
    out: OutOpt = None,
    json_: JsonOpt = False,
    timing: Annotated[
        str,
        typer.Option(help="Bias timing of the B_A1/B_A2 shown: paper (Sec. VI) or realizable (Sec. II)."),
    ] = "paper",
    stability: Annotated[
        bool,
        typer.Option("--stability", help="Also the truth model's stability derivatives at hover."),
    ] = False,
    force: ForceOpt = False,
) -> None:
    """Cycle-averaged control derivatives at hover: B_A1 and B_A2, closed form beside
    numerical averaging, with the hover frequency."""
    from .averaging import INPUTS, PREV_INPUTS, TIMINGS, control_derivatives
    from .config import ConfigError, Problem
    from .report.derivatives import derivatives_summary, write_derivatives
    from .report.io import to_json

    if timing not in TIMINGS:
        raise ConfigError([Problem("--timing", "", f"must be one of {', '.join(TIMINGS)}; got {timing!r}")])
    veh, folder, manifest = _vehicle_run(vehicle, out, "derivatives", force, {"timing": timing})
    import time

    t0 = time.time()
    res = control_derivatives(veh)
    stab = None
    if stability:
        from .analysis import stability_derivatives

        stab = stability_derivatives(veh)
    manifest.data["timings_s"]["compute"] = time.time() - t0
    summary = write_derivatives(folder, res, timing, stab)
    manifest.finish("complete")
    if json_:
        typer.echo(to_json(derivatives_summary(res, timing, stab)))
        return
    rank, sv = res.rank(timing)
    con = _console()
    con.print(
        f"[bold]{veh.name}[/]: hover frequency omega0 = {res.omega0:.2f} rad/s "
        f"= {res.hover_frequency_hz:.2f} Hz;  IA = {res.IA:.4e} m^4, ycp = "
        f"{res.ycp * 1e3:.4f} mm, xcp = {res.xcp * 1e3:.5f} mm, kL = {res.kL:.5e}, "
        f"kD = {res.kD:.5e}"
    )
    from .aero.quasi_steady import WRENCH_NAMES

    _print_matrix_table(
        f"B_A1, {timing} timing (closed form; N or N m per rad/s or rad)",
        res.B_A1[timing]["closed_form"],
        WRENCH_NAMES,
        INPUTS,
    )
    _print_matrix_table(
        f"B_A2 = dG/d(eta_prev), {timing} timing",
        res.B_A2[timing]["closed_form"],
        WRENCH_NAMES,
        PREV_INPUTS,
    )
    con.print(
        f"rank B_A1 = {rank} (singular values above {res.rank_rtol:g} x largest; "
        f"condition number {sv[0] / sv[-1]:.3g})"
    )
    con.print(
        f"closed form vs numerical averaging: max relative difference "
        f"{summary['max_rel_diff']:.2e} ({timing}), "
        f"{summary['max_rel_diff_realizable']:.2e} (realizable)"
    )
    if timing == "paper":
        con.print(
            "timing: paper (Sec. VI: offset = eta, dA = eta - eta_prev; reproduces the "
            "printed derivatives). The simulator flies --timing realizable."
        )
    else:
        con.print(
            "timing: realizable (Sec. II: offset = eta_prev, dA = eta - eta_prev; the "
            "wing position is continuous)."
        )
    if stab is not None:
        _print_matrix_table(
            "Stability derivatives (truth model, hover)", stab.matrix, WRENCH_NAMES, stab.columns
        )
    con.print(f"wrote {folder}/derivatives.csv, summary.json, B_A1.png")


@app.command()
@handle_errors
def rank(
    vehicle: Annotated[
        Path | None, typer.Argument(help="Vehicle YAML (default: the paper's Table 2 vehicle).")
    ] = None,
    scheme: Annotated[str, typer.Option(help="bias | sccpfm | bobweight | all")] = "all",
    out: OutOpt = None,
    json_: JsonOpt = False,
    timing: Annotated[
        str, typer.Option(help="Bias timing of B_A1: realizable (flown) or paper.")
    ] = "realizable",
    rtol: Annotated[
        float, typer.Option(help="Rank tolerance relative to the largest singular value (scaled matrices).")
    ] = 1e-8,
    force: ForceOpt = False,
) -> None:
    """What the actuation scheme can control: ranks, singular values, missing wrench
    directions, hover modes, controllability and attainable forces and moments."""
    from .analysis import SCHEMES, rank_analysis
    from .config import ConfigError, Problem
    from .report.io import to_json
    from .report.rank import write_rank

    if scheme not in SCHEMES + ("all",):
        raise ConfigError(
            [Problem("--scheme", "", f"must be one of {', '.join(SCHEMES)}, all; got {scheme!r}")]
        )
    if timing not in ("paper", "realizable"):
        raise ConfigError([Problem("--timing", "", f"must be paper or realizable; got {timing!r}")])
    if not 0 < rtol < 1:
        raise ConfigError([Problem("--rtol", "", f"must lie in (0, 1); got {rtol}")])
    veh, folder, manifest = _vehicle_run(
        vehicle, out, "rank", force, {"scheme": scheme, "timing": timing, "rtol": rtol}
    )
    schemes = SCHEMES if scheme == "all" else (scheme,)
    res = rank_analysis(veh, schemes, rtol=rtol, timing=timing)
    summary = write_rank(folder, res)
    manifest.finish("complete")
    if json_:
        typer.echo(to_json(summary))
        return
    from rich.table import Table

    con = _console()
    t = Table(
        title=f"{veh.name}: control effectiveness at hover ({timing} timing; rank tol "
        f"{rtol:g} x largest scaled singular value)",
        title_justify="left",
    )
    for c in (
        "scheme",
        "inputs",
        "rank",
        "cond (SI)",
        "cond (scaled)",
        "cannot produce",
        "hover ctrb rank",
        "Gramian min eig",
    ):
        t.add_column(c)
    for name, rep in res.schemes.items():
        t.add_row(
            name,
            str(len(rep.scheme.inputs)),
            str(rep.rank),
            f"{rep.condition_number:.3g}",
            f"{rep.condition_number_scaled:.3g}",
            ", ".join(rep.uncontrollable_directions) or "-",
            f"{rep.hover['rank']}/12",
            f"{rep.hover['gramian_min_eig']:.3g}",
        )
    con.print(t)
    t2 = Table(
        title="Attainable wrench increments about hover (pseudoinverse allocation; first input to saturate)",
        title_justify="left",
    )
    t2.add_column("axis")
    for name in res.schemes:
        t2.add_column(name)
    from .aero.quasi_steady import WRENCH_NAMES, WRENCH_UNITS

    for i, ax in enumerate(WRENCH_NAMES):
        cells = []
        for rep in res.schemes.values():
            a = rep.to_dict()["attainable"][2 * i]
            cells.append(
                f"{a['max_pinv']:.3g} {WRENCH_UNITS[i]} ({a['saturates_first']})"
                if a["max_pinv"] > 0
                else "-"
            )
        t2.add_row(ax, *cells)
    con.print(t2)
    modes = ", ".join(f"{z.real:.3g}{z.imag:+.3g}j" for z in res.hover_modes)
    con.print(f"open-loop hover modes (1/s): {modes}")
    for line in res.explanation:
        con.print(f"- {line}")
    con.print(f"wrote {folder}/rank.csv, summary.json, singular_values.png")


@app.command()
@handle_errors
def fly(
    mission: Annotated[Path, typer.Argument(help="Mission YAML.")],
    out: OutOpt = None,
    json_: JsonOpt = False,
    force: ForceOpt = False,
) -> None:
    """6-DOF flight with the blade-element truth model, wingbeat oscillators and a controller
    called once per wing cycle; writes time histories, per-cycle controls and figures."""
    from .config import load_mission, mission_to_dict
    from .control.health import assess
    from .missions import build_controller
    from .report.flight import flight_summary, write_flight
    from .report.io import Manifest, plan_output, to_json
    from .sim import simulate

    m = load_mission(mission)
    folder = plan_output(out, "fly", m.name, force=force)
    manifest = Manifest(folder, "fly", mission_to_dict(m), inputs={"mission": str(mission)})
    if m.vehicle_path_escapes:
        manifest.data["notes"].append(
            f"vehicle file {m.vehicle_source} lies outside the mission's folder ('..' or a symlink)"
        )
    manifest.start()
    import signal

    def on_term(signum, frame):
        raise KeyboardInterrupt

    old_term = signal.signal(signal.SIGTERM, on_term)
    try:
        # the controller design flies identification flights (0.3-2 s): inside the interrupt
        # handling too
        controller = build_controller(m)
        res = _fly_with_progress(m, controller, simulate, quiet=json_)
    except KeyboardInterrupt:
        # before the flight loop took over (it handles interrupts itself): nothing flown yet
        manifest.finish("interrupted", partial=True, reason="interrupted before the flight began")
        _err(f"interrupted before the flight began; nothing flown ({folder})")
        raise typer.Exit(130) from None
    finally:
        signal.signal(signal.SIGTERM, old_term)
    extra = controller.summary(res) if hasattr(controller, "summary") else {}
    extra.update(assess(res, extra))
    status = extra["status"]
    summary = write_flight(folder, res, extra)
    manifest.data["timings_s"]["flight_loop"] = res.wall_time
    manifest.data["warnings"] = extra["warnings"]
    manifest.finish("complete" if status == "ok" else status, partial=res.partial, reason=res.reason)
    for w in extra["warnings"]:
        _err(f"warning: {w}")
    if json_:
        typer.echo(to_json(flight_summary(res, extra)))
    else:
        con = _console()
        con.print(
            f"[bold]{m.name}[/]: status {status}{' (' + res.reason + ')' if res.reason else ''}; "
            f"{res.simulated_time:.3f} s simulated in {res.wall_time:.2f} s "
            f"({summary['real_time_factor']:.1f}x real time), {summary['cycles']} wingbeats"
        )
        p = summary["final_position_m"]
        con.print(f"final position X, Y, Z = {p[0] * 1e3:.3f}, {p[1] * 1e3:.3f}, {p[2] * 1e3:.3f} mm")
        for k, v in extra.items():
            if isinstance(v, float):
                con.print(f"{k} = {v:.6g}")
        con.print(f"wrote {folder}/timeseries.csv, controls.csv, summary.json, figures")
    if res.status == "diverged":
        _err(f"error: flight diverged: {res.reason}; partial history written to {folder}")
        raise typer.Exit(EXIT_RUN_FAILED)
    if res.status == "interrupted":
        _err(f"interrupted: {res.reason}; partial history written to {folder}")
        raise typer.Exit(130)


def _fly_with_progress(m, controller, simulate, quiet: bool):
    from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

    cols = (
        TextColumn("flying"),
        BarColumn(),
        TextColumn("{task.completed:.2f}/{task.total:.2f} s"),
        TimeRemainingColumn(),
    )
    with Progress(
        *cols,
        transient=True,
        disable=quiet or not sys.stderr.isatty(),
        console=__import__("rich.console").console.Console(stderr=True),
    ) as prog:
        task = prog.add_task("fly", total=m.duration)
        return simulate(
            m.vehicle,
            controller,
            m.duration,
            m.initial,
            m.settings,
            progress=lambda t: prog.update(task, completed=t),
        )


@app.command()
@handle_errors
def sweep(
    spec_file: Annotated[Path, typer.Argument(metavar="SWEEP.yaml", help="Sweep YAML.")],
    out: OutOpt = None,
    workers: Annotated[int | None, typer.Option(help="Local worker processes (default: all cores).")] = None,
    dask: Annotated[
        str | None,
        typer.Option("--dask", help="Address of a Dask scheduler (tcp://host:8786) to run on instead."),
    ] = None,
    resume: Annotated[
        bool, typer.Option("--resume", help="Skip the designs already in --out's results.csv.")
    ] = False,
    force: ForceOpt = False,
    json_: JsonOpt = False,
) -> None:
    """The same metrics over a grid or sample of vehicle geometries, in parallel; every
    finished design is appended to results.csv as it completes."""
    from .config import ConfigError, Problem, load_sweep, sweep_to_dict
    from .report.io import plan_output, to_json
    from .report.sweep_job import SweepMismatch, cpu_count, run_sweep_job

    spec = load_sweep(spec_file)
    if workers is not None and workers < 1:
        raise ConfigError([Problem("--workers", "", f"must be at least 1, got {workers}")])
    if resume and out is None:
        raise ConfigError([Problem("--resume", "", "needs --out (the folder to resume)")])
    folder = plan_output(out, "sweep", spec.name, force=force, resume=resume)
    try:
        res = run_sweep_job(
            spec,
            sweep_to_dict(spec),
            {"sweep": str(spec_file)},
            folder,
            workers=workers or cpu_count(),
            dask=dask,
            resume=resume,
            force=force,
            progress=lambda total: _progress_bar(total, json_),
        )
    except SweepMismatch as exc:
        raise ConfigError([Problem(str(spec_file), "", str(exc))]) from None
    if res.status == "interrupted":
        _err(
            f"interrupted: {res.evaluated} of {res.pending} designs finished this run are in "
            f"{res.results}; rerun with --resume --out {folder} to continue"
        )
        raise typer.Exit(130)
    summary = res.summary
    if json_:
        typer.echo(to_json(summary))
        return
    from rich.table import Table

    con = _console()
    tally = ", ".join(f"{v} {k}" for k, v in summary["status_counts"].items())
    con.print(
        f"[bold]{spec.name}[/]: {summary['designs']} designs ({tally}); {res.evaluated} "
        f"evaluated in {summary['elapsed_s']:.2f} s "
        f"({summary['designs_per_second'] or 0:.0f} designs/s)"
    )
    t = Table(title="best and worst designs per metric (status ok)", title_justify="left")
    for c in ("metric", "min", "design", "max", "design"):
        t.add_column(c)
    for r in summary["best_worst"]:
        if r["metric"].startswith(("sv_", "saturates")):
            continue
        t.add_row(r["metric"], f"{r['min']:.4g}", r["min_design"], f"{r['max']:.4g}", r["max_design"])
    con.print(t)
    con.print(f"wrote {res.results}, summary.json, figures")


def _progress_bar(total: int, quiet: bool):
    """A rich progress bar with rate and ETA (on a terminal), as a context yielding update."""
    import contextlib
    import time

    from rich.console import Console
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    @contextlib.contextmanager
    def bar():
        t0 = time.time()
        with Progress(
            TextColumn("sweep"),
            BarColumn(),
            MofNCompleteColumn(),
            TextColumn("{task.fields[rate]:.0f} designs/s"),
            TimeElapsedColumn(),
            TextColumn("ETA"),
            TimeRemainingColumn(),
            console=Console(stderr=True),
            disable=quiet or not sys.stderr.isatty(),
            transient=True,
        ) as prog:
            task = prog.add_task("sweep", total=total, rate=0.0)
            yield lambda done: prog.update(task, completed=done, rate=done / max(time.time() - t0, 1e-9))

    return bar()


@app.command()
def validate(
    files: Annotated[list[Path], typer.Argument(help="Vehicle, mission or sweep YAML files.")],
    kind: Annotated[
        str | None, typer.Option(help="vehicle | mission | sweep (default: from the keys).")
    ] = None,
) -> None:
    """Check config files without running anything: every problem, with file, key and line;
    exit status 0 when all are valid, 2 when not."""
    from .config import validate_file

    if kind not in (None, "vehicle", "mission", "sweep"):
        _err(f"error: --kind: must be vehicle, mission or sweep; got {kind!r}")
        raise typer.Exit(EXIT_BAD_INPUT)
    bad = 0
    for f in files:
        k, problems = validate_file(f, kind)
        if problems:
            bad += 1
            for p in problems:
                _err(f"error: {p}")
        else:
            typer.echo(f"ok: {f} ({k})")
    if bad:
        _err(f"{bad} of {len(files)} file(s) invalid")
        raise typer.Exit(EXIT_BAD_INPUT)


def version_callback(value: bool):
    if value:
        typer.echo(f"flapcli {__version__}")
        raise typer.Exit()


@app.callback()
def main(
    version: Annotated[
        bool,
        typer.Option("--version", callback=version_callback, is_eager=True, help="Show the version."),
    ] = False,
) -> None:
    """flapcli: derivatives, rank, sweep, fly."""


def run() -> None:  # pragma: no cover
    app()
    sys.exit(0)


if __name__ == "__main__":  # pragma: no cover
    app()
