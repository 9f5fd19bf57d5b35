"""Sweep outputs: an append-only results.csv that is valid after any interruption, figures."""

from __future__ import annotations

import csv
import errno
import io
import os
from pathlib import Path

import numpy as np

from ..errors import OutputError
from ..sweep import format_rows
from .io import file_mode

KEY_METRICS = [
    "hover_frequency_hz",
    "hover_power_W",
    "power_loading_N_per_W",
    "reynolds_number",
    "condition_number_scaled_bias",
    "sv_bias_6",
    "attainable_My_Nm",
    "attainable_Fy_N",
    "condition_number_scaled_sccpfm",
    "fly_max_position_error_m",
    "fly_final_position_error_m",
]


class ResultsCSV:
    """``results.csv``: header once, then each finished batch appended in one write + fsync.

    Appends loop until every byte is written; if the disk refuses (full, quota), the file is cut
    back to the rows before the batch and :class:`OutputError` says so, so that the file always
    reads as a CSV of complete rows and ``--resume`` continues it. A kill can at worst cut the
    last line short; opening the file again drops such a line. Never written through a symlink.
    """

    def __init__(self, path: Path, columns: list[str]):
        self.path = Path(path)
        self.columns = columns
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
            os.fsync(fd)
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
        data = self.path.read_bytes()
        if data and not data.endswith(b"\n"):
            with open(self.path, "r+b") as fh:
                fh.truncate(data.rfind(b"\n") + 1)

    def append(self, rows: list[dict]) -> None:
        self.append_text(format_rows(rows, self.columns))

    def append_text(self, text: str) -> None:
        """Append complete, already formatted lines (one write loop, then fsync)."""
        if text:
            self._write(text)

    @staticmethod
    def read(path: Path):
        import pandas as pd

        data = Path(path).read_bytes()
        if data and not data.endswith(b"\n"):
            data = data[: data.rfind(b"\n") + 1]
        # design ids are hex: one that happens to be all digits must not become a number
        return pd.read_csv(io.BytesIO(data), keep_default_na=False, na_values=[""], dtype={"design_id": str})

    @staticmethod
    def done_designs(path: Path, columns: list[str], expected: dict[int, str]) -> set[int]:
        """The design indices already in ``path``, after checking every row can be trusted.

        A row is trusted when the header is this sweep's, the row has every column, its
        ``design_index`` is a design of this sweep whose ``design_id`` it carries, its status is
        one of ``ok``, ``invalid``, ``failed``, and no design (index) appears twice; two designs
        may share an id (a Sobol' sample of discrete values repeats designs). The last line may
        be cut short by a kill; it is dropped.

        Raises
        ------
        OutputError
            Naming the file and line of the first row that cannot be trusted.
        """
        path = Path(path)
        try:
            data = path.read_bytes()
        except OSError as exc:
            raise OutputError(f"{path}: cannot read ({exc.strerror or exc})") from None
        if data and not data.endswith(b"\n"):
            data = data[: data.rfind(b"\n") + 1]
        try:
            text = data.decode("utf-8")
        except UnicodeDecodeError:
            raise OutputError(f"{path}: not a results file (not UTF-8 text); refusing to resume") from None
        lines = text.splitlines()
        if not lines:
            return set()
        reader = csv.reader(lines)
        header = next(reader)
        if header != columns:
            raise OutputError(f"{path}:1: the header is not this sweep's columns; refusing to resume")
        i_index, i_id, i_status = (columns.index(c) for c in ("design_index", "design_id", "status"))
        seen: set[int] = set()
        for lineno, row in enumerate(reader, start=2):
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
        sweep is complete."""
        from .io import atomic_write_bytes

        self._repair()
        lines = self.path.read_bytes().split(b"\n")
        header, body = lines[0], [ln for ln in lines[1:] if ln]
        body.sort(key=lambda ln: int(ln.split(b",", 1)[0]))
        atomic_write_bytes(self.path, b"\n".join([header, *body]) + b"\n")


def sweep_figures(df, params: list[str], grid: bool):
    """Yield (name, figure): metrics against the swept parameters (drawing only)."""
    from .figures import plt

    ok = df[df["status"] == "ok"]
    metrics = [m for m in KEY_METRICS if m in ok.columns and ok[m].notna().any()]
    if ok.empty or not metrics:
        return
    if len(params) == 1:
        p = params[0]
        fig, axs = plt.subplots(len(metrics), 1, figsize=(7, 2.2 * len(metrics)), sharex=True)
        axs = np.atleast_1d(axs)
        s = ok.sort_values(p)
        for ax, m in zip(axs, metrics, strict=True):
            ax.plot(s[p], s[m], "o-" if grid else "o", ms=3)
            ax.set_ylabel(m, fontsize=8)
            ax.grid(alpha=0.3)
        axs[-1].set_xlabel(f"{p} [SI]")
        yield "metrics_vs_" + p.replace(".", "_"), fig
    elif len(params) == 2 and grid:
        a, b = params
        for m in metrics:
            piv = ok.pivot_table(index=b, columns=a, values=m)
            fig, ax = plt.subplots(figsize=(6, 4.5))
            im = ax.pcolormesh(piv.columns.values, piv.index.values, piv.values, shading="nearest")
            fig.colorbar(im, ax=ax, label=m)
            ax.set_xlabel(f"{a} [SI]")
            ax.set_ylabel(f"{b} [SI]")
            ax.set_title(m)
            yield f"heatmap_{m}", fig
    else:
        fig, axs = plt.subplots(
            len(metrics), len(params), figsize=(2.6 * len(params), 2.2 * len(metrics)), squeeze=False
        )
        for i, m in enumerate(metrics):
            for j, p in enumerate(params):
                axs[i, j].plot(ok[p], ok[m], ".", ms=2)
                if i == len(metrics) - 1:
                    axs[i, j].set_xlabel(p, fontsize=8)
                if j == 0:
                    axs[i, j].set_ylabel(m, fontsize=7)
        fig.tight_layout()
        yield "scatter_matrix", fig
