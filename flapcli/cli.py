"""Command-line interface: thin typer commands that hand off to library functions."""

from __future__ import annotations

import contextlib
import functools
import math
import os
import re
import signal
import sys
from importlib import resources
from pathlib import Path
from typing import Annotated

import typer

from . import __version__
from .study.budget import DEFAULT_MAX_HOURS, DEFAULT_MAX_MEMORY_GB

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


def _argument_types_from_metavars() -> None:
    """typer prints a Python type after every positional argument ('MISSION.yaml <path>'); an
    argument with a metavar (MISSION.yaml, FILE.yaml) says what it takes already."""
    from typer import core

    cls = getattr(core, "TyperArgument", None)
    shown = getattr(cls, "display_type_rich", None)
    if cls is None or shown is None or getattr(shown, "_flapcli", False):
        return

    def display_type_rich(self, ctx):
        return None if self.metavar else shown(self, ctx)

    display_type_rich._flapcli = True  # type: ignore[attr-defined]
    cls.display_type_rich = display_type_rich


_argument_types_from_metavars()

EXIT_RUN_FAILED, EXIT_BAD_INPUT = 1, 2


def default_vehicle_path() -> Path:
    """The shipped paper vehicle (Table 2)."""
    return Path(str(resources.files("flapcli") / "data" / "paper_vehicle.yaml"))


EXIT_INTERRUPTED, EXIT_INTERNAL = 130, 70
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


def _err(msg: str) -> None:
    if msg.startswith("warning:"):
        _WARNINGS_PRINTED[0] += 1
    typer.echo(safe(msg), err=True)


_NUMERIC: dict = {"seen": [], "keys": []}  # numpy's floating-point warnings of this command
_NUMPY_FP = re.compile(r"(overflow|invalid value|divide by zero|underflow) encountered in \w+")
_WARNED_KEY = re.compile(r"^(\S+:\d+: [\w.\[\]]+): ")


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    from .errors import OutsideFolderNote, PlausibilityWarning

    text = str(message)
    if issubclass(category, RuntimeWarning) and _NUMPY_FP.fullmatch(text):
        # numpy's words alone say nothing a user can act on: one line at the end (numeric_note)
        if text not in _NUMERIC["seen"]:
            _NUMERIC["seen"].append(text)
        return
    if text.startswith("Environment variable '") and "could not be parsed" in text:
        text = text.splitlines()[0] + " It is ignored."  # numba's warning carries a traceback
        _err(f"warning: {text}")
        return
    if issubclass(category, PlausibilityWarning) and (m := _WARNED_KEY.match(text)):
        _NUMERIC["keys"].append(m.group(1))
    _err(f"{'note' if issubclass(category, OutsideFolderNote) else 'warning'}: {message}")


def _numeric_note() -> None:
    """The floating-point trouble numpy reported during the command, once, in a user's terms:
    what happened, and which of the inputs warned about are the likely cause."""
    seen, keys = _NUMERIC["seen"], _NUMERIC["keys"]
    if not seen:
        return
    kinds = (("overflowed", "overflow"), ("divided by zero", "divide"), ("gave nan", "invalid"))
    what = [w for w, key in kinds if any(key in x for x in seen)]
    shown = "; ".join(seen[:2]) + (f"; {len(seen) - 2} more" if len(seen) > 2 else "")
    cause = (
        f"the values warned about ({', '.join(keys[:3])}{', ...' if len(keys) > 3 else ''})"
        if keys
        else "the input's numbers"
    )
    _err(
        f"warning: the arithmetic {' and '.join(what) or 'lost precision'} (numpy: {shown}): "
        f"{cause} lie far outside the model's range; results may be inf or nan"
    )
    seen.clear()


def _first_line(exc: BaseException) -> str:
    lines = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {lines[0][:200]}" if lines else type(exc).__name__


def _broken_library(exc: BaseException) -> str | None:
    """The installed library (not flapcli) whose import raised ``exc``, if it did: a broken
    install (a pyarrow built for another numpy, a half-removed package) is the environment's
    fault, not an internal error."""
    tb, found = exc.__traceback__, None
    while tb is not None:  # the innermost module being imported is the one that failed
        frame = tb.tb_frame
        top = str(frame.f_globals.get("__name__", "")).partition(".")[0]
        if frame.f_code.co_name == "<module>" and top and top not in ("flapcli", "__main__"):
            found = top
        tb = tb.tb_next
    return found


def _crash_log(exc: BaseException) -> str:
    """Write the traceback of an unexpected failure to a log file; return its path."""
    import tempfile
    import time
    import traceback

    folder = Path(os.environ.get("FLAPCLI_LOG_DIR") or Path(tempfile.gettempdir()) / "flapcli-logs")
    try:
        folder.mkdir(parents=True, exist_ok=True)
        path = folder / f"crash-{time.strftime('%Y%m%d-%H%M%S')}-{os.getpid()}.log"
        text = f"flapcli {__version__}\nargv: {sys.argv}\n\n" + "".join(traceback.format_exception(exc))
        path.write_text(text)
        return str(path)
    except OSError:
        return "(no log: the log folder is not writable)"


