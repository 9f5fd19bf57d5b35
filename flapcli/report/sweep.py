"""Sweep outputs: an append-only results.csv that is valid after any interruption, figures."""

from __future__ import annotations

import csv
import errno
import functools
import io
import itertools
import math
import os
import textwrap
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import OutputError
from ..study.sweep import format_rows
from .io import file_mode


def results_size_bound(designs: int, columns: list[str]) -> int:
    """The most bytes a results file of ``designs`` rows of ``columns`` can hold (each number at
    most 32 characters, a reason at most 2,000): a larger file is not this sweep's."""
    header = sum(len(c) + 1 for c in columns)
    return header + designs * (32 * len(columns) + 2000)


def _stream_results_lines(path: Path, max_bytes: int):
    """The complete lines of a results file, decoded, one at a time (a cut last line is
    dropped): only a regular file, within ``max_bytes``, of UTF-8 text without NUL bytes.

    Raises
    ------
    OutputError
        Naming the file and what is wrong with it (before a byte is read where it can).
    """
    import stat

    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_NONBLOCK", 0))
    except OSError as exc:
        raise OutputError(f"{path}: cannot read ({exc.strerror or exc}); refusing to resume") from None
    fh = os.fdopen(fd, "rb")
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise OutputError(f"{path}: not a regular file (a pipe, device or folder); refusing to resume")
        if st.st_size > max_bytes:
            raise OutputError(
                f"{path}: {st.st_size} bytes, more than this sweep's designs can fill "
                f"({max_bytes}); not its results, refusing to resume"
            )
        for lineno, raw in enumerate(iter(lambda: fh.readline(1 << 20), b""), start=1):
            if b"\x00" in raw:
                raise OutputError(f"{path}:{lineno}: NUL bytes, not a results file; refusing to resume")
            if not raw.endswith(b"\n"):
                if len(raw) >= 1 << 20:
                    raise OutputError(f"{path}:{lineno}: a line over 1 MiB; refusing to resume")
                return  # the last line, cut short by a kill: dropped
            try:
                yield raw.decode("utf-8").rstrip("\r\n")
            except UnicodeDecodeError:
                raise OutputError(
                    f"{path}: not a results file (not UTF-8 text); refusing to resume"
                ) from None
    finally:
        fh.close()


#: Seconds at least between two fsyncs of results.csv's appended rows (see :class:`ResultsCSV`)
SYNC_INTERVAL_S = 1.0


