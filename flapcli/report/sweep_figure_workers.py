"""A sweep's figures drawn by child processes, in parallel with each other and with the rest
of the sweep's report.

:class:`SweepFigureWorkers` forks one child when the sweep starts. It loads the plotting stack
(pandas, matplotlib: about a second of CPU) while the sweep designs and flies, on another CPU,
then waits for the finished table. Given it (:meth:`SweepFigureWorkers.draw`), it forks a
sibling per further share of the figures (they share its loaded stack), draws its own share,
and reports the files written. The figures are those :func:`flapcli.report.sweep.sweep_figures`
draws in this process, drawn by the same code from the same table, written atomically.

Only where a fork is safe (Linux, no other thread running in this process); elsewhere, or
with ``FLAPCLI_FIGURE_PROCESSES=0``, the caller draws them itself. Each child ignores Ctrl-C,
dies with the process it was forked from, and leaves without running its exit code.
"""

from __future__ import annotations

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
    then draws the figures itself. ``processes``: how many processes draw at most."""

    def __init__(self, processes: int) -> None:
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
                code = _child(parent, data_r, report_w, processes)
            finally:
                os._exit(code)
        os.close(data_r)
        os.close(report_w)
        self.pid, self._data_w, self._report_r = pid, data_w, report_r

    @property
    def alive(self) -> bool:
        return self.pid is not None

    def send(self, folder: Path, df, spec, stats, formats: tuple[str, ...]) -> bool:
        """Hand the finished table to the child, which starts drawing; False (the child
        stopped) when it cannot take it: the caller draws the figures itself."""
        if self.pid is None:
            return False
        try:
            data = pickle.dumps((str(folder), df, spec, stats, tuple(formats)), protocol=5)
        except (pickle.PicklingError, TypeError, AttributeError):
            self.cancel()
            return False
        try:
            _write_all(self._data_w, len(data).to_bytes(8, "little") + data)
        except OSError:
            self.cancel()
            return False
        finally:
            os.close(self._data_w)
            self._data_w = -1
        return True

    def wait(self) -> list[str]:
        """The names of the files the figure processes wrote, once they have all finished.

        Raises
        ------
        OutputError
            When a figure could not be written (the disk refused it).
        RuntimeError
            When drawing failed, with what went wrong.
        """
        assert self.pid is not None
        raw = _read_all(self._report_r)
        os.close(self._report_r)
        self._report_r = -1
        _, status = os.waitpid(self.pid, 0)
        self.pid = None
        return _report(raw, status)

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


def _child(parent: int, data_r: int, report_w: int, processes: int) -> int:
    """The forked child: load the plotting stack, wait for the table, draw a share of the
    figures and have siblings draw the other shares, report."""
    from ..procs import die_with_parent

    null = os.open(os.devnull, os.O_RDWR)  # stdin and stdout are the sweep's (--json prints there)
    os.dup2(null, 0)
    os.dup2(null, 1)
    die_with_parent(parent)
    import pandas  # noqa: F401 - the table's library, loaded before it comes

    from . import figures  # noqa: F401 - matplotlib, loaded while the sweep runs
    from .sweep import sweep_figure_plan

    # its length, then the table (worker processes forked from the sweep later hold the pipe's
    # write end too: the end of the data is its length, not the pipe's end)
    head = _read_exact(data_r, 8)
    data = _read_exact(data_r, int.from_bytes(head, "little")) if len(head) == 8 else b""
    os.close(data_r)
    if not data:
        return 0  # cancelled (or the sweep died): nothing to draw
    folder, df, spec, stats, formats = pickle.loads(data)
    plan = sweep_figure_plan(df, spec, stats)
    parts = shares([w for _, _, w in plan], processes)
    siblings = [_fork_share(plan, part, Path(folder), formats) for part in parts[1:]]
    try:
        report = {"figures": _draw(plan, parts[0] if parts else [], Path(folder), formats)}
    except Exception as exc:  # noqa: BLE001 - reported to the sweep, which raises it
        report = _error(exc)
    for pid, r in siblings:
        raw_s = _read_all(r)
        os.close(r)
        _, status = os.waitpid(pid, 0)
        if "error" in report:
            continue
        try:
            report["figures"] += _report(raw_s, status)
        except Exception as exc:  # noqa: BLE001
            report = _error(exc)
    _write_all(report_w, json.dumps(report).encode())
    return 0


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
            report = {"figures": _draw(plan, part, folder, formats)}
        except Exception as exc:  # noqa: BLE001
            report = _error(exc)
        _write_all(w, json.dumps(report).encode())
        code = 0
    finally:
        os._exit(code)


def _draw(plan, part: list[int], folder: Path, formats) -> list[str]:
    from .sweep import save_sweep_figures

    return save_sweep_figures(folder, [plan[i] for i in part], formats)


def _error(exc: Exception) -> dict:
    return {"error": str(exc) or type(exc).__name__, "output": isinstance(exc, OutputError)}


def _report(raw: bytes, status: int) -> list[str]:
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
