"""Exporters and figure of :class:`flapcli.analysis.RankResult`."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .io import atomic_savefig, atomic_write_json, atomic_write_records


def singular_value_figure(res):
    """Scaled singular values per scheme with the rank tolerance and what each scheme cannot
    produce; beside them, the attainable wrench about hover against the weight."""
    from ..aero.quasi_steady import WRENCH_NAMES
    from .figures import plt, user_text

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(13, 4.8), gridspec_kw={"width_ratios": [1, 1.15]})
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    tol = res.rtol * max(r.singular_values_scaled[0] for r in res.schemes.values())
    # the view fits the singular values above the tolerance; those below it (the directions a
    # scheme cannot produce) sit on the bottom edge as down-pointing markers
    above = np.concatenate(
        [r.singular_values_scaled[r.singular_values_scaled > tol] for r in res.schemes.values()]
    )
    hi = float(above.max()) if above.size else 1.0
    lo = float(above.min()) if above.size else tol
    y_lo, y_hi = lo / 2.5, hi * 2.5
    tol_in_view = y_lo <= tol
    if tol_in_view:
        y_lo = min(y_lo, tol / 2.5)
    below_any = False
    for k, (name, rep) in enumerate(res.schemes.items()):
        sv = rep.singular_values_scaled
        c = colors[k % len(colors)]
        missing = ", ".join(rep.uncontrollable_directions)
        x = np.arange(1, sv.size + 1) + 0.08 * (k - 1)
        ok = sv > tol
        ax.semilogy(
            x[ok],
            sv[ok],
            "o-",
            color=c,
            label=f"{name}: rank {rep.rank}; " + (f"cannot produce {missing}" if missing else "every axis"),
        )
        if (~ok).any():
            below_any = True
            ax.plot(x[~ok], np.full((~ok).sum(), y_lo * 1.15), "v", color=c, ms=8, mfc="w", gid="below")
        if tol_in_view:
            ax.axhline(res.rtol * sv[0], color=c, ls=":", lw=1)
    ax.set_ylim(y_lo, y_hi)
    if tol_in_view:
        ax.annotate(f"rank tolerance ({res.rtol:g} x largest)", (ax.get_xlim()[1], tol), xytext=(-4, 3),
                    textcoords="offset points", ha="right", va="bottom", fontsize=8)  # fmt: skip
    else:
        note = f"rank tolerance {res.rtol:g} x largest = {tol:.2g}: below the axis"
        if below_any:
            note += "; ▽ a singular value under it (a direction not produced)"
        ax.text(0.01, 0.02, note, transform=ax.transAxes, fontsize=8, color="0.25", gid="tolerance-note")
    ax.set_xlabel("singular value index")
    ax.set_ylabel("singular value of the scaled matrix")
    ax.set_title(
        "control effectiveness at hover (inputs over their ranges, outputs over their scales)", fontsize=9
    )
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7, loc="lower left", bbox_to_anchor=(0.0, 0.06))  # under the falling values
    width = 0.8 / max(1, len(res.schemes))
    x = np.arange(len(WRENCH_NAMES))
    for k, (name, rep) in enumerate(res.schemes.items()):
        att = rep.to_dict()["attainable"]
        vals = [min(a["max_pinv"] for a in att if a["axis"] == ax_name) for ax_name in WRENCH_NAMES]
        bx.bar(x + (k - (len(res.schemes) - 1) / 2) * width, np.array(vals) / res.output_scales, width,
               color=colors[k % len(colors)], label=name)  # fmt: skip
    bx.set_xticks(x, [f"{n} / W" if n.startswith("F") else f"{n} / (W h)" for n in WRENCH_NAMES])
    bx.set_ylabel("attainable increment about hover\n(W = weight, h = body height)")
    bx.set_title("attainable wrench, pseudoinverse allocation (the smaller of + and -)", fontsize=9)
    bx.grid(alpha=0.3, axis="y")
    bx.legend(fontsize=8)
    name = user_text(res.vehicle_name)
    fig.suptitle(f"{name}: what each actuation scheme can control ({res.timing} timing)")
    fig.tight_layout()
    return fig


def write_rank(folder: Path, res, formats: tuple[str, ...] = ("png",)) -> dict:
    from .figures import close

    atomic_write_records(folder / "rank.csv", res.records())
    summary = res.to_dict()
    atomic_write_json(folder / "summary.json", summary)
    fig = singular_value_figure(res)
    atomic_savefig(folder / "singular_values.png", fig, formats)
    close(fig)
    return summary
