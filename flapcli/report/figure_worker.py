"""Flight figures drawn in a child process, in parallel with the flight and its tables.

:class:`FigureWorker` starts ``python -m flapcli.report.figure_worker`` early (it imports
matplotlib while the parent designs the controller and flies), hands it the flight through
its standard input when the flight is over, and waits for it after the tables are written.
The child runs in isolated mode with the parent's ``sys.path`` (nothing from the working
folder is imported), ignores Ctrl-C and dies with its parent; it writes each figure atomically, and says
on its standard output which it wrote. :class:`FigurePool` shares the figures out among
several such children (one per CPU). When a child cannot be started, the figures are drawn in
the parent (:func:`flapcli.report.flight.draw_flight_figures`).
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

from ..errors import RunError


class FigureWorker:
    """A child process that draws a flight's figures (see the module's docstring): those named
    in ``names`` (default: all)."""

    def __init__(self, names: tuple[str, ...] | None = None) -> None:
        self.names = tuple(names) if names else None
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
                python_module_command(
                    "flapcli.report.figure_worker", str(os.getpid()), ",".join(self.names or ())
                ),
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
        of drawing).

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
        return {
            "figures": [n for r in reports for n in r.get("figures", [])],
            "seconds": max((r.get("seconds") or 0.0 for r in reports), default=0.0),
        }

    def cancel(self) -> None:
        for w in self.workers:
            w.cancel()


def start_figure_pool(formats: tuple[str, ...], processes: int | None = None) -> FigurePool | None:
    """The children that will draw a flight's figures, started now so that they load the
    plotting stack while the flight is prepared and flown: ``processes`` of them (default one
    per usable CPU, at most five), or None when no figure is drawn (no ``formats``) or they
    are drawn in this process (0)."""
    from ..procs import usable_cpus
    from .flight import figure_groups

    n = usable_cpus() if processes is None else processes
    return FigurePool(figure_groups(n)) if formats and n > 0 else None


def main(argv: list[str]) -> int:
    """The child: import the plotting stack, read the flight from stdin, draw, report."""
    from ..procs import die_with_parent

    die_with_parent(int(argv[0]))
    try:  # take only what the parent leaves: its controller design and flight come first
        os.nice(10)
    except (AttributeError, OSError):
        pass
    from . import flight_figures  # the plotting stack, loaded while the parent flies
    from .flight import draw_flight_figures

    only = tuple(n for n in (argv[1] if len(argv) > 1 else "").split(",") if n) or None
    flight_figures.prepare(only)  # their empty panels, while the parent still flies
    data = sys.stdin.buffer.read()
    if not data:
        return 0  # the parent drew nothing (or died)
    folder, res, mission, formats = pickle.loads(data)
    t0 = time.perf_counter()
    names = draw_flight_figures(Path(folder), res, mission, formats, only)
    sys.stdout.write(json.dumps({"figures": names, "seconds": time.perf_counter() - t0}))
    return 0


if __name__ == "__main__":
    from ..errors import OutputError

    if len(sys.argv) != 3 or not sys.argv[1].isascii() or not sys.argv[1].isdigit():
        from ..procs import refuse_direct_run

        refuse_direct_run("flapcli.report.figure_worker", "flapcli fly starts it to draw a flight's figures")
    try:
        sys.exit(main(sys.argv[1:]))
    except OutputError as exc:
        sys.stderr.write(f"{exc}\n")
        sys.exit(2)
