"""Tables written fast and atomically: CSV formatted by row templates (not pandas' per-cell
path), or Parquet through pyarrow (the optional ``parquet`` extra), in chunks as they come.

A :class:`TableWriter` writes into a hidden temporary file beside its target and renames it
into place on :meth:`~TableWriter.commit`; until then a reader sees the old file or none, and
:meth:`~TableWriter.abort` (or an error) removes the temporary file. A table streamed over a
long run writes into ``<name>.partial`` instead, in plain sight: if the run dies (even by
SIGKILL) what was written stays there, named for what it is. CSV floats carry 10
significant digits (``%.10g``), missing values are empty, as pandas writes them.
"""

from __future__ import annotations

import math
import os
import tempfile
from pathlib import Path

import numpy as np

from ..errors import OutputError
from .io import file_mode

#: Suffix of a streamed table while it is written (and of what a failed run leaves).
PARTIAL_SUFFIX = ".partial"

#: Table formats, and the file suffix of each.
TABLE_FORMATS = {"csv": ".csv", "parquet": ".parquet"}


def parquet_available() -> bool:
    """Whether pyarrow (the ``parquet`` extra) is installed."""
    import importlib.util

    return importlib.util.find_spec("pyarrow") is not None


def _cell_format(values: np.ndarray) -> str:
    if values.dtype == np.bool_:
        return "%s"
    if np.issubdtype(values.dtype, np.integer):
        return "%d"
    return "%.10g"


def format_csv_rows(columns: dict[str, np.ndarray]) -> str:
    """CSV text (no header) of equal-length numeric columns: one ``%``-template per row,
    floats to 10 significant digits, NaN as an empty cell, booleans as True/False."""
    arrays = [np.asarray(v) for v in columns.values()]
    if not arrays or arrays[0].size == 0:
        return ""
    template = ",".join(_cell_format(a) for a in arrays) + "\n"
    rows = zip(*(a.tolist() for a in arrays), strict=True)
    text = "".join(map(template.__mod__, rows))
    return text.replace("nan", "") if "nan" in text else text


class TableWriter:
    """A table written in chunks of named columns, committed atomically.

    Parameters
    ----------
    path : Path
        The target (its suffix is not checked).
    fmt : str
        ``csv`` or ``parquet`` (:data:`TABLE_FORMATS`).
    partial : bool
        Write into ``<path>.partial`` (visible) rather than a hidden temporary file; a failed
        run keeps it (:meth:`abort` with ``keep``).

    Raises
    ------
    OutputError
        When the file cannot be written, naming it; when Parquet is asked for without pyarrow.
    """

    def __init__(self, path: Path, fmt: str = "csv", partial: bool = False):
        if fmt not in TABLE_FORMATS:
            raise ValueError(f"unknown table format {fmt!r}")
        if fmt == "parquet" and not parquet_available():
            raise OutputError(f"{path}: Parquet needs pyarrow (pip install 'flapcli[parquet]')")
        self.path = Path(path)
        self.fmt = fmt
        self.columns: list[str] | None = None
        self.rows = 0
        self._pq = None
        self._schema = None
        try:
            if partial:
                self._tmp = str(self.path.with_name(self.path.name + PARTIAL_SUFFIX))
                flags = os.O_WRONLY | os.O_CREAT | os.O_TRUNC | getattr(os, "O_NOFOLLOW", 0)
                fd = os.open(self._tmp, flags, 0o666)
            else:
                prefix = f".{self.path.name}."
                fd, self._tmp = tempfile.mkstemp(dir=self.path.parent, prefix=prefix, suffix=".tmp")
            self._fh = os.fdopen(fd, "wb")
        except OSError as exc:
            raise OutputError(f"{self.path}: cannot write ({exc.strerror or exc})") from None

    def _fail(self, exc: OSError) -> OutputError:
        self.abort()
        return OutputError(f"{self.path}: cannot write ({exc.strerror or exc})")

    def write(self, columns: dict[str, np.ndarray]) -> None:
        """Append rows: equal-length arrays, the same names in the same order every time."""
        names = list(columns)
        if self.columns is None:
            self.columns = names
            if self.fmt == "csv":
                self._write_bytes((",".join(names) + "\n").encode())
        elif names != self.columns:
            raise ValueError(f"{self.path}: columns changed between chunks")
        n = len(next(iter(columns.values()))) if columns else 0
        if self.fmt == "csv":
            self._write_bytes(format_csv_rows(columns).encode())
        else:
            self._write_parquet(columns)
        self.rows += n

    def _write_bytes(self, data: bytes) -> None:
        try:
            self._fh.write(data)
        except OSError as exc:
            raise self._fail(exc) from None

    def _write_parquet(self, columns: dict[str, np.ndarray]) -> None:
        import pyarrow as pa
        import pyarrow.parquet as pq

        arrays = {k: np.asarray(v) for k, v in columns.items()}
        table = pa.table({k: pa.array(v.tolist()) if v.dtype == object else v for k, v in arrays.items()})
        try:
            if self._pq is None:
                self._schema = table.schema
                self._pq = pq.ParquetWriter(self._fh, table.schema, compression="zstd")
            self._pq.write_table(table.cast(self._schema))
        except OSError as exc:
            raise self._fail(exc) from None

    def commit(self) -> None:
        """Finish the file and rename it into place (a table of no chunk keeps its header, or
        for Parquet an empty table of no columns)."""
        try:
            if self.fmt == "parquet":
                if self._pq is None:
                    self._write_parquet({})
                self._pq.close()
            self._fh.flush()
            os.fchmod(self._fh.fileno(), file_mode())
            os.fsync(self._fh.fileno())
            self._fh.close()
            os.replace(self._tmp, self.path)
            self._tmp = None
        except OSError as exc:
            raise self._fail(exc) from None

    def abort(self, keep: bool = False) -> None:
        """Drop the temporary file (the target is left as it was), or with ``keep`` leave a
        ``.partial`` file with what was written."""
        try:
            if not self._fh.closed:
                if keep and self.fmt == "parquet" and self._pq is not None:
                    self._pq.close()  # a readable file of the row groups written
                self._fh.close()
        except OSError:
            pass
        if keep and self._tmp is not None and self._tmp.endswith(PARTIAL_SUFFIX):
            self._tmp = None
        if self._tmp is not None:
            try:
                os.unlink(self._tmp)
            except OSError:
                pass
            self._tmp = None

    def __enter__(self) -> TableWriter:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is None:
            self.commit()
        else:
            self.abort()


