"""The flight figures say what they promise: equal axes, waypoints, unwrapped angles, errors in
mm, limit lines, saturated wingbeats, loads at a resolution that shows the waveform, and no
round-off drawn as data."""

import math

import matplotlib
import numpy as np
import pytest

from flapcli.config import make_mission
from flapcli.flightdata import ControlLimits, flight_data, recompute_loads, unwrap_deg
from flapcli.fly_mission import fly
from flapcli.kinematics import StrokeCycle
from flapcli.report.figure_worker import FORK_GROUPS
from flapcli.report.figures import close
from flapcli.report.flight_figures import (
    FIGURES,
    FLOORS,
    MIN_VIEW_HALF_MM,
    attitude_figure,
    controls_figure,
    flight_figures,
    position_figure,
    trajectory_figure,
    wing_forces_figure,
)

from ..conftest import CONFIGS

matplotlib.use("Agg")

# legs toward +Y, -Z and -Y: the heading goes -90, -180 and on to -270 deg (the Euler roll
# jumps from -180 to +180 on the way)
TURNING = {
    "name": "turning",
    "vehicle": "paper_vehicle.yaml",
    "duration": "2.4 s",
    "waypoints": [
        {"time": "0 s", "position": ["0 mm", "0 mm", "0 mm"]},
        {"time": "0.7 s", "position": ["0 mm", "8 mm", "0 mm"]},
        {"time": "1.4 s", "position": ["0 mm", "8 mm", "-8 mm"]},
        {"time": "2.1 s", "position": ["2 mm", "0 mm", "-8 mm"]},
    ],
}


@pytest.fixture(scope="module")
def turning():
    m = make_mission(TURNING, base=CONFIGS)
    res = fly(m)
    assert res.status == "ok"
    return m, res, flight_data(res, m)


@pytest.fixture(scope="module")
def open_loop():
    m = make_mission(
        {
            "name": "ol",
            "vehicle": "paper_vehicle.yaml",
            "duration": "0.1 s",
            "controller": {"type": "open_loop"},
        },
        base=CONFIGS,
    )
    res = fly(m)
    return m, res, flight_data(res, m)


@pytest.fixture(scope="module")
def at_bias_limit():
    """Open loop with the bias on its limit (eta_max, 10 deg): every wingbeat is at a limit."""
    m = make_mission(
        {
            "name": "at-limit",
            "vehicle": "paper_vehicle.yaml",
            "duration": "0.03 s",
            "controller": {"type": "open_loop", "eta": "10 deg"},
            "simulation": {"max_tilt_deg": 89},
        },
        base=CONFIGS,
    )
    res = fly(m)
    return m, res, flight_data(res, m)


@pytest.fixture(scope="module")
def diverging():
    m = make_mission(
        {
            "name": "diverging",
            "vehicle": "paper_vehicle.yaml",
            "duration": "1 s",
            "controller": {"type": "open_loop", "eta": "8 deg"},
            "simulation": {"max_tilt_deg": 20},
        },
        base=CONFIGS,
    )
    res = fly(m)
    return m, res, flight_data(res, m)


def _drawn(fig):
    fig.canvas.draw()
    return fig


def _assert_honest_axes(fig):
    """No axis narrower than 1e-9 of its values (round-off drawn as data), no offset text."""
    _drawn(fig)
    for ax in fig.axes:
        if not ax.get_visible():
            continue
        for lo, hi in (ax.get_xlim(), ax.get_ylim()):
            assert hi - lo >= 1e-9 * max(abs(lo), abs(hi)), (ax.get_ylabel(), lo, hi)
        for axis in (ax.xaxis, ax.yaxis):
            assert axis.get_offset_text().get_text() == "", ax.get_ylabel()


def test_unwrap_deg():
    a = np.array([170.0, 179.0, -179.0, -170.0])
    assert np.allclose(unwrap_deg(a), [170, 179, 181, 190])
    assert np.max(np.abs(np.diff(unwrap_deg(np.linspace(0, 4000, 500) % 360 - 180)))) < 180


