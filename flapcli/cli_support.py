"""What the commands share: the error boundary, stop on signals, the console script's start
and exit, and the options with their checks (each option is checked once, here, with one line
naming it: exit status 2 at the boundary, nothing written).

Choices are :class:`enum.Enum` types (one list of values, shown in ``--help``). They are parsed
as text and checked by :func:`choice`, so that a bad value gets the same one-line error as every
other bad input (click's own choice error prints a usage block).
"""

from __future__ import annotations

import contextlib
import enum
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
from .errors import EXIT_BAD_INPUT, EXIT_INTERNAL, EXIT_INTERRUPTED, EXIT_RUN_FAILED
from .report import terminal

# --------------------------------------------------------------------------- the error boundary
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
        terminal.err(f"warning: {text}")
        return
    if issubclass(category, PlausibilityWarning) and (m := _WARNED_KEY.match(text)):
        _NUMERIC["keys"].append(m.group(1))
    terminal.err(f"{'note' if issubclass(category, OutsideFolderNote) else 'warning'}: {message}")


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
    terminal.err(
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


def _fail(message: str, code: int) -> typer.Exit:
    """Print ``message`` (one line on stderr); the exit with ``code``, to raise."""
    terminal.err(message)
    return typer.Exit(code)


def _unexpected(exc: BaseException) -> typer.Exit:
    """An internal error: one line, the traceback in a log file (exit 70)."""
    return _fail(f"error: internal error ({_first_line(exc)}); traceback in {_crash_log(exc)}", EXIT_INTERNAL)


def _config_error() -> type:
    """:class:`flapcli.config.ConfigError`, imported when asked (flapcli.config loads numpy)."""
    from .config import ConfigError

    return ConfigError


def handle_errors(fn):
    """The error boundary of every command: expected failures become one line each on stderr
    (file and key where there is one): exit 2 for bad input, 1 for a run that failed, 130 for
    an interrupt; anything unexpected is one line pointing at a log file with the traceback,
    exit 70. Plausibility warnings and notes print as ``warning:`` / ``note:`` lines."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        import warnings

        from .errors import OutputError, RunError

        terminal.reset_warnings()
        _NUMERIC["seen"], _NUMERIC["keys"] = [], []
        with warnings.catch_warnings():
            warnings.simplefilter("always", UserWarning)
            warnings.showwarning = _show_warning
            try:
                if isinstance(kwargs.get("out"), _EmptyOut):
                    raise bad_option("--out", "is empty; give a folder (--out . for the current one)")
                _library_environment()
                try:
                    return fn(*args, **kwargs)
                finally:  # before the error line of a failure, which points at it
                    _numeric_note()
            except (typer.Exit, typer.Abort, SystemExit):
                raise
            except _config_error() as exc:  # (imported when a failure comes: fly starts first)
                for p in exc.problems:
                    terminal.err(f"error: {p}")
                raise typer.Exit(EXIT_BAD_INPUT) from None
            except OutputError as exc:
                raise _fail(f"error: {exc}", EXIT_BAD_INPUT) from None
            except RunError as exc:
                raise _fail(f"error: {exc}", EXIT_RUN_FAILED) from None
            except KeyboardInterrupt:
                raise _fail("interrupted", EXIT_INTERRUPTED) from None
            except OSError as exc:
                where = f"{exc.filename}: " if getattr(exc, "filename", None) else ""
                message = exc.strerror or str(exc) or type(exc).__name__
                raise _fail(f"error: {where}{message}", EXIT_BAD_INPUT) from None
            except (ArithmeticError, ValueError) as exc:
                import numpy as np

                if not isinstance(exc, (np.linalg.LinAlgError, ArithmeticError)):
                    raise _unexpected(exc) from None
                see = " (see the warnings above)" if terminal.warnings_printed() else ""
                message = f"the vehicle's numbers may lie far outside the model's range{see}"
                raise _fail(
                    f"error: the computation failed ({_first_line(exc)}); {message}", EXIT_RUN_FAILED
                ) from None
            except Exception as exc:  # noqa: BLE001 - the boundary: one line, the rest in a log
                if lib := _broken_library(exc):
                    fix = f"reinstall it (pip install --force-reinstall {lib}) or uninstall it"
                    message = f"the installed library {lib!r} fails to import ({_first_line(exc)}); {fix}"
                    raise _fail(f"error: {message}", EXIT_BAD_INPUT) from None
                raise _unexpected(exc) from None

    return wrapper


# --------------------------------------------------------------------------- signals
_CONSOLE = [False]  # set by run_app(): this process is the flapcli command (not a library user)


def _terminate(signum, frame) -> None:
    raise KeyboardInterrupt


def _exit_interrupted(signum, frame) -> None:
    try:
        sys.stderr.write("interrupted\n")
        sys.stderr.flush()
    finally:
        os._exit(EXIT_INTERRUPTED)


@contextlib.contextmanager
def stop_on_signals():
    """Ctrl-C and SIGTERM set a :class:`flapcli.errors.StopFlag` that long loops poll (no
    exception in the middle of a computation or a write); a second one stops at once."""
    from .errors import StopFlag, stop_may_raise

    flag = StopFlag()

    def handler(signum, frame):
        if flag:
            raise KeyboardInterrupt
        flag.set(signum)
        if stop_may_raise():  # a controller design, which writes nothing: stop it where it is
            raise KeyboardInterrupt

    old = {sig: signal.signal(sig, handler) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield flag
    finally:
        for sig, h in old.items():
            # once stopping, a further signal (Ctrl-C pressed again while the run shuts down)
            # ends the process at once and quietly, never with a KeyboardInterrupt traceback
            signal.signal(sig, _exit_interrupted if flag and _CONSOLE[0] else h)


# --------------------------------------------------------------------------- the console script
def argument_types_from_metavars() -> None:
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


def coercion_without_pydantic() -> None:
    """typer 0.29 coerces every parameter's value through a pydantic ``TypeAdapter``; importing
    pydantic and building the adapters is 0.1 s of every command's start-up, for values that
    need no conversion (the defaults, a string for a ``str`` option) or typer's own (a path).
    Here those values take a quick route that gives what the adapter gives: a value already of
    its option's type (a number within the option's bounds), a ``str`` for a ``str`` option,
    a non-empty string for a path (made the path, then typer's own path checks), an option's
    parser applied (its error left to the adapter). Any other value (a number typed on the
    command line, a choice, a list) goes to typer's adapter, built when first needed."""
    try:  # typer's private modules: another typer (older, newer) simply keeps its own route
        from typer import _coercion, core
        from typer._param_types import coerce_cli_path, lenient_issubclass, routes_to_path
        from typer._typing import is_number_type
    except ImportError:
        return
    build = getattr(core, "build_runtime_param", None)
    base = getattr(_coercion, "RuntimeParam", None)
    if build is None or base is None or getattr(build, "_flapcli", False):
        return
    from dataclasses import dataclass, field
    from typing import Any, get_origin

    @dataclass(frozen=True)
    class Quick(base):  # type: ignore[misc, valid-type]
        descriptor: Any = None
        full: list = field(default_factory=list)  # typer's own, built when first needed

        def _quick(self, value, param, ctx):
            info, ann = self.parameter_info, self.annotation
            if info.parser is not None:
                return info.parser(value)
            if get_origin(ann) is not None or getattr(info, "click_type", None) is not None:
                raise LookupError
            if ann is str and type(value) is str:
                return value
            if is_number_type(ann) and type(value) is ann and not getattr(info, "clamp", False):
                lo, hi = info.min, info.max
                if (lo is None or value >= lo) and (hi is None or value <= hi):
                    return value
                raise LookupError
            if routes_to_path(ann, info) and isinstance(value, str) and value:
                kind = info.path_type or ann
                if lenient_issubclass(kind, Path):
                    return coerce_cli_path(kind(value), info, path_type=kind, param=param, ctx=ctx)
            raise LookupError

        def _coerce_value(self, value, param, ctx):
            if self.descriptor.file_annotation is None:
                try:
                    return self._quick(value, param, ctx)
                except LookupError:
                    pass
                except (ValueError, TypeError, AssertionError):
                    pass  # (typer's adapter raises it as its usage error)
            if not self.full:
                self.full.append(build(self.descriptor))
            return self.full[0]._coerce_value(value, param=param, ctx=ctx)

    def quick(descriptor):
        return Quick(
            parameter_info=descriptor.parameter_info, annotation=descriptor.annotation, descriptor=descriptor
        )

    quick._flapcli = True  # type: ignore[attr-defined]
    core.build_runtime_param = quick


def version_callback(value: bool):
    if value:
        typer.echo(f"flapcli {__version__}")
        raise typer.Exit()


def run_app(app) -> int:
    """Run the typer ``app`` as the ``flapcli`` command; return its exit status."""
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
        return 0
    except KeyboardInterrupt:  # a Ctrl-C outside a command's error boundary (startup, exit)
        sys.stderr.write("interrupted\n")
        return EXIT_INTERRUPTED
    except SystemExit as exc:
        if exc.code is None or isinstance(exc.code, int):
            return exc.code or 0
        sys.stderr.write(f"{exc.code}\n")
        return 1


def quick_exit(code: int) -> None:
    """Leave with ``code``: at once once the standard streams are flushed, when numba is loaded
    (see :func:`flapcli.cli.run`), unless a thread still works or Dask may need its hooks."""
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


def example(*lines: str) -> str:
    """An epilog of example command lines, kept as they are (click's \\b: no re-wrapping)."""
    return "Examples:\n\n\b\n" + "\n".join(f"  {x}" for x in lines)


def default_vehicle_path() -> Path:
    """The shipped paper vehicle (Table 2)."""
    return Path(str(resources.files("flapcli") / "data" / "paper_vehicle.yaml"))


# --------------------------------------------------------------------------- choices and checks
class Timing(str, enum.Enum):
    """Bias timing (:data:`flapcli.averaging.TIMINGS`): realizable or paper."""

    realizable = "realizable"
    paper = "paper"


class Scheme(str, enum.Enum):
    """``flapcli rank --scheme``: an actuation scheme of :data:`flapcli.schemes.SCHEMES`, or all."""

    bias = "bias"
    sccpfm = "sccpfm"
    bobweight = "bobweight"
    all = "all"


class Kind(str, enum.Enum):
    """``flapcli validate --kind``: a file kind of :data:`flapcli.config.FILE_KINDS`."""

    vehicle = "vehicle"
    mission = "mission"
    sweep = "sweep"
    optimize = "optimize"


def metavar(choices: type[enum.Enum]) -> str:
    """``a|b|c``: the values of an Enum of choices, as ``--help`` shows them."""
    return "|".join(c.value for c in choices)


def bad_option(option: str, message: str):
    """The one-line error of a bad option value (exit status 2 at the boundary), to raise."""
    from .config import ConfigError, Problem

    return ConfigError([Problem(option, "", message)])


def choice(option: str, value: str | None, choices: type[enum.Enum], listing: str = "") -> None:
    """Refuse a ``value`` (None: not given) that is not one of ``choices``: ``must be a, b or c``
    (or ``must be {listing}``)."""
    values = [c.value for c in choices]
    if value is not None and value not in values:
        listing = listing or f"{', '.join(values[:-1])} or {values[-1]}"
        raise bad_option(option, f"must be {listing}; got {value!r}")


def check_workers(workers: int | None) -> None:
    """``--workers``: 1 to 4 x the cores (None: not given)."""
    from .report.sweep_job import cpu_count

    most = 4 * cpu_count()
    if workers is not None and not 1 <= workers <= most:
        raise bad_option("--workers", f"must lie between 1 and {most} (4 x the cores), got {workers}"[:160])


def check_dask(address: str | None, workers_given: bool, what: str) -> None:
    """``--dask``: a scheduler address, which the cluster's workers ``what`` (verb phrase) on;
    refused beside ``--workers``."""
    if address is None:
        return
    from .study.sweep import dask_address_problem

    if problem := dask_address_problem(address):
        raise bad_option("--dask", problem)
    if workers_given:
        raise bad_option("--workers", f"contradicts --dask (the Dask cluster's workers {what} the designs)")


def check_resume(resume: bool, out: Path | None, force: bool) -> None:
    """``--resume``: needs ``--out`` and contradicts ``--force``."""
    if resume and out is None:
        raise bad_option("--resume", "needs --out (the folder to resume)")
    if resume and force:
        raise bad_option(
            "--resume", "contradicts --force (--resume continues the run in --out, --force starts it again)"
        )


def check_budget(estimate, file: Path, max_hours: float, max_memory: float) -> None:
    """Refuse (exit 2, nothing written) a run whose estimate is past --max-hours/--max-memory."""
    from .config import ConfigError, Problem
    from .study.budget import over_budget

    for option, value in (("--max-hours", max_hours), ("--max-memory", max_memory)):
        if not math.isfinite(value):
            raise bad_option(option, f"must be a finite number, got {value}")
    problem = over_budget(estimate, max_hours, max_memory)
    if problem:
        raise ConfigError([Problem(str(file), "", problem)])


def formats_option(text: str) -> tuple[str, ...]:
    """``--format`` as a tuple of figure formats (one error line for a bad one)."""
    from .report.io import parse_formats

    try:
        return parse_formats(text)
    except ValueError as exc:
        raise bad_option("--format", str(exc)) from None


def fly_formats(text: str) -> tuple[tuple[str, ...], str]:
    """``fly --format`` as (figure formats, table format): ``csv`` or ``parquet`` choose the
    tables' format (default CSV), ``png``, ``pdf``, ``svg`` the figures' (default PNG), ``none``
    no figures."""
    from .report.tables import TABLE_FORMATS, parquet_available

    parts = [p.strip().lower().lstrip(".") for p in (text or "").split(",") if p.strip()]
    tables = [p for p in parts if p in TABLE_FORMATS]
    if len(set(tables)) > 1:
        raise bad_option("--format", "choose one table format: csv or parquet")
    if "parquet" in tables and not parquet_available():
        raise bad_option("--format", "parquet needs pyarrow: pip install 'flapcli[parquet]'")
    from .report.io import FIGURE_FORMATS

    for p in parts:
        if p not in TABLE_FORMATS and p not in FIGURE_FORMATS and p != "none":
            raise bad_option(
                "--format", f"{p[:20]!r}: use csv or parquet and png, pdf, svg or none (comma-separated)"
            )
    figures = tuple(dict.fromkeys(p for p in parts if p in FIGURE_FORMATS))
    if "none" in parts:
        if figures:
            raise bad_option("--format", "'none' (no figures) with a figure format")
        return (), (tables[0] if tables else "csv")
    figures = figures or ("png",)
    return figures, (tables[0] if tables else "csv")


FIGURE_PROCESSES_ENV = "FLAPCLI_FIGURE_PROCESSES"


def figure_processes() -> int | None:
    """``$FLAPCLI_FIGURE_PROCESSES``: child processes drawing a flight's or a sweep's figures
    (0 to 5; 0: drawn by flapcli itself, after the tables), or None (unset: the command's default,
    :func:`flapcli.report.figure_worker.start_figure_pool` for a flight's)."""
    text = os.environ.get(FIGURE_PROCESSES_ENV, "").strip()
    if not text:
        return None
    if not (text.isascii() and text.isdigit() and int(text) <= 5):  # '²' is a digit to isdigit
        raise bad_option(FIGURE_PROCESSES_ENV, f"{text[:20]!r} is not a whole number from 0 to 5")
    return int(text)


class _EmptyOut(type(Path())):  # type: ignore[misc]
    """``--out ''``: refused by the command's error boundary, in one line naming --out."""


def _library_environment() -> None:
    """Environment variables of flapcli's libraries that would fail inside them (numba raised
    ValueError at its first parallel call on ``NUMBA_NUM_THREADS=0``): refused by name."""
    text = os.environ.get("NUMBA_NUM_THREADS")
    if text is not None and not (text.strip().isascii() and text.strip().isdigit() and int(text) >= 1):
        msg = f"{text[:20]!r} is not a whole number of at least 1 (numba's threads); unset it or fix it"
        raise bad_option("NUMBA_NUM_THREADS", msg)


def _out_path(text: str) -> Path:
    """``--out`` as given: an empty value is refused (it used to mean the current folder)."""
    if not text.strip():
        return _EmptyOut(".")
    return Path(text)


# --------------------------------------------------------------------------- the options
VehicleArg = Annotated[
    Path | None,
    typer.Argument(metavar="VEHICLE.yaml", help="Vehicle file (default: the paper's Table 2 vehicle)."),
]
OutOpt = Annotated[
    Path | None,
    typer.Option(
        "--out", metavar="DIR", parser=_out_path, help="Output folder (default: a new folder under reports/)."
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
FormatOpt = Annotated[
    str,
    typer.Option(
        "--format", metavar="png,pdf,svg", help="Figure formats, comma-separated (each figure once in each)."
    ),
]
FlyFormatOpt = Annotated[
    str,
    typer.Option(
        "--format",
        metavar="csv|parquet,png,pdf,svg",
        help="Table format (csv or parquet) and figure formats (or none), comma-separated.",
    ),
]
TimingOpt = Annotated[
    str,
    typer.Option(
        metavar=metavar(Timing),
        help="Bias timing: realizable (Sec. II, what the simulator flies) or paper (Sec. VI, the "
        "printed derivatives).",
    ),
]
StabilityOpt = Annotated[
    bool, typer.Option("--stability", help="Also the truth model's stability derivatives at hover.")
]
SchemeOpt = Annotated[str, typer.Option(metavar=metavar(Scheme), help="Actuation scheme(s).")]
RtolOpt = Annotated[
    float,
    typer.Option(
        metavar="FRACTION", help="Rank tolerance relative to the largest singular value (scaled matrices)."
    ),
]
KindOpt = Annotated[
    str | None, typer.Option(metavar=metavar(Kind), help="The files' kind (default: from the keys).")
]
WorkersOpt = Annotated[
    int | None, typer.Option(metavar="N", help="Local worker processes (default: all cores).")
]
BatchWorkersOpt = Annotated[
    int,
    typer.Option(
        metavar="N",
        help="Processes each batch of designs is split over (1: this process; pays with flights).",
    ),
]
DaskOpt = Annotated[
    str | None,
    typer.Option("--dask", metavar="tcp://HOST:PORT", help="A Dask scheduler to run on instead."),
]
DaskEvaluateOpt = Annotated[
    str | None,
    typer.Option("--dask", metavar="tcp://HOST:PORT", help="A Dask scheduler to evaluate on instead."),
]
ResumeOpt = Annotated[bool, typer.Option("--resume", help="Skip the designs already in --out's results.csv.")]