class ResultsCSV:
    """``results.csv``: header once, then each finished batch appended in one write.

    Appends loop until every byte is written; if the disk refuses (full, quota), the file is cut
    back to the rows before the batch and :class:`OutputError` says so, so that the file always
    reads as a CSV of complete rows and ``--resume`` continues it. A kill can at worst cut the
    last line short; opening the file again drops such a line. Never written through a symlink.

    A killed process loses no appended row (they are the system's once written). They reach the
    disk (fsync) at most :data:`SYNC_INTERVAL_S` apart and when the run ends (:meth:`sync`): a
    power cut loses at most that last second's rows, which ``--resume`` evaluates again. An fsync
    a row costs 4-8 ms, as long as a short flight's row takes 0.1 s.
    """

    def __init__(self, path: Path, columns: list[str]):
        self.path = Path(path)
        self.columns = columns
        self._synced_at = -math.inf  # time.monotonic() of the last fsync
        self._unsynced = False
        if self.path.is_symlink():
            raise OutputError(f"{self.path}: is a symlink; flapcli does not write through symlinks")
        if not self.path.exists() or self.path.stat().st_size == 0:
            self._write(",".join(columns) + "\n", mode="w")
        else:
            self._repair()

    def _write(self, text: str, mode: str = "a") -> None:
        flags = os.O_WRONLY | os.O_CREAT | getattr(os, "O_NOFOLLOW", 0)
        flags |= os.O_APPEND if mode == "a" else os.O_TRUNC
        data = memoryview(text.encode())
        try:
            fd = os.open(self.path, flags, file_mode())
        except OSError as exc:
            raise OutputError(f"{self.path}: cannot open ({exc.strerror or exc})") from None
        start = os.lseek(fd, 0, os.SEEK_END)
        try:
            done = 0
            while done < len(data):
                n = os.write(fd, data[done:])
                if n <= 0:
                    raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
                done += n
            if mode != "a" or time.monotonic() - self._synced_at >= SYNC_INTERVAL_S:
                os.fsync(fd)
                self._synced_at, self._unsynced = time.monotonic(), False
            else:
                self._unsynced = True
        except OSError as exc:
            try:
                os.ftruncate(fd, start)  # no half-written batch stays behind
            except OSError:
                pass
            raise OutputError(
                f"{self.path}: cannot append ({exc.strerror or exc}); the rows before are kept; "
                "rerun with --resume once the disk has room"
            ) from None
        finally:
            os.close(fd)

    def _repair(self) -> None:
        """Drop a last line cut short by a kill (reading back from the end, not the whole)."""
        with open(self.path, "r+b") as fh:
            end = fh.seek(0, os.SEEK_END)
            pos = end
            while pos > 0:
                step = min(pos, 1 << 16)
                fh.seek(pos - step)
                chunk = fh.read(step)
                if pos == end and chunk.endswith(b"\n"):
                    return  # whole lines
                cut = chunk.rfind(b"\n")
                if cut >= 0:
                    fh.truncate(pos - step + cut + 1)
                    return
                pos -= step
            fh.truncate(0)

    def append(self, rows: list[dict]) -> None:
        self.append_text(format_rows(rows, self.columns))

    def append_text(self, text: str) -> None:
        """Append complete, already formatted lines (one write loop; an fsync when the last
        was :data:`SYNC_INTERVAL_S` ago)."""
        if text:
            self._write(text)

    def sync(self) -> None:
        """fsync the rows appended since the last one (when the run ends)."""
        if not self._unsynced:
            return
        try:
            fd = os.open(self.path, os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0))
            try:
                os.fsync(fd)
            finally:
                os.close(fd)
        except OSError as exc:
            raise OutputError(f"{self.path}: cannot write ({exc.strerror or exc})") from None
        self._synced_at, self._unsynced = time.monotonic(), False

    @staticmethod
    def read(path: Path):
        import pandas as pd

        data = Path(path).read_bytes()
        if data and not data.endswith(b"\n"):
            data = data[: data.rfind(b"\n") + 1]
        # design ids are hex: one that happens to be all digits must not become a number
        return pd.read_csv(io.BytesIO(data), keep_default_na=False, na_values=[""], dtype={"design_id": str})

    @staticmethod
    def done_designs(path: Path, columns: list[str], expected: dict[int, str], should_stop=None) -> set[int]:
        """The design indices already in ``path``, after checking every row can be trusted.

        A row is trusted when the header is this sweep's, the row has every column, its
        ``design_index`` is a design of this sweep whose ``design_id`` it carries, its status is
        one of ``ok``, ``invalid``, ``failed``, and no design (index) appears twice; two designs
        may share an id (a Sobol' sample of discrete values repeats designs). The last line may
        be cut short by a kill; it is dropped.

        ``should_stop`` is polled as the file is read: a stop request raises KeyboardInterrupt
        (nothing is written while reading).

        Raises
        ------
        OutputError
            Naming the file and line of the first row that cannot be trusted.
        """
        path = Path(path)
        lines = _stream_results_lines(path, max_bytes=results_size_bound(len(expected), columns))
        first = next(lines, None)
        if first is None:
            return set()
        reader = csv.reader(itertools.chain([first], lines))
        header = next(reader)
        if header != columns:
            raise OutputError(f"{path}:1: the header is not this sweep's columns; refusing to resume")
        i_index, i_id, i_status = (columns.index(c) for c in ("design_index", "design_id", "status"))
        seen: set[int] = set()
        for lineno, row in enumerate(reader, start=2):
            if should_stop is not None and lineno % 4096 == 0 and should_stop():
                raise KeyboardInterrupt
            where = f"{path}:{lineno}"
            if len(row) != len(columns):
                raise OutputError(f"{where}: {len(row)} fields, expected {len(columns)}; refusing to resume")
            try:
                index = int(row[i_index])
            except ValueError:
                raise OutputError(
                    f"{where}: design_index is not a whole number; refusing to resume"
                ) from None
            if expected.get(index) != row[i_id]:
                raise OutputError(f"{where}: design {index} is not this sweep's design {row[i_id]!r}"[:200])
            if row[i_status] not in ("ok", "invalid", "failed"):
                raise OutputError(f"{where}: unknown status; refusing to resume")
            if index in seen:
                raise OutputError(f"{where}: design {index} appears twice; refusing to resume")
            seen.add(index)
        return seen

    def finalize_sorted(self) -> None:
        """Rewrite sorted by design order (atomically, lines kept byte for byte), once the
        sweep is complete; a file in order already is left as it is (its last rows synced). A
        file over :data:`SORT_IN_MEMORY_BYTES` is checked by streaming or sorted in runs of
        :data:`SORT_RUN_LINES` lines merged from temporary files, so that its size does not
        bound memory."""
        from .io import atomic_write_bytes

        self._repair()
        if self.path.stat().st_size > SORT_IN_MEMORY_BYTES:
            self._external_sort()
            self.sync()
            return
        data = self.path.read_bytes()
        lines = data.split(b"\n")
        header, body = lines[0], [ln for ln in lines[1:] if ln]
        body.sort(key=lambda ln: int(ln.split(b",", 1)[0]))
        text = b"\n".join([header, *body]) + b"\n"
        if text == data:  # in order already (one worker): its rows only need to reach the disk
            self.sync()
            return
        atomic_write_bytes(self.path, text)
        self._unsynced = False

    def _external_sort(self) -> None:
        import heapq
        import tempfile

        from .io import atomic_write_chunks

        def key(line: bytes) -> int:
            return int(line.split(b",", 1)[0])

        with open(self.path, "rb") as fh:
            header = fh.readline()
            last, ordered = -1, True
            for line in fh:
                if line.strip() and key(line) < last:
                    ordered = False
                    break
                if line.strip():
                    last = key(line)
        if ordered:
            return
        with tempfile.TemporaryDirectory(dir=self.path.parent, prefix=".sort-") as tmp:
            runs = []
            with open(self.path, "rb") as fh:
                fh.readline()
                while block := [ln for ln in itertools.islice(fh, SORT_RUN_LINES) if ln.strip()]:
                    block.sort(key=key)
                    run = Path(tmp) / f"run{len(runs)}"
                    run.write_bytes(b"".join(ln if ln.endswith(b"\n") else ln + b"\n" for ln in block))
                    runs.append(run)
            handles = [open(r, "rb") for r in runs]  # noqa: SIM115 - closed below
            try:
                atomic_write_chunks(self.path, itertools.chain([header], heapq.merge(*handles, key=key)))
            finally:
                for h in handles:
                    h.close()

    @staticmethod
    def read_chunks(path: Path, chunksize: int):
        """:meth:`read` in tables of ``chunksize`` rows (a whole file, after the run)."""
        import pandas as pd

        return pd.read_csv(
            path, keep_default_na=False, na_values=[""], dtype={"design_id": str}, chunksize=chunksize
        )


