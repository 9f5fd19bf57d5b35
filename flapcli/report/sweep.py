"""Sweep outputs: an append-only results.csv that is valid after any interruption, figures."""

from __future__ import annotations

import io
import os
from pathlib import Path

import numpy as np

from ..sweep import format_rows

FLY_COLUMNS = [
    "fly_status",
    "fly_reason",
    "fly_simulated_time_s",
    "fly_rms_position_error_m",
    "fly_max_position_error_m",
    "fly_final_position_error_m",
    "fly_trim_frequency_hz",
    "fly_max_abs_bias_deg",
    "fly_max_attitude_error_deg",
    "fly_mean_frequency_hz",
    "fly_limit_cycle_ratio",
    "fly_saturated_fraction",
    "fly_closed_loop_spectral_radius",
    "fly_warnings",
]
KEY_METRICS = [
    "hover_frequency_hz",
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

    A kill can at worst cut the last line short; opening the file again (resume) and
    :meth:`read` drop such a line, so the file always reads as a CSV of complete rows.
    """

    def __init__(self, path: Path, columns: list[str]):
        self.path = Path(path)
        self.columns = columns
        if not self.path.exists() or self.path.stat().st_size == 0:
            self._write(",".join(columns) + "\n", mode="w")
        else:
            self._repair()

    def _write(self, text: str, mode: str = "a") -> None:
        flags = os.O_WRONLY | os.O_CREAT | (os.O_APPEND if mode == "a" else os.O_TRUNC)
        fd = os.open(self.path, flags, 0o644)
        try:
            os.write(fd, text.encode())
            os.fsync(fd)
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
        """Append complete, already formatted lines (one write, then fsync)."""
        self._write(text)

    @staticmethod
    def read(path: Path):
        import pandas as pd

        data = Path(path).read_bytes()
        if data and not data.endswith(b"\n"):
            data = data[: data.rfind(b"\n") + 1]
        return pd.read_csv(io.BytesIO(data), keep_default_na=False, na_values=[""])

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
