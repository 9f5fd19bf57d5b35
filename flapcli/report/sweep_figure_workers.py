"""A sweep's report (statistics.csv, summary.json, the figures) written by child processes,
its figures drawn in parallel with each other and with the tables.

:class:`SweepFigureWorkers` forks one child when the sweep starts. It loads the reporting
stack (pandas, matplotlib: about a second of CPU) while the sweep designs and flies, on another
CPU, and makes the empty panels of the figures it expects to draw, then waits. Given the
finished run (:meth:`SweepFigureWorkers.report`) it reads
results.csv and writes the report (:func:`flapcli.report.sweep_job.write_report`, the code
flapcli's own process runs otherwise), with a sibling forked per further share of the
figures (they share its loaded stack and the table), and hands the summary back. flapcli's
process then never loads pandas or matplotlib for the report.

Only where a fork is safe (Linux, no other thread running in this process); elsewhere, with
``FLAPCLI_FIGURE_PROCESSES=0``, or when the child is gone, flapcli's process writes the report
itself. Each child ignores Ctrl-C, dies with the process it was forked from, and leaves
without running its exit code.
"""

from __future__ import annotations

import gc
import json
import os
import pickle
import signal
import sys
import threading
from pathlib import Path

from ..errors import OutputError

#: Whether figure processes may be forked here (Linux: a fork of a process that has loaded
#: numpy, numba or matplotlib is safe there).
FORK_OK = sys.platform.startswith("linux") and hasattr(os, "fork")


def shares(weights: list[int], n: int) -> list[list[int]]:
    """The figures' indices split among ``n`` processes, the heaviest first each to the least
    loaded (weights: panels per figure); empty shares dropped, the first share the first
    figure's."""
    loads = [0] * max(1, n)
    out: list[list[int]] = [[] for _ in loads]
    for i in sorted(range(len(weights)), key=lambda i: (-weights[i], i)):
        k = min(range(len(loads)), key=lambda k: (loads[k], k))
        out[k].append(i)
        loads[k] += max(1, weights[i])
    return [sorted(s) for s in out if s]


class SweepFigureWorkers:
    """The child that draws a sweep's figures (see the module's docstring), forked now, or no
    child (:attr:`alive` false) where a fork is not safe or ``processes`` is 0: the caller
    then draws the figures itself. ``processes``: how many processes draw at most;
    ``write_report``: what writes the report in the child (default
    :func:`flapcli.report.sweep_job.write_report`, handed in by that module, which imports this
    one)."""

    def __init__(self, processes: int, spec=None, write_report=None) -> None:
        self.processes = processes
        self.pid: int | None = None
        self._data_w = self._report_r = -1
        if processes < 1 or not FORK_OK or threading.active_count() > 1:
            return  # a fork while another thread runs could inherit a lock it holds
        parent = os.getpid()
        data_r, data_w = os.pipe()
        report_r, report_w = os.pipe()
        try:
            pid = os.fork()
        except OSError:
            for fd in (data_r, data_w, report_r, report_w):
                os.close(fd)
            return
        if pid == 0:  # the child
            code = 1
            try:
                os.close(data_w)
                os.close(report_r)
                code = _child(parent, data_r, report_w, processes, spec, write_report)
            finally:
                os._exit(code)
        os.close(data_r)
        os.close(report_w)
        self.pid, self._data_w, self._report_r = pid, data_w, report_r

    @property
    def alive(self) -> bool:
        return self.pid is not None

    def report(self, spec, folder: Path, results: Path, run: dict, formats: tuple[str, ...]) -> dict | None:
        """The report of the finished run written by the child (what
        :func:`flapcli.report.sweep_job.write_report` returns), or None when the child cannot
        write it (it is gone): the caller then writes it itself.

        Raises
        ------
        Exception
            What writing the report raised in the child (an :class:`OutputError` when a file
            could not be written).
        """
        if self.pid is None:
            return None
        try:
            data = pickle.dumps((spec, str(folder), str(results), run, tuple(formats)), protocol=5)
            _write_all(self._data_w, len(data).to_bytes(8, "little") + data)
        except (OSError, pickle.PicklingError, TypeError, AttributeError):
            self.cancel()
            return None
        os.close(self._data_w)
        self._data_w = -1
        raw = _read_all(self._report_r)
        os.close(self._report_r)
        self._report_r = -1
        os.waitpid(self.pid, 0)
        self.pid = None
        if not raw:
            return None  # it died (killed): nothing it wrote is partial, the caller writes it all
        out = pickle.loads(raw)
        if "error" in out:
            raise out["error"]
        return out["report"]

    def cancel(self) -> None:
        """Stop the child (and the siblings it forked: they die with it); nothing it has not
        renamed into place is left behind."""
        for fd in (self._data_w, self._report_r):
            if fd >= 0:
                os.close(fd)
        self._data_w = self._report_r = -1
        if self.pid is None:
            return
        try:
            os.kill(self.pid, signal.SIGKILL)
        except OSError:
            pass
        try:
            os.waitpid(self.pid, 0)
        except ChildProcessError:
            pass
        self.pid = None