#: results.csv larger than this is sorted by merging sorted runs from temporary files
SORT_IN_MEMORY_BYTES = 64 * 2**20
#: lines per sorted run of that merge
SORT_RUN_LINES = 40_000
#: a sweep of more designs than this is summarised by reading results.csv in chunks, and its
#: figures and sample statistics come from a random subsample (:func:`large_results`)
LARGE_RESULTS_ROWS = 100_000
#: rows per chunk of that reading
SUMMARY_CHUNK_ROWS = 50_000
#: designs in the subsample of a large sweep's figures and statistics (seed 0, design order)
SUBSAMPLE_ROWS = 20_000


def large_results(path: Path, spec, n_designs: int):
    """What a sweep of more than :data:`LARGE_RESULTS_ROWS` designs reports, read in chunks of
    :data:`SUMMARY_CHUNK_ROWS` rows so that memory does not grow with the designs:
    (the subsample table, the designs counted, status counts, the smallest and largest of each
    metric over every design, the first design's reason).

    The subsample is :data:`SUBSAMPLE_ROWS` designs drawn at random (seed 0) without
    replacement, in design order; the figures and a sampled sweep's statistics are drawn from
    it. The extremes are exact over every design; designs tying for one are counted per chunk
    (to 1e-12 of each chunk's extreme) and represented by the one with the lowest parameter
    values, as :func:`flapcli.study.sweep.summarize` does for a whole table."""
    import pandas as pd

    from ..study.sweep import _FIXED_COLUMNS, summarize

    params = list(spec.paths)
    m = min(SUBSAMPLE_ROWS, n_designs)
    pick = None if m >= n_designs else np.sort(np.random.default_rng(0).choice(n_designs, m, replace=False))
    parts, counts = [], {}
    extremes: dict[str, list] = {}
    order: list[str] = []
    first_reason, rows = None, 0
    fixed = {*_FIXED_COLUMNS, *params}
    for chunk in ResultsCSV.read_chunks(path, SUMMARY_CHUNK_ROWS):
        rows += len(chunk)
        if first_reason is None and len(chunk):
            first_reason = str(chunk["reason"].iloc[0])
        for k, v in chunk["status"].value_counts().items():
            counts[k] = counts.get(k, 0) + int(v)
        parts.append(chunk if pick is None else chunk[np.isin(chunk["design_index"].to_numpy(), pick)])
        metrics = [c for c in chunk.columns if c not in fixed and chunk[c].dtype.kind in "fi"]
        for r in summarize(chunk, metrics, params):
            if r["metric"] not in extremes:
                order.append(r["metric"])
            extremes.setdefault(r["metric"], []).append(r)
    best_worst = [_combine_extremes(extremes[c], params) for c in order]
    counts = dict(sorted(counts.items(), key=lambda kv: -kv[1]))
    table = pd.concat(parts, ignore_index=True) if parts else pd.DataFrame()
    return table, rows, counts, best_worst, first_reason


def _combine_extremes(rows: list[dict], params: list[str]) -> dict:
    """One :func:`summarize` row from those of the chunks of a table."""
    out = dict(rows[0])
    for side, pick in (("min", min), ("max", max)):
        value = pick(r[side] for r in rows)
        tied = [r for r in rows if abs(r[side] - value) <= 1e-12 * max(abs(value), 1e-300)]
        best = min(tied, key=lambda r: (*(r[f"{side}_parameters"][p] for p in params), r[f"{side}_design"]))
        out[side] = best[side]
        out[f"{side}_design"] = best[f"{side}_design"]
        out[f"{side}_parameters"] = best[f"{side}_parameters"]
        out[f"{side}_ties"] = sum(r[f"{side}_ties"] for r in tied)
    return out


