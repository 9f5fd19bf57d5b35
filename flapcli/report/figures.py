"""Figures from result objects (plotting never computes physics)."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..aero.quasi_steady import WRENCH_NAMES  # noqa: E402
from ..averaging import INPUTS  # noqa: E402


def control_matrix_heatmap(B: np.ndarray, title: str, inputs=INPUTS, outputs=WRENCH_NAMES):
    """Heatmap of a control matrix normalised per row (sign kept), entries annotated."""
    B = np.asarray(B, dtype=float)
    scale = np.max(np.abs(B), axis=1, keepdims=True)
    scale[scale == 0] = 1.0
    N = B / scale
    fig, ax = plt.subplots(figsize=(1.3 * len(inputs) + 2, 0.8 * len(outputs) + 1.5))
    im = ax.imshow(N, cmap="RdBu_r", vmin=-1, vmax=1)
    ax.set_xticks(range(len(inputs)), inputs, rotation=30, ha="right")
    ax.set_yticks(range(len(outputs)), outputs)
    for i in range(B.shape[0]):
        for j in range(B.shape[1]):
            ax.text(
                j,
                i,
                f"{B[i, j]:.2e}" if B[i, j] != 0 else "0",
                ha="center",
                va="center",
                fontsize=7,
                color="black",
            )
    fig.colorbar(im, ax=ax, label="entry / largest |entry| of its row")
    ax.set_title(title)
    fig.tight_layout()
    return fig


def close(fig) -> None:
    plt.close(fig)
