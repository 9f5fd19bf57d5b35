"""Flight figures drawn in a child process, in parallel with the flight and its tables.

:class:`FigureWorker` starts ``python -m flapcli.report.figure_worker`` early (it imports
matplotlib while the parent designs the controller and flies), hands it the flight through
its standard input when the flight is over, and waits for it after the tables are written.
The child runs in isolated mode with the parent's ``sys.path`` (nothing from the working
folder is imported), ignores Ctrl-C and dies with its parent; it writes each figure atomically, and says
on its standard output which it wrote. :class:`FigurePool` shares the figures out among
several such children (or, on Linux, one child that forks one process per group). When a
child cannot be started, the figures are drawn in the parent
(:func:`flapcli.report.flight.draw_flight_figures`).
"""

from __future__ import annotations

import json
import os
import pickle
import subprocess
import sys
import threading
import time
from pathlib import Path

from ..errors import OutputError, RunError
from .flight_names import FLIGHT_FIGURE_NAMES, figure_groups  # noqa: F401 - named here too

#: Whether a figure child forks its further groups (Linux, where a fork of a process that has
#: loaded numpy and matplotlib is safe; elsewhere one child per group).
FORK_GROUPS = sys.platform.startswith("linux") and hasattr(os, "fork")


class FigureWorker:
    """A child process that draws a flight's figures (see the module's docstring): those named
    in ``names`` (default: all); with ``groups``, the figures of every group, each group in a
    process of its own forked from the child once the flight has come (they share its
    plotting stack and its prepared panels: matplotlib is imported once)."""

    def __init__(
        self, names: tuple[str, ...] | None = None, groups: tuple[tuple[str, ...], ...] | None = None
    ) -> None:
        self.names = tuple(names) if names else None
        spec = ",".join(self.names or ())
        if groups:
            spec = ";".join(",".join(g) for g in groups)
        self.proc: subprocess.Popen | None = None
        self.finished = False
        self._feeder: threading.Thread | None = None
        self.started = time.perf_counter()
        from ..procs import python_module_command

        env = dict(os.environ)
        env["MPLBACKEND"] = "Agg"  # files only (a user's MPLBACKEND is for their own figures)
        try:
            # isolated (-I), with the parent's sys.path: nothing from the working folder runs
            self.proc = subprocess.Popen(
                python_module_command("flapcli.report.figure_worker", str(os.getpid()), spec),
                stdin=subprocess.PIPE,
                stdout=subprocess.PIPE,
                stderr=subprocess.PIPE,
                env=env,
            )
        except OSError:
            self.proc = None

    @property
    def alive(self) -> bool:
        return self.proc is not None and self.proc.poll() is None

    def submit(self, folder: Path, res, mission, formats: tuple[str, ...]) -> bool:
        """Hand the flight to the child; False when it is not there to take it."""
        if not self.alive:
            return False
        try:
            data = pickle.dumps((str(folder), res, mission, tuple(formats)), protocol=5)
        except (pickle.PicklingError, TypeError, AttributeError):
            self.cancel()
            return False
        stdin = self.proc.stdin
        self.proc.stdin = None  # communicate() must not touch it again

        def feed() -> None:  # the child may still be importing: do not wait for it here
            try:
                stdin.write(data)
                stdin.close()
            except OSError:  # the child died; wait() reports it
                pass

        self._feeder = threading.Thread(target=feed, daemon=True)
        self._feeder.start()
        return True

    def wait(self) -> dict:
        """Wait for the child; returns what it reports (``figures``: names written, ``seconds``
        of drawing; ``each``: per figure, the seconds making and saving it; ``ready``: the
        time (:func:`time.time`) its last process was ready to draw, ``import`` and ``prepare``
        the seconds it took to import the plotting stack and to make the empty panels).

        Raises
        ------
        RunError
            When the child failed, with its last line of error output.
        """
        out, err = self.proc.communicate()
        self.finished = True
        if self._feeder is not None:
            self._feeder.join()
        if self.proc.returncode != 0:
            lines = err.decode(errors="replace").strip().splitlines()
            raise RunError(f"drawing the flight's figures failed: {lines[-1] if lines else 'no output'}")
        return json.loads(out.decode() or "{}")

    def cancel(self) -> None:
        """Stop the child (nothing it has not renamed into place is left behind)."""
        if self.proc is None or self.finished:
            return
        self.finished = True
        if self.proc.poll() is None:
            self.proc.terminate()
        try:
            self.proc.communicate(timeout=10)
        except (subprocess.TimeoutExpired, OSError, ValueError):
            self.proc.kill()
            self.proc.wait()