# --------------------------------------------------------------------------- display
def parameter_display(p) -> tuple[str, str, float]:
    """(label, unit, factor from SI) of a swept parameter: the unit its sweep file wrote it in
    (``mm``, ``deg``, ``mg``, ``Hz``), or a designer's unit for its kind when the file gave bare
    SI numbers."""
    from ..config.units import parse_quantity
    from ..study.parameters import MISSION_PARAMETERS, sweepable_parameters
    from .optimize import parameter_name, variable_display

    kinds = {**sweepable_parameters(), **{k: v[:2] for k, v in MISSION_PARAMETERS.items()}}
    kind, stored = kinds.get(p.path, ("number", ""))
    if p.unit:
        try:
            return parameter_name(p.path), p.unit, 1.0 / parse_quantity(f"1 {p.unit}", kind, stored)
        except (ValueError, ZeroDivisionError):
            pass
    return variable_display(p.path)


def plotted_metrics(spec, df) -> tuple[list[str], list[str]]:
    """(the metric columns a sweep's figures draw, those left out as constant): the sweep's
    ``plots:`` or the key columns of its metrics, among the columns with a value; a column
    constant to 1e-9 of its size over the designs with status ok is not drawn."""
    from ..study.metrics import METRICS
    from ..study.sweep import is_constant

    ok = df[df["status"] == "ok"]
    wanted = list(spec.plots or [c for m in spec.metrics for c in METRICS[m].key_columns])
    drawn, constant = [], []
    for c in dict.fromkeys(wanted):
        if c not in ok.columns or ok[c].dtype.kind not in "fiu":
            continue
        v = ok[c].replace([np.inf, -np.inf], np.nan).dropna()
        if v.empty:
            continue
        (constant if is_constant(v) else drawn).append(c)
    return drawn, constant


def _label(name: str) -> tuple[str, str, float]:
    from .optimize import metric_display

    return metric_display(name)


def _axis(label: str, unit: str) -> str:
    return f"{label} [{unit}]" if unit else label


def _plain(ax) -> None:
    """No offset notation ('1e-7 + 120'); a metric of 1e-10 keeps its multiplier."""
    for axis in (ax.xaxis, ax.yaxis):
        fmt = axis.get_major_formatter()
        if hasattr(fmt, "set_useOffset"):
            fmt.set_useOffset(False)


def _title(spec, what: str) -> str:
    from .figures import user_text

    return f"{user_text(spec.name)} ({spec.design}, {_n_designs(spec)}): {what}"


def _n_designs(spec) -> str:
    from ..study.designs import design_sequence

    try:
        return f"{len(design_sequence(spec))} designs"
    except (ValueError, MemoryError):  # pragma: no cover - a design the reader let through
        return "designs"


# --------------------------------------------------------------------------- figures
def sweep_figures(df, spec, stats=None):
    """Yield (name, figure) for a finished sweep (drawing only; ``stats`` is
    :func:`flapcli.study.sweep.sample_statistics` of a sampled sweep). Parameters are drawn in the
    units the sweep file used, metrics in a designer's units, only the metrics
    :func:`plotted_metrics` chooses: a sampled sweep (lhs, random) gets histograms with mean,
    sigma and percentiles, the correlation of every metric with every parameter and each metric
    against its most correlated parameter; a grid of one parameter line plots, of two a heat map
    per metric, of more the main effects; a sobol sweep each metric against each parameter."""
    for name, draw, _ in sweep_figure_plan(df, spec, stats):
        yield name, draw()


def sweep_figure_plan(df, spec, stats=None) -> list[tuple[str, Callable[[], Any], int]]:
    """The figures :func:`sweep_figures` draws, not drawn yet: (name, a function drawing it, its
    number of panels), in order (what figure processes share out among themselves:
    :mod:`flapcli.report.sweep_figure_workers`)."""
    ok = df[df["status"] == "ok"]
    metrics, _ = plotted_metrics(spec, df)
    params = list(spec.parameters)
    if ok.empty or not metrics:
        return []
    n = len(metrics)
    plan: list[tuple[str, Callable[[], Any], int]] = []
    if spec.sampled and "fly_status" in ok and ok["fly_status"].notna().any():
        plan.append(("tracking_errors", lambda: tracking_figure(spec, ok), 2))
    if spec.sampled and stats is not None:
        plan.append(("histograms", lambda: histogram_figure(spec, ok, metrics, stats), n))
        plan.append(("correlations", lambda: correlation_figure(spec, metrics, stats), 2))
        plan.append(("scatter", lambda: strongest_scatter_figure(spec, ok, metrics, stats), n))
    elif spec.design == "grid" and len(params) == 1:
        name = "metrics_vs_" + params[0].path.replace(".", "_")
        plan.append((name, lambda: line_figure(spec, ok, metrics), n))
    elif spec.design == "grid" and len(params) == 2:
        for m in metrics:
            plan.append((f"heatmap_{m}", functools.partial(heatmap_figure, spec, ok, m), 1))
    elif spec.design == "grid":
        plan.append(("main_effects", lambda: main_effects_figure(spec, ok, metrics), n * len(params)))
    else:
        plan.append(("scatter", lambda: scatter_grid_figure(spec, ok, metrics), n * len(params)))
    return [(name, functools.partial(_at_saved_resolution, draw), w) for name, draw, w in plan]


def _at_saved_resolution(draw: Callable[[], Any]):
    """The figure ``draw()`` makes, at the resolution it is saved at (:data:`SWEEP_FIGURE_DPI`):
    its layout's renderer then draws it (its texts measured once, not at 100 dpi for the
    layout and again at 120 for the file)."""
    fig = draw()
    fig.set_dpi(SWEEP_FIGURE_DPI)
    return fig