def handle_errors(fn):
    """The error boundary of every command: expected failures become one line each on stderr
    (file and key where there is one): exit 2 for bad input, 1 for a run that failed, 130 for
    an interrupt; anything unexpected is one line pointing at a log file with the traceback,
    exit 70. Plausibility warnings and notes print as ``warning:`` / ``note:`` lines."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        import warnings

        from .config import ConfigError, Problem
        from .errors import OutputError, RunError

        _WARNINGS_PRINTED[0] = 0
        _NUMERIC["seen"], _NUMERIC["keys"] = [], []
        with warnings.catch_warnings():
            warnings.simplefilter("always", UserWarning)
            warnings.showwarning = _show_warning
            try:
                if isinstance(kwargs.get("out"), _EmptyOut):
                    msg = "is empty; give a folder (--out . for the current one)"
                    raise ConfigError([Problem("--out", "", msg)])
                _library_environment()
                try:
                    return fn(*args, **kwargs)
                finally:  # before the error line of a failure, which points at it
                    _numeric_note()
            except (typer.Exit, typer.Abort, SystemExit):
                raise
            except ConfigError as exc:
                for p in exc.problems:
                    _err(f"error: {p}")
                raise typer.Exit(EXIT_BAD_INPUT) from None
            except OutputError as exc:
                _err(f"error: {exc}")
                raise typer.Exit(EXIT_BAD_INPUT) from None
            except RunError as exc:
                _err(f"error: {exc}")
                raise typer.Exit(EXIT_RUN_FAILED) from None
            except KeyboardInterrupt:
                _err("interrupted")
                raise typer.Exit(EXIT_INTERRUPTED) from None
            except OSError as exc:
                where = f"{exc.filename}: " if getattr(exc, "filename", None) else ""
                _err(f"error: {where}{exc.strerror or str(exc) or type(exc).__name__}")
                raise typer.Exit(EXIT_BAD_INPUT) from None
            except (ArithmeticError, ValueError) as exc:
                import numpy as np

                if isinstance(exc, (np.linalg.LinAlgError, ArithmeticError)):
                    see = " (see the warnings above)" if _WARNINGS_PRINTED[0] else ""
                    _err(
                        f"error: the computation failed ({_first_line(exc)}); the vehicle's "
                        f"numbers may lie far outside the model's range{see}"
                    )
                    raise typer.Exit(EXIT_RUN_FAILED) from None
                _err(f"error: internal error ({_first_line(exc)}); traceback in {_crash_log(exc)}")
                raise typer.Exit(EXIT_INTERNAL) from None
            except Exception as exc:  # noqa: BLE001 - the boundary: one line, the rest in a log
                if lib := _broken_library(exc):
                    _err(
                        f"error: the installed library {lib!r} fails to import ({_first_line(exc)}); "
                        f"reinstall it (pip install --force-reinstall {lib}) or uninstall it"
                    )
                    raise typer.Exit(EXIT_BAD_INPUT) from None
                _err(f"error: internal error ({_first_line(exc)}); traceback in {_crash_log(exc)}")
                raise typer.Exit(EXIT_INTERNAL) from None

    return wrapper


@contextlib.contextmanager
def stop_on_signals():
    """Ctrl-C and SIGTERM set a :class:`flapcli.errors.StopFlag` that long loops poll (no
    exception in the middle of a computation or a write); a second one stops at once."""
    from .errors import StopFlag

    flag = StopFlag()

    def handler(signum, frame):
        if flag:
            raise KeyboardInterrupt
        flag.set(signum)

    old = {sig: signal.signal(sig, handler) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield flag
    finally:
        for sig, h in old.items():
            # once stopping, a further signal (Ctrl-C pressed again while the run shuts down)
            # ends the process at once and quietly, never with a KeyboardInterrupt traceback
            signal.signal(sig, _exit_interrupted if flag and _CONSOLE[0] else h)


_CONSOLE = [False]  # set by run(): this process is the flapcli command (not a library user)


def _terminate(signum, frame) -> None:
    raise KeyboardInterrupt


def _exit_interrupted(signum, frame) -> None:
    try:
        sys.stderr.write("interrupted\n")
        sys.stderr.flush()
    finally:
        os._exit(EXIT_INTERRUPTED)


def _console():
    """The terminal's console: its width on a terminal or when ``COLUMNS`` says it, else 150
    (piped output is not wrapped at 80). Markup off: brackets in names stay brackets."""
    from rich.console import Console

    width = None if sys.stdout.isatty() or os.environ.get("COLUMNS", "").isdigit() else 150
    return Console(highlight=False, markup=False, width=width)


def _fold(name: str, width: int) -> str:
    """A column header longer than ``width`` broken after a ``_`` or ``.`` near its middle
    (``attainable_My_Nm`` -> ``attainable_`` / ``My_Nm``), whole otherwise."""
    if len(name) <= width:
        return name
    cuts = [i + 1 for i, ch in enumerate(name[:-1]) if ch in "_."]
    if not cuts:
        return name
    i = min(cuts, key=lambda c: max(c, len(name) - c))
    return f"{name[:i]}\n{name[i:]}"


def _metric_cell(label: str, width: int = 24) -> str:
    """A metric's ``name [unit]`` for a table's first column: a long one with its unit on a
    second line (never a unit cut in two)."""
    if len(label) <= width or " [" not in label:
        return label
    name, unit = label.rsplit(" [", 1)
    return f"{name}\n[{unit}"


def _rate(per_s: float) -> str:
    """``256 designs/s``, ``1 design/s``, or below one a second ``2.8 s per design``."""
    if per_s <= 0:
        return "0 designs/s"
    if per_s < 1:
        return f"{1 / per_s:.2g} s per design"
    return f"{_count(round(per_s), 'design')}/s"


def _count(n: int, noun: str) -> str:
    """``1 design``, ``2 designs``, ``0 designs``."""
    return f"{n} {noun}" if n == 1 else f"{n} {noun}s"


def _table(title: str | None = None, **kw):
    """A compact table (no borders, so that 80 columns hold every number in full); its title is
    printed as a line of its own, wrapped to the terminal, not to the table."""
    from rich.table import Table

    if title:
        _console().print(title)
    return Table(box=None, pad_edge=False, header_style="bold", **kw)


def _print_matrix_table(title: str, B, rows, cols, row_units, col_units, round_off: float = 1e-9) -> None:
    """A matrix with engineering-notation entries; units in the headers: each row's output unit,
    each column's input unit (an entry is d(row)/d(column), its SI prefix in the cell)."""
    from .report.derivatives import format_matrix
    from .report.fmt import INPUT_LABELS

    t = _table(title)
    t.add_column("", no_wrap=True)
    for c, u in zip(cols, col_units, strict=True):
        t.add_column(f"{INPUT_LABELS.get(c, c)}\nper {u}", justify="right", no_wrap=True)
    for r, u, cells in zip(rows, row_units, format_matrix(B, rows, cols, round_off=round_off), strict=True):
        t.add_row(f"{r} [{u}]", *cells[1:])
    _console().print(t)