def test_every_flight_gets_the_same_five_figures(turning, open_loop, at_bias_limit, diverging):
    from flapcli.report.flight import FLIGHT_FIGURE_NAMES

    names = [n for n, _ in FIGURES]
    assert names == ["trajectory", "position", "attitude", "controls", "wing_forces"]
    assert tuple(names) == FLIGHT_FIGURE_NAMES  # what fly prints it wrote
    for m, res, d in (turning, open_loop, at_bias_limit, diverging):
        got = []
        for name, fig in flight_figures(d):
            got.append(name)
            _assert_honest_axes(fig)
            assert fig._suptitle.get_text().startswith(f"{m.name} ({res.status}")  # mission and status
            close(fig)
        assert got == names
    assert diverging[1].status == "diverged"  # a partial flight gets all five too


def test_trajectory_equal_axes_waypoints_start_end(turning):
    m, res, d = turning
    fig = _drawn(trajectory_figure(d))
    views = ((1, 2), (2, 0), (1, 0))  # (horizontal, vertical) coordinate of each panel
    w = np.array([wp.position for wp in m.waypoints]) * 1e3
    for ax, (i, j) in zip(fig.axes, views, strict=True):
        assert ax.get_aspect() == 1.0
        (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
        assert math.isclose(x1 - x0, y1 - y0, rel_tol=1e-9)  # the same mm per unit on both axes
        (wl,) = [ln for ln in ax.get_lines() if ln.get_gid() == "waypoint"]
        assert np.allclose(wl.get_xdata(), w[:, i]) and np.allclose(wl.get_ydata(), w[:, j])
        labels = [t.get_text() for t in ax.texts if t.get_gid() == "waypoint-label"]
        assert sorted(int(k) for lab in labels for k in lab.split(", ")) == [0, 1, 2, 3]
        gids = {ln.get_gid() for ln in ax.get_lines()}
        assert {"start", "end"} <= gids
        labels_ = [ln.get_label() for ln in ax.get_lines()]
        assert "commanded" in labels_ and "flown" in labels_
    close(fig)


def test_trajectory_draws_the_heading_and_labels_clear_of_the_markers(turning):
    from flapcli.dynamics import quat_to_matrix

    _, res, d = turning
    fig = _drawn(trajectory_figure(d))
    top = fig.axes[0]
    (q,) = [c for c in top.collections if c.get_gid() == "heading"]
    uv = np.asarray(q.U), np.asarray(q.V)
    xy = np.asarray(q.get_offsets())
    assert len(xy) >= 8  # an arrow every few mm of the 24 mm path
    # independent route: body z from the attitude matrix, its horizontal (Y, Z) part, at the
    # arrows' tails (found by position along the recorded path)
    k = [int(np.argmin(np.hypot(*(d.position[:, 1:3] * 1e3 - p).T))) for p in xy]
    bz = quat_to_matrix(res.quaternion[k])[:, :, 2][:, 1:3]
    bz /= np.linalg.norm(bz, axis=1)[:, None]
    got = np.stack(uv, 1) / np.hypot(*uv)[:, None]
    assert np.min(np.sum(got * bz, axis=1)) > 0.999  # within 2.6 deg (tilts under 1 deg)
    # each waypoint label's box clears its marker (radius ms / 2 points)
    renderer = fig.canvas.get_renderer()
    for ax in fig.axes[:3]:
        (wl,) = [ln for ln in ax.get_lines() if ln.get_gid() == "waypoint"]
        r_px = wl.get_markersize() / 2 * fig.dpi / 72
        centres = ax.transData.transform(np.c_[wl.get_xdata(), wl.get_ydata()])
        for t in (t for t in ax.texts if t.get_gid() == "waypoint-label"):
            box = t.get_window_extent(renderer)
            for cx, cy in centres:
                dx = max(box.x0 - cx, 0, cx - box.x1)
                dy = max(box.y0 - cy, 0, cy - box.y1)
                assert math.hypot(dx, dy) > r_px, t.get_text()
    close(fig)


def test_a_hover_is_a_point_not_a_blob_of_round_off(open_loop):
    _, _, d = open_loop
    fig = _drawn(trajectory_figure(d))
    ax = fig.axes[0]  # top view: Y and Z stay at 0 to round-off
    assert ax.get_xlim()[1] - ax.get_xlim()[0] >= 2 * MIN_VIEW_HALF_MM
    close(fig)
    fig = _drawn(position_figure(d))
    lo, hi = fig.axes[1].get_ylim()  # Y [mm]: flat, in a window of the floor
    assert hi - lo >= FLOORS["mm"] * 0.999
    assert np.ptp(d.position[:, 1] * 1e3) < 1e-6  # (it is round-off)
    close(fig)


def test_position_has_a_tracking_error_panel_in_mm(turning):
    _, res, d = turning
    fig = _drawn(position_figure(d))
    assert len(fig.axes) == 4
    ax = fig.axes[3]
    assert "tracking error [mm]" in ax.get_ylabel()
    inst = [ln for ln in ax.get_lines() if ln.get_label().startswith("|error|")][0]
    # the largest error drawn is the one the summary reports, in mm
    assert math.isclose(
        np.max(inst.get_ydata()), res.controller_summary["max_position_error_m"] * 1e3, rel_tol=1e-9
    )
    lo, hi = ax.get_ylim()
    assert hi - lo < 2.0  # the 0.3 mm error is not drawn on the 8 mm scale of the legs
    close(fig)


def test_attitude_unwrapped_cycle_means_body_axes_and_error(turning):
    _, res, d = turning
    raw = np.asarray(res.commanded["roll_cmd_deg"])
    assert np.max(np.abs(np.diff(raw))) > 300  # the Euler roll itself jumps through +-180
    fig = _drawn(attitude_figure(d))
    heading = fig.axes[0]
    for ln in heading.get_lines():
        y = np.asarray(ln.get_ydata(), float)
        if y.size > 1:
            assert np.max(np.abs(np.diff(y))) < 180, ln.get_label()
    assert np.min(d.euler_cmd_deg[:, 0]) < -260  # on to -270 deg, not back to +90
    assert np.min(d.attitude_cmd_deg[:, 0]) < -260 and np.min(d.attitude_deg[:, 0]) < -260
    for ax, axis in zip(fig.axes[:3], ("inertial X", "body y", "body z"), strict=True):
        assert f"about {axis}" in ax.get_ylabel()
        assert "flown, cycle mean" in [ln.get_label() for ln in ax.get_lines()]
    err = fig.axes[3]
    assert "attitude error" in err.get_ylabel()
    (norm,) = [ln for ln in err.get_lines() if ln.get_label().startswith("|error|")]
    assert math.isclose(
        np.max(norm.get_ydata()), res.controller_summary["max_attitude_error_deg"], abs_tol=1e-3
    )
    close(fig)


def _within_wingbeat(res, t, y, keep):
    """``y`` minus its mean over each complete wingbeat, pooled over the wingbeats whose
    samples all satisfy ``keep``: the rocking within the wingbeat."""
    out = []
    for c in res.wing_cycles():
        k = (t >= c.t_start) & (t < c.t_start + c.period)
        if k.sum() > 2 and keep[k].all():
            out.append(y[k] - y[k].mean())
    return np.concatenate(out)


def test_the_wingbeat_rocking_is_fore_aft_whatever_the_heading(turning):
    """The body rocks about body y every wingbeat. On the legs facing -Y (heading 90 deg,
    here reached as -270 deg) that rotation is an inertial Z-Y-X *yaw*, and the figure used to
    draw it as the sideways tilt; the fore/aft tilt panel's data (FlightData.attitude_deg,
    column 1, what attitude.png draws) must hold it, the sideways panel (column 2) not."""
    _, res, d = turning
    heading_cmd = d.attitude_cmd_deg[:, 0]
    facing = np.abs((heading_cmd - 90.0 + 180.0) % 360.0 - 180.0) < 1.0  # within 1 deg of 90
    assert facing.sum() > 1000  # the last leg, most of its 0.7 s
    fore_aft = _within_wingbeat(res, d.t, d.attitude_deg[:, 1], facing)
    sideways = _within_wingbeat(res, d.t, d.attitude_deg[:, 2], facing)
    # an independent route: the body rate q about body y, integrated (trapezoid) over time;
    # within a wingbeat the tilt stays below 1 deg, so the rocking angle is its integral to
    # a few % (the trapezoid's error at ~60 samples per wingbeat and the tilt's coupling)
    q = res.rates[:, 1]
    theta = np.r_[0.0, np.cumsum(0.5 * (q[1:] + q[:-1]) * np.diff(res.t))]
    rocking = np.rad2deg(_within_wingbeat(res, res.t, theta, facing))
    assert np.std(rocking) > 0.05  # the paper vehicle rocks +-0.2 deg
    assert math.isclose(np.std(fore_aft), np.std(rocking), rel_tol=0.1)
    assert np.std(sideways) < 0.05 * np.std(fore_aft)
    # and the Euler angles put the same rocking into yaw there (why they are not drawn)
    yaw = _within_wingbeat(res, d.t, d.euler_deg[:, 2], facing)
    assert math.isclose(np.std(yaw), np.std(fore_aft), rel_tol=0.1)
    # the figure draws these arrays in the panels it names so
    fig = _drawn(attitude_figure(d))
    fore_ax, side_ax = fig.axes[1], fig.axes[2]
    assert "fore/aft" in fore_ax.get_ylabel() and "body y" in fore_ax.get_ylabel()
    assert "sideways" in side_ax.get_ylabel() and "body z" in side_ax.get_ylabel()
    for ax, k in ((fore_ax, 1), (side_ax, 2)):
        (within,) = [ln for ln in ax.get_lines() if ln.get_gid() == "within"]
        assert np.array_equal(within.get_ydata(), d.attitude_deg[:, k])
    close(fig)


def test_heading_and_tilts_against_a_built_attitude():
    """heading_tilt recovers a heading and a tilt built as R = Rx(psi) exp([theta]x), theta
    perpendicular to body x, for tilts up to 80 deg and any heading (quaternions built from
    their axis-angle form, not from the decomposition)."""
    from flapcli.dynamics import heading_tilt, quat_multiply, quat_to_euler

    rng = np.random.default_rng(7)
    for _ in range(200):
        psi = rng.uniform(-math.pi, math.pi)
        theta = np.r_[0.0, rng.normal(size=2)]
        theta *= rng.uniform(0, math.radians(80)) / np.linalg.norm(theta)
        a = np.linalg.norm(theta)
        q_tilt = np.r_[math.cos(a / 2), math.sin(a / 2) * theta / a]
        q_head = np.array([math.cos(psi / 2), math.sin(psi / 2), 0.0, 0.0])
        q = quat_multiply(q_head, q_tilt) * rng.choice([-1.0, 1.0])  # q and -q alike
        got = heading_tilt(q)
        assert math.isclose((got[0] - psi + math.pi) % (2 * math.pi) - math.pi, 0.0, abs_tol=1e-12)
        assert np.allclose(got[1:], theta[1:], atol=1e-12)
    # at zero heading and small tilts: the Euler angles roll, pitch, yaw
    q = np.array([math.cos(0.005), 0.0, math.sin(0.005), 0.0])  # 0.01 rad about y
    assert np.allclose(heading_tilt(q), quat_to_euler(q), atol=1e-9)


def test_controls_held_steps_limits_and_extra_panels(turning):
    m, _, d = turning
    lim = ControlLimits.of_vehicle(m.vehicle)
    fig = _drawn(controls_figure(d))
    axs = fig.axes
    assert len(axs) == 5
    assert "[Hz]" in axs[0].get_ylabel() and "[deg]" in axs[2].get_ylabel()
    assert "differential frequency" in axs[3].get_ylabel() and "phase difference" in axs[4].get_ylabel()
    expected = [lim.frequency_hz, (-lim.delta_rad_s, lim.delta_rad_s), (-lim.eta_deg, lim.eta_deg)]
    for ax, (lo, hi) in zip(axs[:3], expected, strict=True):
        steps = [ln for ln in ax.get_lines() if ln.get_gid() == "held"]
        assert len(steps) == 2  # held values, per wing, not interpolated lines
        assert all(ln.get_drawstyle() == "steps-post" for ln in steps)
        limits = sorted(ln.get_ydata()[0] for ln in ax.get_lines() if ln.get_gid() == "limit")
        assert np.allclose(limits, [lo, hi])
        y0, y1 = ax.get_ylim()
        in_view = y0 <= lo and hi <= y1
        assert in_view or "off scale" in ax.get_title(loc="right")
    close(fig)


def test_saturated_wingbeats_are_marked(at_bias_limit):
    _, _, d = at_bias_limit
    assert d.controls.saturated.all()
    fig = _drawn(controls_figure(d))
    for ax in fig.axes:
        assert any(ln.get_gid() == "saturated-tick" for ln in ax.get_lines())
    assert any("inputs at a limit" in t.get_text() for t in fig.axes[0].get_legend().get_texts())
    bias = fig.axes[2]  # at its limit: the limit lines are in view
    y0, y1 = bias.get_ylim()
    assert y0 <= -10 and y1 >= 10
    close(fig)


def test_wing_forces_show_the_waveform_in_the_body_frame(turning):
    m, res, d = turning
    ld = d.loads
    assert ld.dense and ld.samples_per_cycle >= 100 and ld.samples_per_cycle >= 5 * ld.recorded_per_cycle
    # the close-up is the flight's own loads: equal to the recorded ones at the recorded times
    # (away from the stroke events, where the two wings' segments are split differently)
    bounds = np.concatenate(
        [c.t_start + StrokeCycle(c.omega, c.delta, c.offset, c.dA).segment_bounds() for c in res.cycles]
    )
    t = res.t[(res.t > 0) & (res.t < ld.t[-1])]
    t = t[np.min(np.abs(t[:, None] - bounds[None, :]), axis=1) > 1e-6]
    _, w = recompute_loads(res, m.vehicle, t)
    rec = res.wrench[np.searchsorted(res.t, t)]
    scale = np.r_[[np.abs(rec[:, :3]).max()] * 3, [np.abs(rec[:, 3:]).max()] * 3]
    assert np.max(np.abs(w - rec) / scale) < 1e-9
    fig = _drawn(wing_forces_figure(d))
    assert "body frame" in fig._suptitle.get_text()
    inst = [ln for ln in fig.axes[2].get_lines() if ln.get_label() == "$F_{x}$"][0]
    assert len(inst.get_xdata()) >= 100 * ld.cycles
    # each load panel's SI prefix is picked from its data: the largest value drawn reads with
    # 1 to 3 digits before the point (cycle means of nN m in nN m, not 0.004 µN m)
    for ax in fig.axes[2:]:
        unit = ax.get_ylabel().split("[")[-1].rstrip("]")
        if unit in ("mN", "µN", "nN", "µN m", "nN m", "mN m", "pN m"):
            ys = np.concatenate([np.abs(ln.get_ydata()) for ln in ax.get_lines() if len(ln.get_ydata()) > 2])
            if np.max(ys) > 1e-2:  # (not a panel of round-off)
                assert 1.0 <= np.max(ys) < 1000.0, (ax.get_ylabel(), np.max(ys))
        # the legend sits above the data: its box does not reach below the highest value drawn
        leg = ax.get_legend()
        if leg is not None:
            box = leg.get_window_extent().transformed(ax.transData.inverted())
            top = max(np.max(ln.get_ydata()) for ln in ax.get_lines() if len(ln.get_ydata()) > 2)
            assert box.y0 >= top, ax.get_ylabel()
    close(fig)


def test_decimated_data_keep_the_largest_error_and_the_end_points(turning):
    """What the CLI draws (FlightData.decimated): far fewer points, the same extremes."""
    _, res, d = turning
    small = d.decimated(buckets=40)
    assert len(small.t) == 82 < len(d.t)
    assert small.t[0] == d.t[0] and small.t[-1] == d.t[-1]
    assert np.array_equal(small.position[[0, -1]], d.position[[0, -1]])
    assert np.max(small.position_error_norm) == np.max(d.position_error_norm)
    assert math.isclose(
        np.max(small.position_error_norm), res.controller_summary["max_position_error_m"], rel_tol=1e-9
    )
    for k in range(3):
        assert small.euler_deg[:, k].max() == d.euler_deg[:, k].max()
    assert small.cycle_means is d.cycle_means and small.controls is d.controls  # per wingbeat: whole
    assert d.decimated(buckets=len(d.t)) is d  # nothing to gain: the same data


def test_panels_made_ahead_draw_the_same_files(turning, tmp_path):
    """A figure child makes its figures' empty panels while the flight still flies
    (:func:`prepare`); what it then draws is byte for byte what a figure made from scratch is."""
    from flapcli.report import flight_figures as ff
    from flapcli.report.io import atomic_savefig

    _, _, d = turning
    for name, make in FIGURES:
        files = []
        for ahead in (False, True):
            if ahead:
                ff.prepare((name,))
            fig = make(d)
            files.append(tmp_path / f"{name}_{ahead}.png")
            atomic_savefig(files[-1], fig, ("png",), tight=False)
            close(fig)
        assert files[0].read_bytes() == files[1].read_bytes(), name
    assert not any(ff._PREPARED.values())  # each panel made ahead was used


@pytest.mark.skipif(not FORK_GROUPS, reason="figure groups are forked on Linux only")
def test_a_forked_group_draws_the_same_file_and_its_failure_is_raised(turning, tmp_path):
    """The figure child forks a process per further group of figures: what that process draws
    is byte for byte what this one draws, and when it fails its message is raised here."""
    import pickle

    from flapcli.report import figure_worker as fw
    from flapcli.report.flight import draw_flight_figures

    _, _, d = turning
    here, there = tmp_path / "here", tmp_path / "there"
    here.mkdir()
    there.mkdir()
    draw_flight_figures(here, d, None, ("png",), ("position",))
    pid, data_w, report_r = fw._fork_group(("position",), [])
    fw._send(data_w, pickle.dumps((str(there), d, None, ("png",))))
    assert fw._collect(pid, report_r)["figures"] == ["position"]
    assert (here / "position.png").read_bytes() == (there / "position.png").read_bytes()
    pid, data_w, report_r = fw._fork_group(("position",), [])
    fw._send(data_w, pickle.dumps((str(there), None, None, ("png",))))  # nothing it can draw
    with pytest.raises(RuntimeError):
        fw._collect(pid, report_r)


def test_text_laid_out_once_draws_the_same_file(tmp_path):
    """Texts laid out once and reused (:func:`text_layouts_once`) draw byte for byte what
    matplotlib draws laying each out afresh, for texts that share their string but differ in
    one thing that moves or sizes them (size, rotation, alignment, weight, mathtext, lines,
    line spacing, rotation mode), on a figure drawn twice and at two resolutions."""
    import matplotlib.pyplot as plt

    from flapcli.report.figures import text_layouts_once
    from flapcli.report.io import atomic_savefig

    def draw(path):
        fig, ax = plt.subplots(figsize=(4, 3), dpi=90)
        ax.plot([0, 1], [0, 1], label="a $F_x$ label")
        ax.legend(loc="best")
        ax.set_title("same text")
        s = "same text"
        variants = [
            {}, {"fontsize": 14}, {"rotation": 30}, {"rotation": 90, "rotation_mode": "anchor"},
            {"ha": "right"}, {"va": "top"}, {"weight": "bold"}, {"family": "monospace"},
        ]  # fmt: skip
        for i, kw in enumerate(variants):
            ax.text(0.1 + 0.1 * i, 0.5, s, **kw)
        ax.text(0.2, 0.2, "two\nlines", linespacing=2.5, multialignment="right")
        ax.text(0.2, 0.8, "$F_x$ same text", parse_math=False)
        ax.text(0.6, 0.8, "$F_x$ same text")
        ax.set_xlabel("same text")
        fig.tight_layout()
        for dpi in (60, 120):
            atomic_savefig(path.with_name(f"{path.stem}_{dpi}.png"), fig, ("png",), dpi=dpi, tight=False)
        plt.close(fig)

    draw(tmp_path / "plain.png")
    with text_layouts_once():
        draw(tmp_path / "cached.png")
    for dpi in (60, 120):
        assert (tmp_path / f"plain_{dpi}.png").read_bytes() == (tmp_path / f"cached_{dpi}.png").read_bytes()
    from matplotlib.text import Text

    assert Text._get_layout.__module__ == "matplotlib.text"  # restored