#: The resolution of a sweep's PNG figures (dots per inch)
SWEEP_FIGURE_DPI = 120


def save_sweep_figures(folder: Path, plan, formats: tuple[str, ...] = ("png",)) -> list[str]:
    """Draw the figures of ``plan`` (entries of :func:`sweep_figure_plan`) and write each into
    ``folder`` atomically, one file per format; returns the names written. Each text is laid
    out once per figure (:func:`flapcli.report.figures.text_layouts_once`: the same files)."""
    from .figures import close, text_layouts_once
    from .io import atomic_savefig

    names: list[str] = []
    with text_layouts_once() as forget:
        for name, draw, _ in plan:
            fig = draw()
            names += atomic_savefig(Path(folder) / f"{name}.png", fig, formats, dpi=SWEEP_FIGURE_DPI)
            close(fig)
            forget()
    return names


def line_figure(spec, ok, metrics):
    from .figures import plt

    p = spec.parameters[0]
    pl, pu, pf = parameter_display(p)
    n = len(metrics)
    fig, axs = plt.subplots(
        n, 1, figsize=(7.5, 1.9 * n + 0.9), sharex=True, squeeze=False, layout="constrained"
    )
    s = ok.sort_values(p.path)
    for ax, m in zip(axs[:, 0], metrics, strict=True):
        ml, mu, mf = _label(m)
        ax.plot(s[p.path] * pf, s[m] * mf, "o-", ms=3.5, lw=1.2)
        ax.set_ylabel(_axis(ml, mu), fontsize=8)
        ax.grid(alpha=0.3)
        _plain(ax)
    axs[-1, 0].set_xlabel(_axis(pl, pu))
    fig.suptitle(_title(spec, f"metrics against {pl}"), fontsize=10)
    return fig


def heatmap_figure(spec, ok, m):
    from .figures import plt

    a, b = spec.parameters
    al, au, af = parameter_display(a)
    bl, bu, bf = parameter_display(b)
    ml, mu, mf = _label(m)
    piv = ok.pivot_table(index=b.path, columns=a.path, values=m)
    fig, ax = plt.subplots(figsize=(6.8, 5.0), layout="constrained")
    X, Y, Z = piv.columns.values * af, piv.index.values * bf, piv.values * mf
    im = ax.pcolormesh(X, Y, Z, shading="nearest")
    if min(Z.shape) >= 3 and np.isfinite(Z).sum() >= 9:
        cs = ax.contour(X, Y, np.ma.masked_invalid(Z), levels=6, colors="w", linewidths=0.6, alpha=0.8)
        ax.clabel(cs, fontsize=7, fmt="%.4g")
    cb = fig.colorbar(im, ax=ax, label=_axis(ml, mu))
    cb.formatter.set_useOffset(False)
    cb.update_ticks()
    ax.set_xlabel(_axis(al, au))
    ax.set_ylabel(_axis(bl, bu))
    _plain(ax)
    # over the figure, wrapped, not over the axes: a long name ran off the figure's left edge
    fig.suptitle(textwrap.fill(_title(spec, f"{ml} ({m})"), 70), fontsize=10)
    return fig


def _metric_by_parameter(spec, metrics, draw, what: str):
    """A grid of panels, a row per metric and a column per parameter (display units), each
    drawn by ``draw(ax, parameter, metric, parameter factor, metric factor)``."""
    from .figures import plt

    params = list(spec.parameters)
    fig, axs = plt.subplots(
        len(metrics),
        len(params),
        figsize=(2.9 * len(params) + 0.8, 2.0 * len(metrics) + 0.9),
        squeeze=False,
        layout="constrained",
    )
    for i, m in enumerate(metrics):
        ml, mu, mf = _label(m)
        for j, p in enumerate(params):
            pl, pu, pf = parameter_display(p)
            ax = axs[i, j]
            draw(ax, p, m, pf, mf)
            ax.grid(alpha=0.3)
            _plain(ax)
            if i == len(metrics) - 1:
                ax.set_xlabel(_axis(pl, pu), fontsize=8)
            if j == 0:
                ax.set_ylabel(_axis(ml, mu), fontsize=7)
    fig.suptitle(_title(spec, what), fontsize=10)
    return fig


def main_effects_figure(spec, ok, metrics):
    """Each metric's mean over the other parameters against each parameter's grid values."""

    def draw(ax, p, m, pf, mf):
        g = ok.groupby(p.path)[m].mean()
        ax.plot(g.index.values * pf, g.values * mf, "o-", ms=3, lw=1.1)

    return _metric_by_parameter(spec, metrics, draw, "main effects (mean over the other parameters)")


def scatter_grid_figure(spec, ok, metrics):
    """Each metric against each parameter, every design a dot (sobol samples)."""

    def draw(ax, p, m, pf, mf):
        ax.plot(ok[p.path] * pf, ok[m] * mf, "o", ms=2.5, alpha=0.35, mew=0)

    return _metric_by_parameter(spec, metrics, draw, "every design, each metric against each parameter")