@contextlib.contextmanager
def _vehicle_run(vehicle: Path | None, out: Path | None, command: str, force: bool, inputs: dict):
    """Load the vehicle (the paper's by default), choose and lock the output folder and start
    the manifest: the shared first steps of ``derivatives`` and ``rank``."""
    from .config import load_vehicle, vehicle_to_dict
    from .report.io import plan_output, run_folder

    path = vehicle or default_vehicle_path()
    veh = load_vehicle(path)
    folder = plan_output(out, command, veh.name, force=force)
    config = {"vehicle": vehicle_to_dict(veh)}
    with run_folder(
        folder, command, config, force=force, inputs={"vehicle": str(path), **inputs}
    ) as manifest:
        yield veh, folder, manifest


def _formats(text: str) -> tuple[str, ...]:
    """``--format`` as a tuple of figure formats (one error line for a bad one)."""
    from .config import ConfigError, Problem
    from .report.io import parse_formats

    try:
        return parse_formats(text)
    except ValueError as exc:
        raise ConfigError([Problem("--format", "", str(exc))]) from None


FIGURE_PROCESSES_ENV = "FLAPCLI_FIGURE_PROCESSES"


def _figure_processes() -> int | None:
    """``$FLAPCLI_FIGURE_PROCESSES``: child processes drawing a flight's figures (0 to 5; 0:
    drawn by flapcli itself, after the tables), or None (unset: one per usable CPU)."""
    from .config import ConfigError, Problem

    text = os.environ.get(FIGURE_PROCESSES_ENV, "").strip()
    if not text:
        return None
    if not (text.isascii() and text.isdigit() and int(text) <= 5):  # '²' is a digit to isdigit
        raise ConfigError(
            [Problem(FIGURE_PROCESSES_ENV, "", f"{text[:20]!r} is not a whole number from 0 to 5")]
        )
    return int(text)


def _library_environment() -> None:
    """Environment variables of flapcli's libraries that would fail inside them (numba raised
    ValueError at its first parallel call on ``NUMBA_NUM_THREADS=0``): refused by name."""
    from .config import ConfigError, Problem

    text = os.environ.get("NUMBA_NUM_THREADS")
    if text is not None and not (text.strip().isascii() and text.strip().isdigit() and int(text) >= 1):
        msg = f"{text[:20]!r} is not a whole number of at least 1 (numba's threads); unset it or fix it"
        raise ConfigError([Problem("NUMBA_NUM_THREADS", "", msg)])


def _fly_formats(text: str) -> tuple[tuple[str, ...], str]:
    """``fly --format`` as (figure formats, table format): ``csv`` or ``parquet`` choose the
    tables' format (default CSV), ``png``, ``pdf``, ``svg`` the figures' (default PNG), ``none``
    no figures."""
    from .config import ConfigError, Problem
    from .report.tables import TABLE_FORMATS, parquet_available

    parts = [p.strip().lower().lstrip(".") for p in (text or "").split(",") if p.strip()]
    tables = [p for p in parts if p in TABLE_FORMATS]
    if len(set(tables)) > 1:
        raise ConfigError([Problem("--format", "", "choose one table format: csv or parquet")])
    if "parquet" in tables and not parquet_available():
        raise ConfigError([Problem("--format", "", "parquet needs pyarrow: pip install 'flapcli[parquet]'")])
    from .report.io import FIGURE_FORMATS

    for p in parts:
        if p not in TABLE_FORMATS and p not in FIGURE_FORMATS and p != "none":
            msg = f"{p[:20]!r}: use csv or parquet and png, pdf, svg or none (comma-separated)"
            raise ConfigError([Problem("--format", "", msg)])
    figures = tuple(dict.fromkeys(p for p in parts if p in FIGURE_FORMATS))
    if "none" in parts:
        if figures:
            raise ConfigError([Problem("--format", "", "'none' (no figures) with a figure format")])
        return (), (tables[0] if tables else "csv")
    figures = figures or ("png",)
    return figures, (tables[0] if tables else "csv")