class FigurePool:
    """Several :class:`FigureWorker` children, each drawing its share of the figures (``groups``
    of names), used like one worker: when any cannot take the flight, none does (the parent then
    draws them all)."""

    def __init__(self, groups: tuple[tuple[str, ...], ...]) -> None:
        if len(groups) > 1 and FORK_GROUPS:  # one child, forked per group
            self.workers = [FigureWorker(groups=groups)]
        else:
            self.workers = [FigureWorker(g) for g in groups]

    @property
    def alive(self) -> bool:
        return all(w.alive for w in self.workers)

    def submit(self, folder: Path, res, mission, formats: tuple[str, ...]) -> bool:
        if not self.alive:
            self.cancel()
            return False
        for w in self.workers:
            if not w.submit(folder, res, mission, formats):
                self.cancel()
                return False
        return True

    def wait(self) -> dict:
        """Wait for every child: the names they wrote and the longest ``seconds`` of drawing.

        Raises
        ------
        RunError
            When a child failed (the others are stopped).
        """
        reports = []
        try:
            for w in self.workers:
                reports.append(w.wait())
        except RunError:
            self.cancel()
            raise
        out = {
            "figures": [n for r in reports for n in r.get("figures", [])],
            "seconds": max((r.get("seconds") or 0.0 for r in reports), default=0.0),
            "each": {k: v for r in reports for k, v in (r.get("each") or {}).items()},
        }
        if all(r.get("ready") for r in reports):  # (when the processes were ready, see main)
            out["ready"] = max(r["ready"] for r in reports)
            out["import"] = max(r.get("import") or 0.0 for r in reports)
            out["prepare"] = max(r.get("prepare") or 0.0 for r in reports)
        return out

    def cancel(self) -> None:
        for w in self.workers:
            w.cancel()


def start_figure_pool(formats: tuple[str, ...], processes: int | None = None) -> FigurePool | None:
    """The children that will draw a flight's figures, started now so that they load the
    plotting stack while the flight is prepared and flown: ``processes`` of them (default:
    where a figure child forks its groups and there are two CPUs or more, one per figure,
    forked from one child once it has loaded the plotting stack, so that the CPUs share the
    figures out among them as they finish, whatever each costs; else one per usable CPU, at
    most five), or None when no figure is drawn (no ``formats``) or they are drawn in this
    process (0)."""
    from ..procs import usable_cpus

    n = processes
    if n is None:
        n = usable_cpus()
        n = len(FLIGHT_FIGURE_NAMES) if FORK_GROUPS and n > 1 else n
    return FigurePool(figure_groups(n)) if formats and n > 0 else None


def _read_all(fd: int) -> bytes:
    chunks = []
    while chunk := os.read(fd, 1 << 16):
        chunks.append(chunk)
    return b"".join(chunks)


def _fork_group(group: tuple[str, ...], inherited: list[int]) -> tuple[int, int, int]:
    """A process forked from this one (its plotting stack loaded) that makes the panels of
    ``group``, waits for the flight (sent by :func:`_send`), draws ``group`` and reports: its
    pid, the write end of its flight pipe and the read end of its report pipe. ``inherited``:
    descriptors of the groups forked before, which it closes."""
    from . import flight_figures
    from .flight import draw_flight_figures

    me = os.getpid()
    data_r, data_w = os.pipe()
    report_r, report_w = os.pipe()
    pid = os.fork()
    if pid:
        os.close(data_r)
        os.close(report_w)
        return pid, data_w, report_r
    code = 1
    try:  # the forked child: draw, report, and leave without running the parent's exit code
        for fd in (data_w, report_r, *inherited):
            os.close(fd)
        null = os.open(os.devnull, os.O_RDWR)  # stdin and stdout are the first process's
        os.dup2(null, 0)
        os.dup2(null, 1)
        from ..procs import die_with_parent

        die_with_parent(me)
        t0 = time.perf_counter()
        flight_figures.prepare(group)
        prepared = time.perf_counter() - t0
        ready = time.time()
        raw = _read_all(data_r)  # until the process it was forked from has sent all (or died)
        data = raw[8:]
        report: dict = {"figures": []}  # nothing to draw
        if len(data) != int.from_bytes(raw[:8], "little"):
            report = {"error": "the flight's data were cut short"}
        elif data:
            folder, res, mission, formats = pickle.loads(data)
            t0 = time.perf_counter()
            each: dict = {}
            try:
                names = draw_flight_figures(Path(folder), res, mission, formats, group, each)
                report = {"figures": names, "seconds": time.perf_counter() - t0, "each": each}
                report.update(ready=ready, prepare=prepared)
            except Exception as exc:  # reported to the process it was forked from, which raises it
                report = {"error": str(exc) or type(exc).__name__, "output": isinstance(exc, OutputError)}
        os.write(report_w, json.dumps(report).encode())
        code = 0
    finally:
        os._exit(code)