def _child(parent: int, data_r: int, report_w: int, processes: int, spec=None, write_report=None) -> int:
    """The forked child: load the reporting stack (and make the panels of ``spec``'s figures
    ahead), wait for the finished run, write its report (a share of the figures drawn by
    siblings), hand it back."""
    from ..procs import die_with_parent

    null = os.open(os.devnull, os.O_RDWR)  # stdin and stdout are the sweep's (--json prints there)
    os.dup2(null, 0)
    os.dup2(null, 1)
    die_with_parent(parent)
    import pandas  # noqa: F401 - loaded while the sweep runs

    from . import figures  # noqa: F401 - matplotlib
    from .sweep import prepare_sweep_figures

    if spec is not None:
        try:
            prepare_sweep_figures(spec)  # while the sweep runs
        except Exception:  # noqa: BLE001 - only a head start: the figures make their own panels
            pass
    # what is loaded now lasts as long as this process: frozen, the collector never scans it
    # again (pandas' and matplotlib's objects; a full collection of them took 0.1 s of CPU in
    # the report, after the last row), and the siblings forked from here do not copy its pages
    gc.freeze()

    # its length, then the run (worker processes forked from the sweep later hold the pipe's
    # write end too: the end of the data is its length, not the pipe's end)
    head = _read_exact(data_r, 8)
    data = _read_exact(data_r, int.from_bytes(head, "little")) if len(head) == 8 else b""
    os.close(data_r)
    if not data:
        return 0  # cancelled (or the sweep died): nothing to write
    spec, folder, results, run, formats = pickle.loads(data)
    out: dict
    try:
        if write_report is None:
            raise RuntimeError("no report writer was handed to the figure process")
        shared = _shared_figures(spec, Path(folder), formats, processes)
        out = {"report": write_report(spec, Path(folder), Path(results), run, formats, shared)}
    except Exception as exc:  # noqa: BLE001 - raised again by the sweep's process
        out = {"error": exc}
    try:
        payload = pickle.dumps(out, protocol=5)
        pickle.loads(payload)  # an exception that cannot be rebuilt there is sent as its message
    except Exception:  # noqa: BLE001
        exc = out.get("error")
        err = RuntimeError((str(exc) or type(exc).__name__) if exc is not None else "the report")
        payload = pickle.dumps({"error": err}, protocol=5)
    _write_all(report_w, payload)
    return 0


def _shared_figures(spec, folder: Path, formats, processes: int):
    """``write_report``'s ``figures``: the figures shared out among this process and siblings
    forked from it once the table is read (a share each, the heaviest first to the least
    loaded); the function it returns draws this process's share and waits for the others."""
    from .sweep import save_sweep_figures, sweep_figure_plan

    def start(df, stats):
        plan = sweep_figure_plan(df, spec, stats)
        weights = [w for _, _, w in plan]
        # this process writes the tables too: it takes the lightest share
        parts = sorted(shares(weights, processes), key=lambda p: -sum(weights[i] for i in p))
        siblings = [_fork_share(plan, part, folder, formats) for part in parts[:-1]]

        def finish() -> list[str]:
            names: list[str] = []
            errors: list[Exception] = []
            try:
                names += save_sweep_figures(folder, [plan[i] for i in parts[-1]] if parts else [], formats)
            finally:
                for pid, r in siblings:
                    raw = _read_all(r)
                    os.close(r)
                    _, status = os.waitpid(pid, 0)
                    try:
                        names += _sibling_report(raw, status)
                    except Exception as exc:  # noqa: BLE001 - the first is raised once all are done
                        errors.append(exc)
            if errors:
                raise errors[0]
            return names

        return finish

    return start


def _fork_share(plan, part: list[int], folder: Path, formats) -> tuple[int, int]:
    """A sibling forked from the child (its stack and the table loaded) drawing ``part``:
    its pid and the read end of its report."""
    r, w = os.pipe()
    pid = os.fork()
    if pid:
        os.close(w)
        return pid, r
    code = 1
    try:
        os.close(r)
        from ..procs import die_with_parent

        die_with_parent(os.getppid())  # with the child it was forked from
        try:
            from .sweep import save_sweep_figures

            report = {"figures": save_sweep_figures(folder, [plan[i] for i in part], formats)}
        except Exception as exc:  # noqa: BLE001
            report = _error(exc)
        _write_all(w, json.dumps(report).encode())
        code = 0
    finally:
        os._exit(code)


def _error(exc: Exception) -> dict:
    return {"error": str(exc) or type(exc).__name__, "output": isinstance(exc, OutputError)}


def _sibling_report(raw: bytes, status: int) -> list[str]:
    try:
        report = json.loads(raw.decode() or "{}")
    except ValueError:
        report = {}
    if "error" in report:
        raise (OutputError if report.get("output") else RuntimeError)(report["error"])
    if status != 0 or "figures" not in report:
        raise RuntimeError(f"a sweep figure process died (wait status {status})")
    return list(report["figures"])


def _read_all(fd: int) -> bytes:
    chunks = []
    while chunk := os.read(fd, 1 << 16):
        chunks.append(chunk)
    return b"".join(chunks)


def _read_exact(fd: int, n: int) -> bytes:
    """``n`` bytes from ``fd``, or fewer when it ends first."""
    chunks, got = [], 0
    while got < n and (chunk := os.read(fd, min(n - got, 1 << 20))):
        chunks.append(chunk)
        got += len(chunk)
    return b"".join(chunks)


def _write_all(fd: int, data: bytes) -> None:
    view = memoryview(data)
    while view:
        view = view[os.write(fd, view) :]