VehicleArg = Annotated[
    Path | None,
    typer.Argument(metavar="VEHICLE.yaml", help="Vehicle file (default: the paper's Table 2 vehicle)."),
]


class _EmptyOut(type(Path())):  # type: ignore[misc]
    """``--out ''``: refused by the command's error boundary, in one line naming --out."""


def _out_path(text: str) -> Path:
    """``--out`` as given: an empty value is refused (it used to mean the current folder)."""
    if not text.strip():
        return _EmptyOut(".")
    return Path(text)


OutOpt = Annotated[
    Path | None,
    typer.Option(
        "--out",
        metavar="DIR",
        parser=_out_path,
        help="Output folder (default: a new folder under reports/).",
    ),
]
JsonOpt = Annotated[bool, typer.Option("--json", help="Print one JSON object to stdout (SI units).")]
ForceOpt = Annotated[
    bool, typer.Option("--force", help="Overwrite an --out folder that holds this command's earlier run.")
]
MaxHoursOpt = Annotated[
    float,
    typer.Option(
        "--max-hours",
        metavar="H",
        min=0.0,
        help="Refuse to start when the run is estimated to take longer (docs/guides/limits.md).",
    ),
]
MaxMemoryOpt = Annotated[
    float,
    typer.Option(
        "--max-memory",
        metavar="GB",
        min=0.0,
        help="Refuse to start when the run is estimated to need more memory (docs/guides/limits.md).",
    ),
]


def _check_budget(estimate, file: Path, max_hours: float, max_memory: float) -> None:
    """Refuse (exit 2, nothing written) a run whose estimate is past --max-hours/--max-memory."""
    from .config import ConfigError, Problem
    from .study.budget import over_budget

    for option, value in (("--max-hours", max_hours), ("--max-memory", max_memory)):
        if not math.isfinite(value):
            raise ConfigError([Problem(option, "", f"must be a finite number, got {value}")])
    problem = over_budget(estimate, max_hours, max_memory)
    if problem:
        raise ConfigError([Problem(str(file), "", problem)])


FormatOpt = Annotated[
    str,
    typer.Option(
        "--format", metavar="png,pdf,svg", help="Figure formats, comma-separated (each figure once in each)."
    ),
]
TimingOpt = Annotated[
    str,
    typer.Option(
        metavar="realizable|paper",
        help="Bias timing: realizable (Sec. II, what the simulator flies) or paper (Sec. VI, the "
        "printed derivatives).",
    ),
]


def _example(*lines: str) -> str:
    """An epilog of example command lines, kept as they are (click's \\b: no re-wrapping)."""
    return "Examples:\n\n\b\n" + "\n".join(f"  {x}" for x in lines)