class ForkedTableWriter:
    """A :class:`TableWriter` run by a process forked from this one, so that the formatting of
    the chunks (most of a table's cost) runs beside this process's own work: a flight streams
    its history into it as it flies. The same arguments, methods and file as
    :class:`TableWriter`'s: the file is opened here (an error is raised here), :meth:`write`
    hands the chunk to a thread that sends it down a pipe and returns at once (unless the
    writing process is :data:`BACKLOG` chunks behind), :meth:`commit` waits for that process
    to write the rest and rename the file into place, and raises what it could not write.

    The process closes every descriptor it inherited but its pipes and its file (a pipe's
    reader, such as a figure child waiting for the end of its input, must not wait for it),
    ignores Ctrl-C and dies with this process; start it only where a fork is safe
    (:func:`table_writer`). It keeps this process's priority: niced, it would starve on a busy
    machine while this process waits for it at the commit.
    """

    #: Chunks sent and not yet taken before :meth:`write` waits.
    BACKLOG = 4

    def __init__(self, path: Path, fmt: str = "csv", partial: bool = False):
        import queue
        import threading

        self._writer = TableWriter(path, fmt, partial)
        self.path = self._writer.path
        self.rows = 0
        self._report: dict | None = None
        data_r, data_w = os.pipe()
        report_r, report_w = os.pipe()
        parent = os.getpid()
        pid = os.fork()
        if pid == 0:  # the writing process: serve, report, and leave without the parent's exit code
            code = 1
            try:
                os.close(data_w)
                os.close(report_r)
                _serve_table(self._writer, data_r, report_w, parent)
                code = 0
            finally:
                os._exit(code)
        os.close(data_r)
        os.close(report_w)
        self._pid, self._report_r = pid, report_r
        self._writer._fh.close()  # this process's copy (nothing written through it)
        self._queue: queue.Queue = queue.Queue(self.BACKLOG)
        self._sender = threading.Thread(
            target=_send_frames, args=(self._queue, data_w), name="flapcli-table-sender", daemon=True
        )
        self._sender.start()

    def write(self, columns: dict[str, np.ndarray]) -> None:
        """Hand over rows: equal-length arrays, the same names in the same order every time."""
        import pickle

        if self._report is not None:
            raise ValueError(f"{self.path}: the table is closed")
        n = len(next(iter(columns.values()))) if columns else 0
        self._queue.put(pickle.dumps(("rows", columns), protocol=5))
        self.rows += n

    def _finish(self, message: tuple) -> dict:
        """Send the last message, wait for the process and return its report."""
        import json
        import pickle

        if self._report is None:
            self._queue.put(pickle.dumps(message, protocol=5))
            self._queue.put(None)
            self._sender.join()
            chunks = []
            while chunk := os.read(self._report_r, 1 << 16):
                chunks.append(chunk)
            os.close(self._report_r)
            os.waitpid(self._pid, 0)
            try:
                self._report = json.loads(b"".join(chunks).decode() or "{}")
            except ValueError:
                self._report = {}
        return self._report

    def commit(self) -> None:
        """Wait for the rows handed over to be written, and the file renamed into place.

        Raises
        ------
        OutputError
            When the file could not be written (naming it), or the writing process died.
        """
        report = self._finish(("commit", None))
        if "error" in report:
            raise OutputError(report["error"])
        if "rows" not in report:
            self._remove(keep=False)
            raise OutputError(f"{self.path}: cannot write (the process writing it died)")

    def abort(self, keep: bool = False) -> None:
        """Stop writing: the temporary file removed (or, with ``keep``, a ``.partial`` file left
        with what was written)."""
        report = self._finish(("abort", keep))
        if not report:  # the process died before it could act
            self._remove(keep)

    def _remove(self, keep: bool) -> None:
        tmp = self._writer._tmp
        if tmp is not None and not (keep and tmp.endswith(PARTIAL_SUFFIX)):
            try:
                os.unlink(tmp)
            except OSError:
                pass