# --------------------------------------------------------------------------- panels made ahead
def _histogram_grid(n: int) -> tuple[tuple, dict]:
    ncol = 2 if n > 1 else 1
    nrow = -(-n // ncol)
    return (nrow, ncol), {
        "figsize": (6.2 * ncol, 2.9 * nrow + 0.8),
        "squeeze": False,
        "layout": "constrained",
    }


def _strongest_grid(n: int) -> tuple[tuple, dict]:
    ncol = 3 if n > 2 else n
    nrow = -(-n // ncol)
    return (nrow, ncol), {
        "figsize": (4.3 * ncol, 3.2 * nrow + 0.7),
        "squeeze": False,
        "layout": "constrained",
    }


def _correlation_grid(n_params: int, n_metrics: int) -> tuple[tuple, dict]:
    return (), {"figsize": (1.5 * n_params + 4.6, 0.42 * n_metrics + 2.0), "layout": "constrained"}


_TRACKING_GRID: tuple[tuple, dict] = (
    (1, 2),
    {"figsize": (11.0, 3.9), "squeeze": False, "layout": "constrained"},
)

#: ticks made ahead on each axis of a prepared panel (a panel draws 5 to 9)
PREPARED_TICKS = 10
#: panels made ahead by :func:`prepare_sweep_figures`, by their plt.subplots arguments
_PREPARED: dict[str, list] = {}


def _grid_key(args: tuple, kwargs: dict) -> str:
    return repr((args, sorted(kwargs.items())))


def _subplots(*args, **kwargs):
    """``plt.subplots(*args, **kwargs)``: panels made ahead with these arguments
    (:func:`prepare_sweep_figures`), or made now (the same calls: the same figure)."""
    from .figures import plt

    ready = _PREPARED.get(_grid_key(args, kwargs))
    if ready:
        return ready.pop()
    return plt.subplots(*args, **kwargs)


def prepare_sweep_figures(spec) -> None:
    """Make ahead the empty panels, with their usual ticks, of the figures a sampled sweep
    draws when every metric it names has values: what a figure process does while the sweep
    still runs. A figure whose metrics turn out fewer (a constant one left out) makes its own."""
    from ..study.metrics import METRICS
    from .figures import plt

    if not spec.sampled:
        return
    n = len(dict.fromkeys(spec.plots or [c for m in spec.metrics for c in METRICS[m].key_columns]))
    if not n:
        return
    grids = [_histogram_grid(n), _correlation_grid(len(spec.parameters), n), _strongest_grid(n)]
    if "fly" in spec.metrics:
        grids.append(_TRACKING_GRID)
    for args, kwargs in grids:
        fig, axs = plt.subplots(*args, **kwargs)
        for ax in fig.axes:  # the ticks a panel usually draws (made as drawing would make them)
            ax.xaxis.get_major_ticks(PREPARED_TICKS)
            ax.yaxis.get_major_ticks(PREPARED_TICKS)
        _PREPARED.setdefault(_grid_key(args, kwargs), []).append((fig, axs))
    _first_uses(spec)


def _first_uses(spec) -> None:
    """What a process pays the first time it writes a sweep's report, paid ahead (0.1-0.2 s of
    CPU, a fifth of the report after the last row here): the modules its tables and figures
    import on first use (PIL's image plugins at the first PNG, pyarrow's pandas shims at the
    first record, the metrics' display names, statistics for the titles), mathtext's parser
    and fonts, laid out for the parameters' names as the figures write them, and the titles'
    design count. Nothing drawn or written; the same files after it."""
    import io

    import pandas as pd
    from PIL import Image

    from .figures import close, plt

    Image.preinit()  # the plugins the first savefig loads
    table = pd.read_csv(io.BytesIO(b"a,b\nx,1.5\n"), keep_default_na=False, na_values=[""], dtype={"a": str})
    table.to_dict(orient="records")
    table["a"].value_counts().to_dict()
    if "fly" in spec.metrics:
        from ..control import health  # noqa: F401 - the tracking figure's tolerances
    labels = [_axis(*parameter_display(p)[:2]) for p in spec.parameters]
    labels += [_label(c)[0] for c in spec.plots or ()]
    fig = plt.figure(dpi=SWEEP_FIGURE_DPI)
    try:
        renderer = fig.canvas.get_renderer()
        for text in labels:
            if "$" in text:  # mathtext: the parser is built, and the fonts loaded, at its first text
                fig.text(0, 0, text, fontsize=8).get_window_extent(renderer)
    finally:
        close(fig)
    _n_designs(spec)


def _stat(stats, q: str) -> dict:
    """The row of quantity ``q`` of :func:`flapcli.study.sweep.sample_statistics`' table (or
    of its records, as the summary holds them)."""
    if isinstance(stats, list):
        return next(r for r in stats if r["quantity"] == q)
    return stats[stats["quantity"] == q].iloc[0].to_dict()


def histogram_figure(spec, ok, metrics, stats):
    """One histogram per metric, with its mean, mean -/+ sigma and 5/50/95 percentiles."""
    from matplotlib.ticker import MaxNLocator

    n = len(metrics)
    args, kwargs = _histogram_grid(n)
    nrow, ncol = args
    fig, axs = _subplots(*args, **kwargs)
    for k, m in enumerate(metrics):
        ax = axs[k // ncol, k % ncol]
        ml, mu, mf = _label(m)
        v = ok[m].replace([np.inf, -np.inf], np.nan).dropna().to_numpy(float) * mf
        st = _stat(stats, m)
        bins = int(np.clip(2 * np.sqrt(v.size), 5, 40))
        ax.hist(v, bins=bins, color="C0", alpha=0.55, edgecolor="w")
        mean, sd = st["mean"] * mf, st["std"] * mf
        ax.axvline(mean, color="k", lw=1.6, label="mean")
        if np.isfinite(sd):
            for x in (mean - sd, mean + sd):
                ax.axvline(x, color="k", ls="--", lw=1)
            ax.plot([], [], "k--", lw=1, label="mean -/+ σ")
        for q, ls in (("p5", ":"), ("p50", "-."), ("p95", ":")):
            ax.axvline(st[q] * mf, color="C3", ls=ls, lw=1.2)
        ax.plot([], [], color="C3", ls=":", label="5 and 95 %")
        ax.plot([], [], color="C3", ls="-.", label="median")
        u = f" {mu}" if mu else ""
        ax.set_title(
            f"{ml}: mean {mean:.4g}{u}, σ {sd:.3g}{u}\n5 / 50 / 95 %: {st['p5'] * mf:.4g} / "
            f"{st['p50'] * mf:.4g} / {st['p95'] * mf:.4g}{u}",
            fontsize=8,
        )
        ax.set_xlabel(_axis(ml, mu), fontsize=8)
        ax.set_ylabel("designs")
        ax.yaxis.set_major_locator(MaxNLocator(integer=True))  # counts: whole numbers
        ax.grid(alpha=0.3)
        _plain(ax)
        if k == 0:
            ax.legend(fontsize=7)
    for k in range(n, nrow * ncol):
        axs[k // ncol, k % ncol].set_visible(False)
    fig.suptitle(_title(spec, f"distribution of the metrics ({len(ok)} designs with status ok)"), fontsize=10)
    return fig


#: colours of the flights' statuses in :func:`tracking_figure`
STATUS_COLOURS = {"ok": "C2", "degraded": "C1", "diverged": "C3", "interrupted": "C7"}


def tracking_figure(spec, ok):
    """The distribution of the flights' largest position and attitude errors of a sampled
    flight sweep, stacked by ``fly_status``, with the mission's tolerance drawn (and the share
    of the flights within it). A flight that diverged is drawn at its error when it stopped."""
    import math

    from matplotlib.ticker import MaxNLocator

    from ..control.health import DEFAULT_TOLERANCE

    ctl = getattr(spec.mission, "controller", None)
    tol = getattr(ctl, "tolerance", None)
    tol_pos = tol.position if tol is not None else DEFAULT_TOLERANCE["position"]
    tol_att = tol.attitude if tol is not None else DEFAULT_TOLERANCE["attitude"]
    panels = [
        ("fly_max_position_error_m", "largest position error", "mm", 1e3, tol_pos * 1e3),
        ("fly_max_attitude_error_deg", "largest attitude error", "deg", 1.0, math.degrees(tol_att)),
    ]
    fig, axs = _subplots(*_TRACKING_GRID[0], **_TRACKING_GRID[1])
    status = ok["fly_status"].fillna("").astype(str)
    n = int((status != "").sum())
    for ax, (col, label, unit, f, tol_v) in zip(axs[0], panels, strict=True):
        if col not in ok:
            ax.set_visible(False)
            continue
        v = ok[col].to_numpy(float) * f
        fin = np.isfinite(v)
        if not fin.any():
            ax.set_visible(False)
            continue
        hi = max(float(np.max(v[fin])), tol_v) * 1.05
        bins = np.linspace(0.0, hi, int(np.clip(2 * np.sqrt(fin.sum()), 8, 40)) + 1)
        groups, labels, colours = [], [], []
        for st in [*STATUS_COLOURS, *sorted(set(status) - set(STATUS_COLOURS) - {""})]:
            sel = fin & (status == st).to_numpy()
            if sel.any():
                groups.append(np.minimum(v[sel], hi))
                labels.append(f"{st} ({int(sel.sum())})")
                colours.append(STATUS_COLOURS.get(st, "C0"))
        ax.hist(groups, bins=bins, stacked=True, color=colours, label=labels, edgecolor="w")
        within = float(np.mean(v[fin] <= tol_v))
        ax.axvline(tol_v, color="k", lw=1.6, ls="--", label=f"tolerance {tol_v:.3g} {unit}")
        ax.set_title(
            f"{label}: {100 * within:.3g} % of {int(fin.sum())} flights within the tolerance", fontsize=9
        )
        ax.set_xlabel(f"{label} [{unit}]", fontsize=8)
        ax.set_ylabel("flights")
        ax.yaxis.set_major_locator(MaxNLocator(integer=True))
        ax.grid(alpha=0.3)
        _plain(ax)
        ax.legend(fontsize=7)
    fig.suptitle(_title(spec, f"tracking errors of {n} flights (fly_design: {spec.fly_design})"), fontsize=10)
    return fig


def correlation_figure(spec, metrics, stats):
    """Pearson correlation of every drawn metric (rows) with every parameter (columns)."""

    params = [p.path for p in spec.parameters]
    M = np.array([[_stat(stats, m)[f"corr_{p}"] for p in params] for m in metrics], float)
    args, kwargs = _correlation_grid(len(params), len(metrics))
    fig, ax = _subplots(*args, **kwargs)
    im = ax.imshow(M, cmap="RdBu_r", vmin=-1, vmax=1, aspect="auto")
    ax.set_xticks(range(len(params)), [_axis(*parameter_display(p)[:2]) for p in spec.parameters], fontsize=8)
    ax.set_yticks(range(len(metrics)), [_label(m)[0] for m in metrics], fontsize=8)
    for i in range(M.shape[0]):
        for j in range(M.shape[1]):
            txt = "-" if not np.isfinite(M[i, j]) else f"{M[i, j]:+.2f}"
            ax.text(j, i, txt, ha="center", va="center", fontsize=8, color="w" if abs(M[i, j]) > 0.6 else "k")
    fig.colorbar(im, ax=ax, label="Pearson correlation")
    ax.set_title(_title(spec, "correlation of each metric with each parameter"), fontsize=9)
    return fig


def strongest_scatter_figure(spec, ok, metrics, stats):
    """Each metric against the parameter it correlates with most, with the least-squares line."""

    params = list(spec.parameters)
    n = len(metrics)
    args, kwargs = _strongest_grid(n)
    nrow, ncol = args
    fig, axs = _subplots(*args, **kwargs)
    for k, m in enumerate(metrics):
        ax = axs[k // ncol, k % ncol]
        st = _stat(stats, m)
        r = np.array([st[f"corr_{p.path}"] for p in params], float)
        j = int(np.nanargmax(np.abs(np.nan_to_num(r, nan=0.0))))
        p = params[j]
        pl, pu, pf = parameter_display(p)
        ml, mu, mf = _label(m)
        x, y = ok[p.path].to_numpy(float) * pf, ok[m].to_numpy(float) * mf
        fin = np.isfinite(x) & np.isfinite(y)
        ax.plot(x[fin], y[fin], "o", ms=4, alpha=0.6, mew=0)
        if fin.sum() > 2 and np.isfinite(r[j]):
            c = np.polyfit(x[fin], y[fin], 1)
            xs = np.linspace(x[fin].min(), x[fin].max(), 2)
            ax.plot(xs, np.polyval(c, xs), "k-", lw=1, label=f"least squares, r = {r[j]:+.2f}")
            ax.legend(fontsize=7)
        ax.set_xlabel(_axis(pl, pu), fontsize=8)
        ax.set_ylabel(_axis(ml, mu), fontsize=8)
        ax.grid(alpha=0.3)
        _plain(ax)
    for k in range(n, nrow * ncol):
        axs[k // ncol, k % ncol].set_visible(False)
    fig.suptitle(_title(spec, "each metric against the parameter it correlates with most"), fontsize=10)
    return fig


# --------------------------------------------------------------------------- terminal
def design_text(spec, params_si: dict) -> str:
    """A design named by its parameter values in the file's units: ``'12 mm, 3.2 mm'`` (the
    order of ``spec.parameters``)."""
    parts = []
    for p in spec.parameters:
        _, u, f = parameter_display(p)
        v = params_si.get(p.path)
        parts.append("-" if v is None else f"{v * f:.3g} {u}".strip())
    return ", ".join(parts)


def _ties(n) -> str:
    """`` (ties)`` after a design that shares its extreme with others (the lowest named)."""
    return " (ties)" if n is not None and n > 1 else ""


def extremes_rows(spec, summary: dict, metrics: list[str]) -> list[tuple[str, str, str, str, str]]:
    """(metric [unit], smallest, its design, largest, its design) of the drawn metrics, in
    display units, designs named by their parameter values; a design that ties with others for
    the extreme is the one with the lowest parameter values, marked ``(ties)``."""
    rows = []
    by_metric = {r["metric"]: r for r in summary["best_worst"]}
    for m in metrics:
        r = by_metric.get(m)
        if r is None:
            continue
        ml, mu, mf = _label(m)
        rows.append(
            (
                _axis(ml, mu),
                f"{r['min'] * mf:.4g}",
                design_text(spec, r.get("min_parameters") or {}) + _ties(r.get("min_ties")),
                f"{r['max'] * mf:.4g}",
                design_text(spec, r.get("max_parameters") or {}) + _ties(r.get("max_ties")),
            )
        )
    return rows


def statistics_rows(spec, stats, metrics: list[str]) -> list[tuple[str, ...]]:
    """(metric [unit], mean, sigma, 5 %, 50 %, 95 %) of the drawn metrics, in display units
    (``stats``: the statistics table, or the summary's records of it)."""
    rows = []
    for m in metrics:
        st = _stat(stats, m)
        ml, mu, mf = _label(m)
        rows.append((_axis(ml, mu), *(f"{st[k] * mf:.4g}" for k in ("mean", "std", "p5", "p50", "p95"))))
    return rows