@app.command(
    short_help="Control derivatives B_A1, B_A2 at hover, two ways.",
    epilog=_example(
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
    stability: Annotated[
        bool,
        typer.Option("--stability", help="Also the truth model's stability derivatives at hover."),
    ] = False,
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
    from .averaging import INPUT_UNITS, INPUTS, PREV_INPUTS, TIMINGS, control_derivatives
    from .config import ConfigError, Problem
    from .report.derivatives import condition_numbers_of, derivatives_summary, write_derivatives
    from .report.io import to_json

    if timing not in TIMINGS:
        choices = " or ".join(sorted(TIMINGS, reverse=True))
        raise ConfigError([Problem("--timing", "", f"must be {choices}; got {timing!r}")])
    formats = _formats(format_)
    import time

    with _vehicle_run(vehicle, out, "derivatives", force, {"timing": timing}) as (veh, folder, manifest):
        t0 = time.time()
        res = control_derivatives(veh)
        from .power import hover_power_report

        power = hover_power_report(veh)
        stab = None
        if stability:
            from .stability import stability_derivatives

            stab = stability_derivatives(veh)
        from .analysis import input_output_scales

        scales = input_output_scales(veh)
        from .control.trim import hover_trim

        trim = hover_trim(veh)
        manifest.data["timings_s"]["compute"] = time.time() - t0
        write_derivatives(folder, res, timing, stab, scales, power, formats, veh, trim)
        manifest.finish("complete")
    if json_:
        typer.echo(to_json(derivatives_summary(res, timing, stab, power, scales, veh, trim)))
        return
    rank, sv = res.rank(timing)
    cond_scaled, cond_si = condition_numbers_of(res, timing, scales)
    other = "paper" if timing == "realizable" else "realizable"
    con = _console()
    con.print(
        f"{safe(veh.name)}: hover frequency {res.hover_frequency_hz:.2f} Hz (omega0 = {res.omega0:.2f} rad/s)"
    )
    con.print(f"planform: IA = {res.IA:.4e} m^4, ycp = {res.ycp * 1e3:.4f} mm, xcp = {res.xcp * 1e3:.5f} mm")
    con.print(f"lift and drag constants kL = {res.kL:.5e}, kD = {res.kD:.5e} N s^2/rad^2")
    if not veh.symmetric:
        from .aero.quasi_steady import QuasiSteadyConstants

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
    from .aero.quasi_steady import WRENCH_NAMES, WRENCH_UNITS
    from .report.fmt import PREFIX_LEGEND

    _print_matrix_table(
        f"B_A1 = dG/du, {timing} timing (closed form)",
        res.B_A1[timing]["closed_form"],
        WRENCH_NAMES,
        INPUTS,
        WRENCH_UNITS,
        [INPUT_UNITS[i] for i in INPUTS],
    )
    _print_matrix_table(
        f"B_A2 = dG/d(eta_prev), {timing} timing",
        res.B_A2[timing]["closed_form"],
        WRENCH_NAMES,
        PREV_INPUTS,
        WRENCH_UNITS,
        [INPUT_UNITS[i] for i in PREV_INPUTS],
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
        _print_matrix_table(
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


SCHEME_CHOICES = "bias|sccpfm|bobweight|all"


@app.command(
    short_help="What each actuation scheme can control at hover.",
    epilog=_example("flapcli rank", "flapcli rank configs/paper_vehicle.yaml --scheme bias --json"),
)
@handle_errors
def rank(
    vehicle: VehicleArg = None,
    scheme: Annotated[str, typer.Option(metavar=SCHEME_CHOICES, help="Actuation scheme(s).")] = "all",
    out: OutOpt = None,
    json_: JsonOpt = False,
    timing: TimingOpt = "realizable",
    rtol: Annotated[
        float,
        typer.Option(
            metavar="FRACTION",
            help="Rank tolerance relative to the largest singular value (scaled matrices).",
        ),
    ] = 1e-8,
    force: ForceOpt = False,
    format_: FormatOpt = "png",
) -> None:
    """What each actuation scheme can control at hover.

    Ranks, singular values and condition numbers (scaled and SI, the definition flapcli
    derivatives shows too), the wrench directions a scheme cannot produce, the open-loop hover
    modes, controllability and the attainable forces and moments. Writes rank.csv,
    summary.json and singular_values.png.
    """
    from .analysis import SCHEMES, rank_analysis
    from .config import ConfigError, Problem
    from .report.io import to_json
    from .report.rank import write_rank

    if scheme not in (*SCHEMES, "all"):
        raise ConfigError(
            [Problem("--scheme", "", f"must be one of {', '.join(SCHEMES)}, all; got {scheme!r}")]
        )
    if timing not in ("paper", "realizable"):
        raise ConfigError([Problem("--timing", "", f"must be realizable or paper; got {timing!r}")])
    if not 0 < rtol < 1:
        raise ConfigError([Problem("--rtol", "", f"must lie in (0, 1); got {rtol}")])
    formats = _formats(format_)
    inputs = {"scheme": scheme, "timing": timing, "rtol": rtol}
    with _vehicle_run(vehicle, out, "rank", force, inputs) as (veh, folder, manifest):
        schemes = tuple(SCHEMES) if scheme == "all" else (scheme,)
        res = rank_analysis(veh, schemes, rtol=rtol, timing=timing)
        summary = write_rank(folder, res, formats)
        manifest.finish("complete")
    if json_:
        typer.echo(to_json(summary))
        return
    from .aero.quasi_steady import WRENCH_NAMES, WRENCH_UNITS
    from .report.fmt import INPUT_LABELS, eng_prefix

    con = _console()
    t = _table(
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
    t2 = _table("Attainable wrench increments about hover (pseudoinverse allocation)")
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


def _fly_lines(res, summary: dict) -> list[str]:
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
        parts.append(f"limit-cycle ratio {cs['limit_cycle_ratio']:.2g}")
    lines.append("wingbeats: " + ", ".join(parts))
    shown |= {"trim_frequency_hz", "mean_frequency_hz", "max_abs_bias_deg", "saturated_fraction"}
    shown |= {"limit_cycle_ratio"}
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


@app.command(
    short_help="Fly a mission: 6-DOF truth model, per-wingbeat control.",
    epilog=_example(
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
    format_: Annotated[
        str,
        typer.Option(
            "--format",
            metavar="csv|parquet,png,pdf,svg",
            help="Table format (csv or parquet) and figure formats (or none), comma-separated.",
        ),
    ] = "csv,png",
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
    from .config import load_mission, mission_to_dict
    from .procs import start_numba_without_scipy
    from .report.fly_job import run_fly_job
    from .report.io import plan_output, to_json

    formats, table_format = _fly_formats(format_)
    figure_processes = _figure_processes()
    m = load_mission(mission)
    from .study.budget import estimate_flight

    _check_budget(estimate_flight(m), mission, max_hours, max_memory)
    start_numba_without_scipy()
    folder = plan_output(out, "fly", m.name, force=force)
    inputs = {
        "mission": str(mission),
        "vehicle": m.vehicle_source,
        "vehicle_path_escapes": m.vehicle_path_escapes,
    }
    notes = []
    if m.vehicle_path_escapes:
        notes.append(f"vehicle file {m.vehicle_source} lies outside the mission's folder ('..' or a symlink)")
    with stop_on_signals() as stop, _flight_progress(m.duration, quiet=json_) as progress:
        job = run_fly_job(
            m,
            mission_to_dict(m),
            inputs,
            folder,
            force=force,
            stop=stop,
            progress=progress,
            notes=notes,
            formats=formats,
            table_format=table_format,
            figure_processes=figure_processes,
        )
    if job.status == "not_started":
        _err(f"interrupted before the flight began; nothing flown ({folder})")
        raise typer.Exit(EXIT_INTERRUPTED)
    res, summary = job.result, job.summary
    for w in res.warnings:
        _err(f"warning: {w}")
    if json_:
        typer.echo(to_json(summary))
    else:
        con = _console()
        lines = _fly_lines(res, summary)
        con.print(f"{safe(m.name)}: {lines[0]}")
        for line in lines[1:]:
            con.print(line)
        from .report.flight import flight_output_names

        con.print(f"wrote {safe(folder)}/: {flight_output_names(table_format, formats)}")
    if res.status == "diverged":
        _err(f"error: flight diverged: {res.reason}; partial history written to {folder}")
        raise typer.Exit(EXIT_RUN_FAILED)
    if res.status == "interrupted":
        _err(f"interrupted: {res.reason}; partial history written to {folder}")
        raise typer.Exit(EXIT_INTERRUPTED)
    if job.stop_while_writing:
        _err(f"interrupted while writing the finished flight; every output was completed in {folder}")
        raise typer.Exit(EXIT_INTERRUPTED)


@contextlib.contextmanager
def _flight_progress(total: float, quiet: bool):
    """A progress bar of simulated seconds on a terminal; yields the update callback."""
    from rich.console import Console
    from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

    cols = (
        TextColumn("flying"),
        BarColumn(),
        TextColumn("{task.completed:.2f}/{task.total:.2f} s"),
        TimeRemainingColumn(),
    )
    with Progress(
        *cols, transient=True, disable=quiet or not sys.stderr.isatty(), console=Console(stderr=True)
    ) as prog:
        task = prog.add_task("fly", total=total)
        yield lambda t: prog.update(task, completed=t)


@app.command(
    short_help="Metrics over a grid or sample of designs, in parallel.",
    epilog=_example(
        "flapcli sweep configs/sweep_wing.yaml",
        "flapcli sweep configs/monte_carlo.yaml --workers 2 --out reports/mc",
        "flapcli sweep configs/monte_carlo.yaml --resume --out reports/mc",
    ),
)
@handle_errors
def sweep(
    spec_file: Annotated[Path, typer.Argument(metavar="SWEEP.yaml", help="Sweep file.")],
    out: OutOpt = None,
    workers: Annotated[
        int | None, typer.Option(metavar="N", help="Local worker processes (default: all cores).")
    ] = None,
    dask: Annotated[
        str | None,
        typer.Option("--dask", metavar="tcp://HOST:PORT", help="A Dask scheduler to run on instead."),
    ] = None,
    resume: Annotated[
        bool, typer.Option("--resume", help="Skip the designs already in --out's results.csv.")
    ] = False,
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
    from .config import ConfigError, Problem, load_sweep, sweep_to_dict
    from .errors import RunError
    from .report.io import plan_output, to_json
    from .report.sweep_job import SweepMismatch, cpu_count, run_sweep_job

    max_workers = 4 * cpu_count()
    if workers is not None and not 1 <= workers <= max_workers:
        raise ConfigError(
            [
                Problem(
                    "--workers",
                    "",
                    f"must lie between 1 and {max_workers} (4 x the cores), got {workers}"[:160],
                )
            ]
        )
    if resume and out is None:
        raise ConfigError([Problem("--resume", "", "needs --out (the folder to resume)")])
    if resume and force:
        msg = "contradicts --force (--resume continues the run in --out, --force starts it again)"
        raise ConfigError([Problem("--resume", "", msg)])
    if dask is not None:
        from .study.sweep import dask_address_problem

        if problem := dask_address_problem(dask):
            raise ConfigError([Problem("--dask", "", problem)])
        if workers is not None:
            msg = "contradicts --dask (the Dask cluster's workers run the designs)"
            raise ConfigError([Problem("--workers", "", msg)])
    formats = _formats(format_)
    spec = load_sweep(spec_file)
    from .study.budget import estimate_sweep

    _check_budget(estimate_sweep(spec, workers or cpu_count()), spec_file, max_hours, max_memory)
    folder = plan_output(out, "sweep", spec.name, force=force, resume=resume)
    try:
        with stop_on_signals() as stop:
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
                stop=stop,
                formats=formats,
            )
    except SweepMismatch as exc:
        raise ConfigError([Problem(str(spec_file), "", str(exc))]) from None
    if res.status == "interrupted":
        _err(
            f"interrupted: {res.evaluated} of {res.pending} designs finished this run are in "
            f"{res.results}; rerun with --resume --out {folder} to continue"
        )
        raise typer.Exit(EXIT_INTERRUPTED)
    summary = res.summary
    if res.all_invalid is not None:  # a study of nothing: the sample or grid is wrong
        raise RunError(
            f"{spec_file}: every one of the {summary['designs']} designs is invalid (the first: "
            f"{res.all_invalid}); check the parameters' ranges (rows in {res.results})"[:400]
        )
    if json_:
        typer.echo(to_json(summary))
        return
    from .report.sweep import extremes_rows, parameter_display, statistics_rows

    con = _console()
    tally = ", ".join(f"{v} {k}" for k, v in summary["status_counts"].items())
    con.print(
        f"{safe(spec.name)}: {summary['designs']} designs ({tally}); {res.evaluated} "
        f"evaluated in {summary['elapsed_s']:.2f} s "
        f"({_rate(summary['designs_per_second'] or 0)})"
    )
    plotted = summary["plotted_metrics"]
    order = ", ".join(
        f"{p.path}" + (f" [{parameter_display(p)[1]}]" if parameter_display(p)[1] else "")
        for p in spec.parameters
    )
    if "statistics" in summary:
        import pandas as pd

        stats = pd.DataFrame(summary["statistics"])
        t = _table(f"statistics over the {summary['status_counts'].get('ok', 0)} designs with status ok")
        for c in ("metric", "mean", "sigma", "5 %", "50 %", "95 %"):
            t.add_column(c, justify="left" if c == "metric" else "right", no_wrap=True)
        for metric, *row in statistics_rows(spec, stats, plotted):
            t.add_row(_metric_cell(metric), *row)
        con.print(t)
        con.print("(every metric, with its correlation with each parameter, in statistics.csv)")
    con.print("smallest and largest value of each metric (status ok); designs named by")
    t = _table(f"  {safe(order)}")
    for c in ("metric", "", "value", "at"):  # one line per extreme: no value wraps at 80 columns
        t.add_column(c, justify="right" if c == "value" else "left", no_wrap=c != "metric")
    for metric, lo, at_lo, hi, at_hi in extremes_rows(spec, summary, plotted):
        first, _, second = _metric_cell(metric).partition("\n")  # a long unit beside max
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
        from .report.sensitivity import BAR_METRICS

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


@app.command(
    short_help="The best design within bounds, under constraints.",
    epilog=_example(
        "flapcli optimize configs/min_power.yaml",
        "flapcli optimize configs/pareto_power_pitch.yaml --json --format png,svg",
    ),
)
@handle_errors
def optimize(
    spec_file: Annotated[Path, typer.Argument(metavar="OPTIMIZE.yaml", help="Optimisation file.")],
    out: OutOpt = None,
    workers: Annotated[
        int,
        typer.Option(
            metavar="N",
            help="Processes each batch of designs is split over (1: this process; pays with flights).",
        ),
    ] = 1,
    dask: Annotated[
        str | None,
        typer.Option("--dask", metavar="tcp://HOST:PORT", help="A Dask scheduler to evaluate on instead."),
    ] = None,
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
    import time

    from .config import ConfigError, Problem, load_optimize, optimize_to_dict
    from .report.io import plan_output, run_folder, to_json
    from .report.optimize import (
        display_rows,
        no_effect_warnings,
        pareto_rows,
        start_lines,
        write_optimize_report,
    )
    from .report.sweep_job import cpu_count
    from .study.optimize import optimize as solve

    max_workers = 4 * cpu_count()
    if not 1 <= workers <= max_workers:
        raise ConfigError(
            [Problem("--workers", "", f"must lie between 1 and {max_workers} (4 x the cores), got {workers}")]
        )
    if dask is not None:
        from .study.sweep import dask_address_problem

        if problem := dask_address_problem(dask):
            raise ConfigError([Problem("--dask", "", problem)])
        if workers != 1:
            msg = "contradicts --dask (the Dask cluster's workers evaluate the designs)"
            raise ConfigError([Problem("--workers", "", msg)])
    formats = _formats(format_)
    spec = load_optimize(spec_file)
    from .study.budget import estimate_optimize

    _check_budget(estimate_optimize(spec, workers), spec_file, max_hours, max_memory)
    folder = plan_output(out, "optimize", spec.name, force=force)
    inputs = {"optimize": str(spec_file), "workers": workers, **({"dask": dask} if dask else {})}
    try:
        with (
            stop_on_signals() as stop,
            run_folder(
                folder,
                "optimize",
                optimize_to_dict(spec),
                force=force,
                seeds={"optimize": spec.seed},
                inputs=inputs,
            ) as manifest,
            _count_progress("optimizing", "designs evaluated", json_) as bar,
        ):

            def update(n: int) -> None:  # after every batch: the place to honour a stop request
                bar(n)
                if stop:
                    raise KeyboardInterrupt

            t0 = time.time()
            result = solve(spec, workers=workers, progress=update, dask_address=dask)
            manifest.data["timings_s"]["optimize"] = time.time() - t0
            names = write_optimize_report(folder, result, formats=formats)
            manifest.data.update(
                optimize_status=result.status, method=result.method, evaluations=result.evaluations
            )
            manifest.finish("complete" if result.feasible else result.status)
    except KeyboardInterrupt:
        _err(f"interrupted: the optimisation did not finish and wrote no results ({folder}/manifest.json)")
        raise typer.Exit(EXIT_INTERRUPTED) from None
    if json_:
        data = {**result.to_dict(), "name": spec.name, "method": result.method, "message": result.message}
        if result.pareto is not None:
            data["pareto"] = list(result.pareto.points)
        typer.echo(to_json(data))
    else:
        con = _console()
        con.print(
            f"{safe(spec.name)}: {result.status} ({result.method}, "
            f"{_count(result.evaluations, 'design')} evaluated, "
            f"{_count(len(result.convergence), 'iteration')}): {result.message}"
        )
        t = _table()  # the one table style of every command (no box, names in full)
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
            t2 = _table("Pareto front (epsilon constraint)")
            for k, c in enumerate(head):  # a long name over two lines, never cut short
                width = max([len(r[k]) for r in body] + [4])
                t2.add_column(_fold(c, width), justify="right", no_wrap=True)
            for row in body:
                t2.add_row(*row)
            con.print(t2)
        con.print(f"wrote {safe(folder)}/{', '.join(names)}")
    for w in no_effect_warnings(result):
        _err(f"warning: {spec.name}: {w}")
    if not result.feasible:
        where = f"; the least-violating design is in {folder}/optimum.yaml" if "optimum.yaml" in names else ""
        _err(f"error: {spec.name}: {result.status}: {result.message}{where}")
        raise typer.Exit(EXIT_RUN_FAILED)
    if result.status == "not_converged":
        _err(f"warning: {spec.name}: {result.message}")


@contextlib.contextmanager
def _count_progress(label: str, unit: str, quiet: bool):
    """A rich spinner with a running count and the elapsed time (on a terminal); yields the
    update callback."""
    from rich.console import Console
    from rich.progress import Progress, SpinnerColumn, TextColumn, TimeElapsedColumn

    with Progress(
        SpinnerColumn(),
        TextColumn(label),
        TextColumn("{task.completed} " + unit),
        TimeElapsedColumn(),
        console=Console(stderr=True),
        disable=quiet or not sys.stderr.isatty(),
        transient=True,
    ) as prog:
        task = prog.add_task(label, total=None)
        yield lambda n: prog.update(task, completed=n)


@app.command(
    short_help="Check files without running anything.",
    epilog=_example("flapcli validate configs/*.yaml", "flapcli validate my_wing.yaml --kind vehicle"),
)
@handle_errors
def validate(
    files: Annotated[
        list[Path],
        typer.Argument(metavar="FILE.yaml", help="Vehicle, mission, sweep or optimisation files."),
    ],
    kind: Annotated[
        str | None,
        typer.Option(
            metavar="vehicle|mission|sweep|optimize", help="The files' kind (default: from the keys)."
        ),
    ] = None,
) -> None:
    """Check files without running anything.

    Checks vehicle, mission, sweep and optimisation files: every problem, one line each, with
    file, key and line. Exit status 0 when all are valid, 2 when not, 1 when all are valid but
    a warning says a vehicle cannot be flown (a hover frequency outside 10 Hz - 2 kHz, the
    range the controller can be designed for, as a bare `length: 12`, 12 m, gives): `fly`
    would fail in the controller's identification. Other warnings (a unit slip?) leave the
    status 0.
    """
    import warnings

    from .config import validate_file
    from .config.files import FILE_KINDS
    from .errors import UnflyableWarning

    if kind is not None and kind not in FILE_KINDS:
        _err(f"error: --kind: must be vehicle, mission, sweep or optimize; got {kind!r}")
        raise typer.Exit(EXIT_BAD_INPUT)
    bad = unflyable = 0
    for f in files:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", UserWarning)
            k, problems = validate_file(f, kind)
        for w in caught:  # printed as every command prints them, and counted
            warnings.showwarning(w.message, w.category, w.filename, w.lineno)
        if problems:
            bad += 1
            for p in problems:
                _err(f"error: {p}")
        elif any(issubclass(w.category, UnflyableWarning) for w in caught):
            unflyable += 1
            typer.echo(safe(f"cannot be flown: {f} ({k})"))
        else:
            typer.echo(safe(f"ok: {f} ({k})"))
    if bad:
        _err(f"{bad} of {len(files)} file(s) invalid")
        raise typer.Exit(EXIT_BAD_INPUT)
    if unflyable:
        n = f"{unflyable} of {len(files)} file(s)"
        _err(f"error: {n} valid, but a vehicle cannot be flown (see the warnings)")
        raise typer.Exit(EXIT_RUN_FAILED)


def version_callback(value: bool):
    if value:
        typer.echo(f"flapcli {__version__}")
        raise typer.Exit()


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
    from .procs import drop_working_folder_from_path

    # run no code from the folder flapcli is started in (a json.py, numpy.py lying there): not
    # in this process (python -m puts the folder first), nor in any Python child it starts
    drop_working_folder_from_path()
    os.environ["PYTHONSAFEPATH"] = "1"
    _CONSOLE[0] = True
    # SIGTERM before a command's own handler (loading its files) stops it as Ctrl-C does
    signal.signal(signal.SIGTERM, _terminate)
    try:
        app(prog_name="flapcli")
        code: int = 0
    except KeyboardInterrupt:  # a Ctrl-C outside a command's error boundary (startup, exit)
        sys.stderr.write("interrupted\n")
        code = EXIT_INTERRUPTED
    except SystemExit as exc:
        if exc.code is None or isinstance(exc.code, int):
            code = exc.code or 0
        else:
            sys.stderr.write(f"{exc.code}\n")
            code = 1
    _leave(code)


def _leave(code: int) -> None:
    import threading

    busy = any(
        t.is_alive() and not t.daemon for t in threading.enumerate() if t is not threading.main_thread()
    )
    if "numba" not in sys.modules or "distributed" in sys.modules or busy:
        sys.exit(code)
    try:
        sys.stdout.flush()
        sys.stderr.flush()
    except (OSError, ValueError):  # a closed or broken pipe: let the interpreter say so
        sys.exit(code)
    if "logging" in sys.modules:
        import logging

        logging.shutdown()
    os._exit(code)


if __name__ == "__main__":  # pragma: no cover
    run()
