"""Figures from result objects (plotting never computes physics)."""

from __future__ import annotations

import os
from contextlib import contextmanager


def _import_matplotlib_for_files():
    """matplotlib, drawing files (Agg). ``MPLBACKEND`` chooses a user's interactive backend;
    flapcli draws files only, and an invalid value made the import itself fail. A program that
    imported pyplot itself first (a notebook, :mod:`flapcli.plot`) keeps its backend."""
    import sys

    if "matplotlib.pyplot" in sys.modules:
        import matplotlib

        return matplotlib
    old = os.environ.get("MPLBACKEND")
    os.environ["MPLBACKEND"] = "Agg"
    try:
        import matplotlib
    finally:
        if old is None:
            os.environ.pop("MPLBACKEND", None)
        else:
            os.environ["MPLBACKEND"] = old
    matplotlib.use("Agg")
    return matplotlib


matplotlib = _import_matplotlib_for_files()
import re  # noqa: E402

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..aero.quasi_steady import WRENCH_NAMES, WRENCH_UNITS  # noqa: E402
from .fmt import INPUT_TEX, eng, wrench_tex  # noqa: E402


def lay_out(fig, rect=(0, 0, 1, 1)) -> None:
    """``fig.tight_layout(rect=rect)``, cheaper: the data (lines, markers, patches, legends),
    which are drawn inside their axes, are left out of the measurement of what sticks out of
    them (ticks, labels, titles), and no layout engine is left on the figure, so that saving it
    draws it once instead of twice."""
    from matplotlib.collections import Collection
    from matplotlib.layout_engine import TightLayoutEngine
    from matplotlib.legend import Legend
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    for ax in fig.axes:
        for a in ax.get_children():
            if isinstance(a, (Line2D, Collection, Legend)) or (isinstance(a, Patch) and a is not ax.patch):
                a.set_in_layout(False)
    # tight_layout with a rect measures every axes twice, on the same unchanged figure (the
    # second pass only fits the first's margins into the rect): measure each once (the same
    # boxes, so the same layout, in about half the time: the tick labels' layout is most of it)
    measured: dict = {}
    for ax in fig.axes:

        def once(renderer=None, *args, _ax=ax, _get=ax.get_tightbbox, **kwargs):
            key = (id(renderer), args, tuple(sorted(kwargs.items())))
            if key not in measured.setdefault(id(_ax), {}):
                measured[id(_ax)][key] = _get(renderer, *args, **kwargs)
            return measured[id(_ax)][key]

        ax.get_tightbbox = once
    try:
        TightLayoutEngine(rect=rect).execute(fig)
    finally:
        for ax in fig.axes:
            del ax.get_tightbbox


@contextmanager
def text_layouts_once():
    """Within this context each text's layout (its lines' extents and offsets, which
    matplotlib computes afresh every time a layout pass, a legend or the drawing asks for a
    text's extent) is computed once per renderer and reused: the same numbers, so the same
    file. Texts that wrap (laid out by their position) or use TeX are left alone. Yields a
    function that forgets what was laid out (call it when a figure is done)."""
    from matplotlib.text import Text

    plain = Text._get_layout
    cache: dict = {}

    def _get_layout(self, renderer):
        if self.get_wrap() or self.get_usetex():
            return plain(self, renderer)
        fp = self.get_fontproperties()
        key = (
            renderer,  # held by the key: its id is not reused while cached
            self.get_figure(root=True).dpi,
            self.get_text(),
            self.get_parse_math(),
            tuple(fp.get_family()), fp.get_style(), fp.get_variant(), fp.get_weight(),
            fp.get_stretch(), fp.get_size_in_points(), fp.get_file(), fp.get_math_fontfamily(),
            self._linespacing,
            self._get_multialignment(),
            self.get_rotation(),
            self.get_rotation_mode(),
            self.get_horizontalalignment(),
            self.get_verticalalignment(),
        )  # fmt: skip
        done = cache.get(key)
        if done is None:
            done = cache[key] = plain(self, renderer)
        bbox, *rest = done
        return (bbox.frozen(), *rest)  # a copy of the box: callers may move theirs

    Text._get_layout = _get_layout
    try:
        yield cache.clear
    finally:
        Text._get_layout = plain


def user_text(text: object, limit: int = 80) -> str:
    """User text (a name) for a figure: cut short (laying out a 100k-character title takes
    minutes), control characters (no glyph in any font) as visible escapes, and every ``$``
    escaped: ``"$\\foo$"`` is a name, not mathtext that fails to parse. (Mathtext stays on for
    flapcli's own text: a log axis labels its ticks ``10^{-3}`` in mathtext, and with it off
    drew them as ``$\\mathdefault{10^{-3}}$``.)"""
    text = str(text)
    if len(text) > limit:
        text = text[: limit - 3] + "..."
    text = re.sub(r"[\x00-\x1f\x7f-\x9f]", lambda m: f"\\x{ord(m.group()):02x}", text)
    return text.replace("$", r"\$")


def control_matrix_heatmap(
    matrices: list[tuple[str, np.ndarray, tuple, np.ndarray, tuple]],
    output_scales: np.ndarray,
    title: str,
    outputs=WRENCH_NAMES,
    output_units=WRENCH_UNITS,
):
    """Heatmaps of control matrices side by side, coloured so that entries compare.

    Each entry is coloured by the share of its output's scale (the weight for forces, the
    weight times the body height for moments) that the input's whole admissible range
    produces: ``B_ij * range_j / scale_i``; the cell shows the entry itself in SI with an
    engineering prefix, in the units of its row over its column.

    Parameters
    ----------
    matrices : list of (name, B (6, m), inputs, input ranges (m,), input units)
    output_scales : ndarray (6,)
    """
    shares = [B * rng[None, :] / output_scales[:, None] for _, B, _, rng, _ in matrices]
    vmax = max(float(np.max(np.abs(s))) for s in shares) or 1.0
    widths = [B.shape[1] for _, B, *_ in matrices]
    fig, axs = plt.subplots(
        1, len(matrices), figsize=(1.6 * sum(widths) + 2.8, 5.6), gridspec_kw={"width_ratios": widths},
        squeeze=False,
    )  # fmt: skip
    im = None
    for ax, (name, B, inputs, _, units), share in zip(axs[0], matrices, shares, strict=True):
        im = ax.imshow(share, cmap="RdBu_r", vmin=-vmax, vmax=vmax, aspect="auto")
        ax.set_xticks(
            range(len(inputs)),
            [f"{INPUT_TEX.get(i, i)}\n[{u}]" for i, u in zip(inputs, units, strict=True)],
            fontsize=10,
        )
        ax.set_yticks(
            range(len(outputs)),
            [f"{wrench_tex(o)} [{u}]" for o, u in zip(outputs, output_units, strict=True)],
            fontsize=10,
        )
        for i in range(B.shape[0]):
            for j in range(B.shape[1]):
                txt = eng(B[i, j], 3, " ") if B[i, j] != 0 else "0"
                dark = abs(share[i, j]) > 0.55 * vmax
                ax.text(j, i, txt, ha="center", va="center", fontsize=10, color="white" if dark else "black")
        ax.set_title(name, fontsize=11)
    cb = fig.colorbar(im, ax=list(axs[0]), shrink=0.9)
    cb.set_label(
        "entry x admissible input range / output scale\n"
        "(scale: weight for forces, weight x body height for moments)"
    )
    fig.suptitle(title)
    return fig


def close(fig) -> None:
    plt.close(fig)
