"""The command line: each command parses its options, runs one job or library function and
prints through :mod:`flapcli.report.terminal`; what the commands share (the error boundary,
signals, the options and their checks) is in :mod:`flapcli.cli_support`."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from .cli_support import (
    BatchWorkersOpt,
    DaskEvaluateOpt,
    DaskOpt,
    FlyFormatOpt,
    ForceOpt,
    FormatOpt,
    JsonOpt,
    Kind,
    KindOpt,
    MaxHoursOpt,
    MaxMemoryOpt,
    OutOpt,
    ResumeOpt,
    RtolOpt,
    Scheme,
    SchemeOpt,
    StabilityOpt,
    Timing,
    TimingOpt,
    VehicleArg,
    WorkersOpt,
    argument_types_from_metavars,
    bad_option,
    check_budget,
    check_dask,
    check_resume,
    check_workers,
    choice,
    coercion_without_pydantic,
    default_vehicle_path,
    example,
    figure_processes,
    fly_formats,
    formats_option,
    handle_errors,
    run_app,
    stop_on_signals,
    version_callback,
)
from .cli_support import quick_exit as _leave  # the console script's way out (tests replace it)
from .report import terminal
from .report.terminal import count as _count  # noqa: F401 - the names the tests import
from .report.terminal import rate as _rate  # noqa: F401
from .study.budget import DEFAULT_MAX_HOURS, DEFAULT_MAX_MEMORY_GB

__all__ = ["app", "default_vehicle_path", "run"]

app = typer.Typer(
    add_completion=True,
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    # plain help: paragraphs re-wrapped to the terminal, metavars instead of Python types
    rich_markup_mode=None,
    help="Design studies of flapping-wing micro air vehicles controlled by biased split-cycle "
    "wingbeats (Oppenheimer, Doman & Sigthorsson, JGCD 2011). Every command writes a report "
    "folder (under reports/ unless --out DIR); flapcli COMMAND --help says what it takes and "
    "writes.",
    epilog="Examples:\n\n\b\n  flapcli derivatives\n  flapcli fly configs/paper_mission.yaml\n"
    "  flapcli sweep configs/sweep_wing.yaml\n  flapcli validate configs/*.yaml\n\n"
    "Shell completion: flapcli --install-completion (or --show-completion to see the script).",
)
argument_types_from_metavars()
coercion_without_pydantic()


@app.command(
    short_help="Control derivatives B_A1, B_A2 at hover, two ways.",
    epilog=example(
        "flapcli derivatives",
        "flapcli derivatives configs/paper_vehicle.yaml --stability --json",
    ),
)
@handle_errors
def derivatives(
    vehicle: VehicleArg = None,
    out: OutOpt = None,
    json_: JsonOpt = False,
    timing: TimingOpt = "realizable",
    stability: StabilityOpt = False,
    force: ForceOpt = False,
    format_: FormatOpt = "png",
) -> None:
    """Control derivatives B_A1, B_A2 at hover, two ways.

    Cycle-averaged control derivatives at hover: B_A1 and B_A2 in closed form beside numerical
    averaging, the hover frequency, hover power, power loading and Reynolds number, the rank
    and the condition numbers of B_A1 (scaled, as flapcli rank computes it, and SI). Writes
    derivatives.csv (both timings), summary.json, B_A1.png and, with --stability,
    stability.csv.
    """
    from .report.derivatives_job import run_derivatives_job

    choice("--timing", timing, Timing)
    formats = formats_option(format_)
    job = run_derivatives_job(
        vehicle or default_vehicle_path(),
        out,
        timing=timing,
        stability=stability,
        force=force,
        formats=formats,
    )
    if json_:
        terminal.echo(terminal.to_json(job.summary))
        return
    terminal.derivatives(
        job.vehicle, job.result, timing, job.power, job.stability, job.scales, job.trim, job.folder
    )


@app.command(
    short_help="What each actuation scheme can control at hover.",
    epilog=example("flapcli rank", "flapcli rank configs/paper_vehicle.yaml --scheme bias --json"),
)
@handle_errors
def rank(
    vehicle: VehicleArg = None,
    scheme: SchemeOpt = "all",
    out: OutOpt = None,
    json_: JsonOpt = False,
    timing: TimingOpt = "realizable",
    rtol: RtolOpt = 1e-8,
    force: ForceOpt = False,
    format_: FormatOpt = "png",
) -> None:
    """What each actuation scheme can control at hover.

    Ranks, singular values and condition numbers (scaled and SI, the definition flapcli
    derivatives shows too), the wrench directions a scheme cannot produce, the open-loop hover
    modes, controllability and the attainable forces and moments. Writes rank.csv,
    summary.json and singular_values.png.
    """
    from .report.rank_job import run_rank_job
    from .schemes import SCHEMES

    choice("--scheme", scheme, Scheme, listing=f"one of {', '.join(SCHEMES)}, all")
    choice("--timing", timing, Timing)
    if not 0 < rtol < 1:
        raise bad_option("--rtol", f"must lie in (0, 1); got {rtol}")
    formats = formats_option(format_)
    path = vehicle or default_vehicle_path()
    job = run_rank_job(path, out, scheme=scheme, timing=timing, rtol=rtol, force=force, formats=formats)
    if json_:
        terminal.echo(terminal.to_json(job.summary))
        return
    terminal.rank(job.vehicle, job.result, timing, rtol, job.folder)


@app.command(
    short_help="Fly a mission: 6-DOF truth model, per-wingbeat control.",
    epilog=example(
        "flapcli fly configs/paper_mission.yaml",
        "flapcli fly configs/hover_short.yaml --json --format png,pdf",
    ),
)
@handle_errors
def fly(
    mission: Annotated[Path, typer.Argument(metavar="MISSION.yaml", help="Mission file.")],
    out: OutOpt = None,
    json_: JsonOpt = False,
    force: ForceOpt = False,
    format_: FlyFormatOpt = "csv,png",
    max_hours: MaxHoursOpt = DEFAULT_MAX_HOURS,
    max_memory: MaxMemoryOpt = DEFAULT_MAX_MEMORY_GB,
) -> None:
    """Fly a mission: 6-DOF truth model, per-wingbeat control.

    A 6-DOF flight with the blade-element truth model, wing oscillators and a controller called
    once per wing cycle (the per-wingbeat controller designed for the vehicle, or open loop).
    Prints the flight in mm, deg and Hz (--json: SI, with out_dir). Writes timeseries.csv,
    controls.csv (or .parquet with --format parquet), summary.json and the figures trajectory,
    position, attitude, controls and wing_forces.
    """
    from .report.figure_worker import start_figure_pool

    # the figure children first, before this process imports numpy: they load matplotlib while
    # it loads the rest (none for ``--format ...,none``; the option is read whole just below)
    processes = figure_processes()
    pool = start_figure_pool(("png",) if "none" not in format_.lower() else (), processes)
    try:
        formats, table_format = fly_formats(format_)
        if not formats and pool is not None:
            pool.cancel()
            pool = None
        from .config import load_mission
        from .report.fly_job import fly_file_job
        from .report.io import plan_output
        from .study.budget import estimate_flight

        m = load_mission(mission)
        check_budget(estimate_flight(m), mission, max_hours, max_memory)
        folder = plan_output(out, "fly", m.name, force=force)
        with stop_on_signals() as stop, terminal.progress("flying", "s", m.duration, quiet=json_) as progress:
            job = fly_file_job(
                m,
                mission,
                folder,
                force=force,
                stop=stop,
                progress=progress,
                formats=formats,
                table_format=table_format,
                figure_pool=pool,
                figure_processes=processes,  # 0: drawn here (no pool), not one child per CPU
            )
    finally:
        if pool is not None:
            pool.cancel()  # nothing when they finished; stopped when the command failed first
    code = terminal.fly(job, m.name, json_, table_format, formats)
    if code:
        raise typer.Exit(code)


@app.command(
    short_help="Metrics over a grid or sample of designs, in parallel.",
    epilog=example(
        "flapcli sweep configs/sweep_wing.yaml",
        "flapcli sweep configs/monte_carlo.yaml --workers 2 --out reports/mc",
        "flapcli sweep configs/monte_carlo.yaml --resume --out reports/mc",
    ),
)
@handle_errors
def sweep(
    spec_file: Annotated[Path, typer.Argument(metavar="SWEEP.yaml", help="Sweep file.")],
    out: OutOpt = None,
    workers: WorkersOpt = None,
    dask: DaskOpt = None,
    resume: ResumeOpt = False,
    force: ForceOpt = False,
    json_: JsonOpt = False,
    format_: FormatOpt = "png",
    max_hours: MaxHoursOpt = DEFAULT_MAX_HOURS,
    max_memory: MaxMemoryOpt = DEFAULT_MAX_MEMORY_GB,
) -> None:
    """Metrics over a grid or sample of designs, in parallel.

    The sweep file's metrics for every design of a grid or a sample (lhs, random, sobol), in
    parallel; each finished design is appended to results.csv as it completes. Then figures
    chosen for the study (the sweep's own metrics, or its plots: list, in the units the file
    used), a table of each metric's smallest and largest design, named by its parameter values,
    and for lhs and random samples statistics.csv (mean, sigma, percentiles, correlations).
    """
    from .config import load_sweep
    from .report.io import plan_output
    from .report.sweep_job import cpu_count, sweep_file_job
    from .study.budget import estimate_sweep

    check_workers(workers)
    check_resume(resume, out, force)
    check_dask(dask, workers is not None, "run")
    formats = formats_option(format_)
    spec = load_sweep(spec_file)
    check_budget(estimate_sweep(spec, workers or cpu_count()), spec_file, max_hours, max_memory)
    folder = plan_output(out, "sweep", spec.name, force=force, resume=resume)
    with stop_on_signals() as stop:
        res = sweep_file_job(
            spec,
            spec_file,
            folder,
            workers=workers or cpu_count(),
            dask=dask,
            resume=resume,
            force=force,
            progress=lambda total: terminal.progress("sweep", "designs", total, quiet=json_),
            stop=stop,
            formats=formats,
            figure_processes=figure_processes(),  # 0: drawn here (the suite's setting)
        )
    code = terminal.sweep(spec, res, json_)
    if code:
        raise typer.Exit(code)


@app.command(
    short_help="The best design within bounds, under constraints.",
    epilog=example(
        "flapcli optimize configs/min_power.yaml",
        "flapcli optimize configs/pareto_power_pitch.yaml --json --format png,svg",
    ),
)
@handle_errors
def optimize(
    spec_file: Annotated[Path, typer.Argument(metavar="OPTIMIZE.yaml", help="Optimisation file.")],
    out: OutOpt = None,
    workers: BatchWorkersOpt = 1,
    dask: DaskEvaluateOpt = None,
    force: ForceOpt = False,
    json_: JsonOpt = False,
    format_: FormatOpt = "png",
    max_hours: MaxHoursOpt = DEFAULT_MAX_HOURS,
    max_memory: MaxMemoryOpt = DEFAULT_MAX_MEMORY_GB,
) -> None:
    """The best design within bounds, under constraints.

    The design that minimises or maximises a metric over bounded dotted parameters, subject to
    constraints on other metrics, or the Pareto front of two. Writes optimum.yaml (a vehicle
    file), history.csv, convergence.csv, summary.json and the convergence, landscape and pareto
    figures.
    """
    from .config import load_optimize
    from .report.io import plan_output
    from .report.optimize_job import run_optimize_job
    from .study.budget import estimate_optimize

    check_workers(workers)
    check_dask(dask, workers != 1, "evaluate")
    formats = formats_option(format_)
    spec = load_optimize(spec_file)
    check_budget(estimate_optimize(spec, workers), spec_file, max_hours, max_memory)
    folder = plan_output(out, "optimize", spec.name, force=force)
    with stop_on_signals() as stop, terminal.progress("optimizing", "designs evaluated", quiet=json_) as bar:
        job = run_optimize_job(
            spec, spec_file, folder, workers, dask, force=force, formats=formats, stop=stop, progress=bar
        )
    code = terminal.optimize(job, json_)
    if code:
        raise typer.Exit(code)


@app.command(
    short_help="Check files without running anything.",
    epilog=example("flapcli validate configs/*.yaml", "flapcli validate my_wing.yaml --kind vehicle"),
)
@handle_errors
def validate(
    files: Annotated[
        list[Path],
        typer.Argument(metavar="FILE.yaml", help="Vehicle, mission, sweep or optimisation files."),
    ],
    kind: KindOpt = None,
) -> None:
    """Check files without running anything.

    Checks vehicle, mission, sweep and optimisation files: every problem, one line each, with
    file, key and line. Exit status 0 when all are valid, 2 when not, 1 when all are valid but
    a warning says a vehicle cannot be flown (a hover frequency outside 10 Hz - 2 kHz, the
    range the controller can be designed for, as a bare `length: 12`, 12 m, gives): `fly`
    would fail in the controller's identification. Other warnings (a unit slip?) leave the
    status 0.
    """
    from .report.validate_job import run_validate_job

    choice("--kind", kind, Kind)
    code = terminal.validated(run_validate_job(files, kind), len(files))
    if code:
        raise typer.Exit(code)


@app.callback()
def main(
    version: Annotated[
        bool,
        typer.Option("--version", "-V", callback=version_callback, is_eager=True, help="Show the version."),
    ] = False,
) -> None:
    """Design studies of flapping-wing MAVs with biased split-cycle wingbeats."""


def run() -> None:
    """The ``flapcli`` console script (and ``python -m flapcli``): :data:`app`, then a quick exit.

    A process that loaded numba spends 0.2-0.4 s tearing the interpreter down after the work is
    done (LLVM and thousands of module objects). Every output is written atomically and closed
    by then, so once the standard streams are flushed the process leaves at once, unless a
    thread is still working or a Dask client may need its shutdown hooks.
    """
    _leave(run_app(app))


if __name__ == "__main__":  # pragma: no cover
    run()
