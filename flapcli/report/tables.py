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
