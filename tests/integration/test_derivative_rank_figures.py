"""B_A1.png and singular_values.png say what they promise: entries coloured by the share of
their output's scale their input's range produces, the rank tolerance, the directions a scheme
cannot produce, the attainable wrench against the weight, and log ticks drawn as powers of ten."""

import matplotlib
import numpy as np

import flapcli
from flapcli.analysis import input_output_scales, rank_analysis
from flapcli.averaging import INPUT_UNITS, INPUTS
from flapcli.report.figures import close, control_matrix_heatmap, user_text
from flapcli.report.fmt import eng
from flapcli.report.rank import singular_value_figure

from ..conftest import CONFIGS

matplotlib.use("Agg")


def _vehicle():
    return flapcli.load_vehicle(CONFIGS / "paper_vehicle.yaml")


def test_b_a1_colours_the_share_of_the_output_scale():
    v = _vehicle()
    d = flapcli.control_derivatives(v)
    ranges, scales = input_output_scales(v)
    B = d.B_A1["realizable"]["closed_form"]
    rng = np.array([ranges[i] for i in INPUTS])
    fig = control_matrix_heatmap(
        [("B_A1", B, INPUTS, rng, tuple(INPUT_UNITS[i] for i in INPUTS))], scales, "t"
    )
    ax = fig.axes[0]
    shown = np.asarray(ax.get_images()[0].get_array())
    assert np.allclose(shown, B * rng[None, :] / scales[:, None])
    texts = {t.get_text() for t in ax.texts}
    for x in B.ravel():
        assert (eng(x, 3, " ") if x != 0 else "0") in texts  # the entry itself, in SI with a prefix
    assert "admissible input range / output scale" in fig.axes[-1].get_ylabel()
    close(fig)


def test_singular_values_tolerance_missing_directions_attainable():
    v = _vehicle()
    res = rank_analysis(v)
    fig = singular_value_figure(res)
    fig.canvas.draw()
    ax, bx = fig.axes[:2]
    assert ax.get_yscale() == "log"
    largest = max(r.singular_values_scaled[0] for r in res.schemes.values())
    tol = res.rtol * largest
    above = np.concatenate(
        [r.singular_values_scaled[r.singular_values_scaled > tol] for r in res.schemes.values()]
    )
    lo, hi = ax.get_ylim()
    assert lo <= above.min() and above.max() <= hi  # every singular value above the tolerance in view
    tol_lines = [ln for ln in ax.get_lines() if np.allclose(ln.get_ydata(), tol, rtol=1e-6)]
    if lo <= tol:
        assert tol_lines  # the rank tolerance is drawn
    else:  # the view fits the data (2.5x margins each side: < 0.8 decade more) and says so
        assert np.log10(hi / lo) <= np.log10(above.max() / above.min()) + 0.8
        (note,) = [t for t in ax.texts if t.get_gid() == "tolerance-note"]
        assert f"{res.rtol:g} x largest" in note.get_text() and "below the axis" in note.get_text()
    below = sum(int((r.singular_values_scaled <= tol).sum()) for r in res.schemes.values())
    marks = sum(len(ln.get_xdata()) for ln in ax.get_lines() if ln.get_gid() == "below")
    assert marks == below  # each one under the tolerance on the bottom edge (none here: rank 4-6 values)
    legend = " ".join(t.get_text() for t in ax.get_legend().get_texts())
    assert "bobweight: rank 5; cannot produce Fy" in legend and "bias: rank 6; every axis" in legend
    # the attainable increments against the weight (forces) and weight x height (moments)
    bars = [p.get_height() for p in bx.patches]
    att = res.schemes["bias"].to_dict()["attainable"]
    fy = min(a["max_pinv"] for a in att if a["axis"] == "Fy") / res.output_scales[1]
    assert any(np.isclose(h, fy) for h in bars)
    # log ticks are drawn as powers of ten: a raw '$\\mathdefault{10^{-3}}$' is four times wider
    assert matplotlib.rcParams["text.parse_math"]
    widths = [t.get_window_extent().width for t in ax.yaxis.get_ticklabels() if t.get_text()]
    assert widths and max(widths) < 40
    close(fig)


def test_user_text_is_not_mathtext():
    assert user_text("$\\undefinedcmd{x}$") == "\\$\\undefinedcmd{x}\\$"
    fig = matplotlib.figure.Figure()
    fig.suptitle(user_text("a $\\undefinedcmd{x}$ name"))
    fig.canvas.draw()  # would raise ValueError in the mathtext parser unescaped
