"""Sensitivity outputs: sensitivity.csv (one row per metric and parameter) and figures (bar
charts of first-order and total Sobol' indices, a heat map of the total indices).

Figures draw :class:`flapcli.study.sensitivity.SobolResult` objects only.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..study.sensitivity import BAR_METRICS  # noqa: F401 - the bar chart and the CLI read it here
from .io import atomic_savefig, atomic_write_csv
from .optimize import metric_display, parameter_name


def write_sensitivity_csv(path: Path, result) -> None:
    """``sensitivity.csv``: columns metric, parameter, S1, S1_conf, ST, ST_conf."""
    atomic_write_csv(Path(path), result.to_pandas())


def sobol_bar_chart(result, metrics=None, max_panels: int = 6):
    """First-order (S1) and total (ST) indices with 95 % confidence half-widths, one panel
    per metric; by default the key design metrics that vary, up to ``max_panels``."""
    from .figures import plt

    analysed = list(result.analysed)
    if metrics is None:
        metrics = [m for m in BAR_METRICS if m in analysed] or analysed
    metrics = list(metrics)[:max_panels]
    if not metrics:
        return None
    params = list(result.parameters)
    n = len(metrics)
    ncol = 2 if n > 1 else 1
    nrow = -(-n // ncol)
    width = max(4.2, 0.9 * len(params) + 2.0)
    fig, axs = plt.subplots(nrow, ncol, figsize=(width * ncol, 3.1 * nrow + 0.6), squeeze=False)
    x = np.arange(len(params))
    for k, m in enumerate(metrics):
        ax = axs[k // ncol, k % ncol]
        rows = [result.index(m, p) for p in params]
        s1 = np.array([r["S1"] for r in rows])
        st = np.array([r["ST"] for r in rows])
        e1 = np.array([r["S1_conf"] for r in rows])
        et = np.array([r["ST_conf"] for r in rows])
        ax.bar(x - 0.2, s1, 0.4, yerr=e1, capsize=3, label="first order S1", color="C0")
        ax.bar(x + 0.2, st, 0.4, yerr=et, capsize=3, label="total ST", color="C1")
        label, unit, _ = metric_display(m)
        ax.set_title(f"{label} ({m})" if label != m else m, fontsize=9)
        ax.set_xticks(x, [parameter_name(p) for p in params], rotation=25, ha="right", fontsize=8)
        ax.set_ylim(min(-0.05, float(np.nanmin(s1 - e1)) - 0.02), max(1.05, float(np.nanmax(st + et)) + 0.02))
        ax.axhline(0, color="k", lw=0.6)
        ax.set_ylabel("share of variance")
        ax.grid(axis="y", alpha=0.3)
        if k == 0:
            ax.legend(fontsize=7)
    for k in range(n, nrow * ncol):
        axs[k // ncol, k % ncol].set_visible(False)
    fig.suptitle(
        f"Sobol' sensitivity indices (N = {result.samples}, {result.evaluations} evaluations; "
        f"error bars: {100 * result.conf_level:.0f} % confidence)",
        fontsize=10,
    )
    fig.tight_layout()
    return fig


def sobol_heatmap(result):
    """Total indices of every analysed metric (rows) for every parameter (columns)."""
    from .figures import plt

    metrics = list(result.analysed)
    if not metrics:
        return None
    params = list(result.parameters)
    M = np.array([[result.index(m, p)["ST"] for p in params] for m in metrics])
    fig, ax = plt.subplots(figsize=(1.1 * len(params) + 4.5, 0.28 * len(metrics) + 1.8))
    im = ax.imshow(np.clip(M, 0, 1), cmap="viridis", vmin=0, vmax=1, aspect="auto")
    ax.set_xticks(
        range(len(params)), [parameter_name(p) for p in params], rotation=25, ha="right", fontsize=8
    )
    ax.set_yticks(range(len(metrics)), metrics, fontsize=7)
    for i in range(M.shape[0]):
        for j in range(M.shape[1]):
            ax.text(
                j,
                i,
                f"{M[i, j]:.2f}",
                ha="center",
                va="center",
                fontsize=6,
                color="w" if M[i, j] < 0.6 else "k",
            )
    fig.colorbar(im, ax=ax, label="total index ST (share of variance, clipped to [0, 1])")
    note = ""
    if result.constant_metrics:
        note = f"; {len(result.constant_metrics)} constant metric(s) left out"
    ax.set_title(f"Total Sobol' indices, N = {result.samples}{note}", fontsize=10)
    fig.tight_layout()
    return fig


def write_sensitivity_report(
    folder: Path, result, figures: bool = True, formats: tuple[str, ...] = ("png",)
) -> list[str]:
    """``sensitivity.csv`` and the figures ``sensitivity_bars.png``, ``sensitivity_total.png``
    into ``folder``; returns the names written."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    write_sensitivity_csv(folder / "sensitivity.csv", result)
    names = ["sensitivity.csv"]
    if figures:
        from .figures import close

        for name, make in (("sensitivity_bars", sobol_bar_chart), ("sensitivity_total", sobol_heatmap)):
            fig = make(result)
            if fig is None:
                continue
            names += atomic_savefig(folder / f"{name}.png", fig, formats)
            close(fig)
    return names
