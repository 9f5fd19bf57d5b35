"""Exporters and figure of :class:`flapcli.analysis.RankResult`."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .io import atomic_savefig, atomic_write_json, atomic_write_records


def singular_value_figure(res):
    from .figures import plt

    fig, ax = plt.subplots(figsize=(7, 4))
    for k, (name, rep) in enumerate(res.schemes.items()):
        sv = rep.singular_values_scaled
        ax.semilogy(
            np.arange(1, sv.size + 1) + 0.08 * (k - 1),
            np.maximum(sv, 1e-20),
            "o-",
            label=f"{name} (rank {rep.rank})",
        )
    ax.set_xlabel("singular value index")
    ax.set_ylabel("scaled singular value")
    ax.set_title(f"{res.vehicle_name}: control effectiveness per scheme (scaled)")
    ax.grid(alpha=0.3, which="both")
    ax.legend()
    fig.tight_layout()
    return fig


def write_rank(folder: Path, res) -> dict:
    from .figures import close

    atomic_write_records(folder / "rank.csv", res.records())
    summary = res.to_dict()
    atomic_write_json(folder / "summary.json", summary)
    fig = singular_value_figure(res)
    atomic_savefig(folder / "singular_values.png", fig)
    close(fig)
    return summary