def _send(data_w: int, data: bytes) -> None:
    """Hand the flight to a forked group (length first, then the bytes)."""
    try:
        payload = len(data).to_bytes(8, "little") + data
        view = memoryview(payload)
        while view:
            view = view[os.write(data_w, view) :]
    except OSError:  # it died: its report says so
        pass
    finally:
        os.close(data_w)


def _collect(pid: int, report_r: int) -> dict:
    """The report of a forked group, once it has finished."""
    raw = _read_all(report_r)
    os.close(report_r)
    _, status = os.waitpid(pid, 0)
    report = json.loads(raw.decode() or "{}")
    if "error" in report:
        raise (OutputError if report.get("output") else RuntimeError)(report["error"])
    if status != 0 or "figures" not in report:
        raise RuntimeError(f"a figure process died (wait status {status})")
    return report


def main(argv: list[str]) -> int:
    """The child: import the plotting stack, read the flight from stdin, draw, report. Its
    figures are ``argv[1]``: names separated by commas, or groups of them separated by
    semicolons, each group after the first drawn by a process forked from this one once the
    plotting stack is loaded (matplotlib imported once, the panels made in parallel)."""
    from ..procs import die_with_parent

    t0 = time.perf_counter()
    die_with_parent(int(argv[0]))
    # not niced: the command waits for these figures once its flight is over, and a niced child
    # starves on a busy machine (six busy processes on two CPUs: over a minute for the five
    # figures of a stopped flight; an unprivileged process cannot take its priority back)
    from . import flight_figures  # the plotting stack, loaded while the parent flies
    from .flight import draw_flight_figures

    imported = time.perf_counter() - t0
    t1 = time.perf_counter()  # (the empty panels, and the fonts and mathtext they need, from here)
    spec = argv[1] if len(argv) > 1 else ""
    groups = [g for g in (tuple(n for n in part.split(",") if n) for part in spec.split(";")) if g]
    forked: list[tuple[int, int, int]] = []
    mine = tuple(n for g in groups for n in g) or None
    if len(groups) > 1 and FORK_GROUPS:
        flight_figures.warm_up()  # once, for every group forked from here
        for g in groups[1:]:
            forked.append(_fork_group(g, [fd for _, w, r in forked for fd in (w, r)]))
        mine = groups[0]
    flight_figures.prepare(mine)  # their empty panels, while the parent still flies
    prepared, ready = time.perf_counter() - t1, time.time()
    data = sys.stdin.buffer.read()
    for _, data_w, _ in forked:
        _send(data_w, data)
    if not data:
        for pid, _, report_r in forked:
            _collect(pid, report_r)
        return 0  # the parent drew nothing (or died)
    folder, res, mission, formats = pickle.loads(data)
    t0 = time.perf_counter()
    each: dict = {}
    names = draw_flight_figures(Path(folder), res, mission, formats, mine, each)
    seconds = time.perf_counter() - t0
    for pid, _, report_r in forked:
        report = _collect(pid, report_r)
        names += report["figures"]
        seconds = max(seconds, report.get("seconds") or 0.0)
        each.update(report.get("each") or {})
        ready = max(ready, report.get("ready") or ready)
        prepared = max(prepared, report.get("prepare") or 0.0)
    # what each figure cost, and when the last process was ready (imported, panels made)
    report = {"figures": names, "seconds": seconds, "each": each, "ready": ready}
    report.update({"import": imported, "prepare": prepared})
    sys.stdout.write(json.dumps(report))
    return 0


if __name__ == "__main__":
    if len(sys.argv) != 3 or not sys.argv[1].isascii() or not sys.argv[1].isdigit():
        from ..procs import refuse_direct_run

        refuse_direct_run("flapcli.report.figure_worker", "flapcli fly starts it to draw a flight's figures")
    try:
        sys.exit(main(sys.argv[1:]))
    except OutputError as exc:
        sys.stderr.write(f"{exc}\n")
        sys.exit(2)