def _send_frames(frames, fd: int) -> None:
    """The sending thread of a :class:`ForkedTableWriter`: each frame (length first) down the
    pipe ``fd`` until None; when the reader has gone, the rest are taken and dropped."""
    alive = True
    while (frame := frames.get()) is not None:
        if not alive:
            continue
        try:
            view = memoryview(len(frame).to_bytes(8, "little") + frame)
            while view:
                view = view[os.write(fd, view) :]
        except OSError:  # the writing process died: its (missing) report says so
            alive = False
    os.close(fd)


def _serve_table(writer: TableWriter, data_r: int, report_w: int, parent: int) -> None:
    """The forked process of a :class:`ForkedTableWriter`: write the chunks read from
    ``data_r`` into ``writer`` until told to commit or abort (or the pipe closes without a
    word: abort, a ``.partial`` file kept), then report on ``report_w``."""
    import json
    import pickle

    from ..procs import die_with_parent

    die_with_parent(parent)
    keep = {data_r, report_w, writer._fh.fileno()}
    for name in os.listdir("/proc/self/fd"):  # (Linux: the only system that forks one)
        fd = int(name)
        if fd > 2 and fd not in keep:
            try:
                os.close(fd)
            except OSError:
                pass
    null = os.open(os.devnull, os.O_RDWR)  # the terminal is the parent's
    for fd in (0, 1):
        os.dup2(null, fd)
    report: dict = {}
    try:
        with open(data_r, "rb", buffering=1 << 20) as pipe:
            while True:
                head = pipe.read(8)
                if len(head) < 8:  # the parent went without a word
                    writer.abort(keep=True)
                    break
                kind, payload = pickle.loads(pipe.read(int.from_bytes(head, "little")))
                if kind == "rows":
                    writer.write(payload)
                elif kind == "commit":
                    writer.commit()
                    report = {"rows": writer.rows}
                    break
                else:
                    writer.abort(keep=bool(payload))
                    report = {"aborted": True}
                    break
    except OutputError as exc:  # (the writer has removed its file)
        report = {"error": str(exc)}
    except BaseException as exc:
        writer.abort(keep=True)
        report = {"error": f"{writer.path}: cannot write ({type(exc).__name__}: {exc})"}
    os.write(report_w, json.dumps(report).encode())


def table_writer(path: Path, fmt: str = "csv", partial: bool = False, fork: bool | None = None):
    """A :class:`ForkedTableWriter` when ``fork`` (default: when this process may fork,
    :func:`flapcli.procs.fork_is_safe`), else a :class:`TableWriter`: the same file."""
    if fork is None:
        from ..procs import fork_is_safe

        fork = fork_is_safe()
    return ForkedTableWriter(path, fmt, partial) if fork else TableWriter(path, fmt, partial)


def write_table(path: Path, columns: dict[str, np.ndarray], fmt: str = "csv", chunk: int = 65536) -> None:
    """Write a whole table of named columns atomically, in chunks of ``chunk`` rows."""
    n = len(next(iter(columns.values()))) if columns else 0
    with TableWriter(path, fmt) as w:
        for i in range(0, max(n, 1), chunk):
            w.write({k: np.asarray(v)[i : i + chunk] for k, v in columns.items()})


def records_to_columns(rows: list[dict], columns: list[str] | None = None) -> dict[str, np.ndarray]:
    """Columns of records (dicts), missing values NaN (floats) or None (objects)."""
    columns = columns or list(dict.fromkeys(k for r in rows for k in r))
    out = {}
    for c in columns:
        vals = [r.get(c) for r in rows]
        kinds = {type(v) for v in vals if v is not None}
        numeric = all(issubclass(k, (int, float, np.integer, np.floating)) and k is not bool for k in kinds)
        if kinds and kinds <= {bool, np.bool_} and None not in vals:
            out[c] = np.array(vals, dtype=bool)
        elif kinds and numeric and None not in vals and all(issubclass(k, (int, np.integer)) for k in kinds):
            out[c] = np.array(vals, dtype=np.int64)
        elif kinds and numeric:
            out[c] = np.array([math.nan if v is None else v for v in vals], dtype=float)
        else:
            out[c] = np.array(vals, dtype=object)
    return out
