"""Flight health (flapcli.control.health): the limit-cycle ratio, the saturated fraction and
the tracking tolerance decide degraded; diverged stays diverged."""

import math
from types import SimpleNamespace

import numpy as np
import pytest

from flapcli.control.health import (
    ANTIPHASE_WINGBEATS,
    LIMIT_CYCLE_RATIO_MAX,
    RockingObserver,
    assess,
    cycle_mean_phase_difference,
    limit_cycle_ratio,
    saturated_fraction,
)
from flapcli.sim import CycleRecord


def _cycles(omegas_R, omegas_L, saturated=None):
    out = []
    for side, oms in ((1, omegas_R), (-1, omegas_L)):
        for i, om in enumerate(oms):
            c = CycleRecord(side, i, i * 2 * np.pi / om, float(om), 0.0, 0.0, 0.0, 0.0, complete=True)
            if saturated is not None and side == 1:
                c.controller = {"saturated": float(saturated[i])}
            out.append(c)
    return out


def test_limit_cycle_ratio_is_the_mean_step_over_the_second_half():
    n = 200
    alternating = 754.0 * (1 + 0.13 * (-1.0) ** np.arange(n))  # 26 % from one wingbeat to the next
    smooth = np.linspace(754.0, 800.0, n)
    r = limit_cycle_ratio(_cycles(smooth, alternating))
    expected = np.mean(np.abs(np.diff(alternating[n // 2 :]))) / np.mean(alternating[n // 2 :])
    assert r == pytest.approx(expected, rel=1e-12) and r == pytest.approx(0.26, rel=1e-3)
    # a climb of 6 % over 200 wingbeats (3e-4 per wingbeat) is no limit cycle
    assert limit_cycle_ratio(_cycles(smooth, smooth)) == pytest.approx(46.0 / 199 / 788.5, rel=1e-3)
    assert limit_cycle_ratio(_cycles(smooth, smooth)) < 0.2 * LIMIT_CYCLE_RATIO_MAX


def test_assess_degraded_with_one_warning_per_cause():
    n = 100
    om = 754.0 * (1 + 0.01 * (-1.0) ** np.arange(n))
    sat = np.zeros(n)
    sat[:10] = 1  # 10 % of the wingbeats at a limit
    res = SimpleNamespace(status="ok", cycles=_cycles(om, om, sat))
    summary = {"max_position_error_m": 0.02, "max_attitude_error_deg": 2.0}
    h = assess(res, summary)
    assert h["status"] == "degraded"
    assert h["saturated_fraction"] == pytest.approx(0.1)
    assert len(h["warnings"]) == 3  # limit cycle, saturation, position beyond 10 mm
    assert any("limit cycle" in w for w in h["warnings"])
    assert any("limit" in w and "%" in w for w in h["warnings"])
    assert any("position error" in w for w in h["warnings"])
    # the mission allows more: only the limit cycle and the saturation remain
    summary["tolerance"] = {"position": 0.05, "attitude": np.radians(10)}
    assert len(assess(res, summary)["warnings"]) == 2


def test_assess_ok_and_diverged_keep_their_status():
    om = np.full(50, 754.0)
    ok = SimpleNamespace(status="ok", cycles=_cycles(om, om, np.zeros(50)))
    h = assess(ok, {"max_position_error_m": 1e-4, "max_attitude_error_deg": 0.1})
    assert {k: h[k] for k in ("status", "warnings", "limit_cycle_ratio", "saturated_fraction")} == {
        "status": "ok",
        "warnings": [],
        "limit_cycle_ratio": 0.0,
        "saturated_fraction": 0.0,
    }
    # wings in phase; no recorded rows, so the rocking was not measured
    assert h["max_phase_difference_rad"] == pytest.approx(0.0, abs=1e-9) and np.isnan(h["max_rocking_deg"])
    bad = SimpleNamespace(status="diverged", cycles=_cycles(om, om))
    h = assess(bad, {"max_position_error_m": 1.0, "max_attitude_error_deg": 90.0})
    assert h["status"] == "diverged" and len(h["warnings"]) == 2
    assert saturated_fraction(bad.cycles) == 0.0  # an open-loop controller reports none


def _lagged_cycles(omega: float, lags: np.ndarray) -> list:
    """Both wings at ``omega``; the left wing's k-th cycle starts ``lags[k]`` (s) after the
    right's (a lag that changes from cycle to cycle stretches or shortens the left cycles)."""
    T = 2 * np.pi / omega
    n = len(lags)
    right = [CycleRecord(1, k, k * T, omega, 0.0, 0.0, 0.0, 0.0, complete=True) for k in range(n)]
    starts = np.arange(n + 1) * T + np.r_[lags, lags[-1]]
    left = [
        CycleRecord(
            -1, k, starts[k], 2 * np.pi / (starts[k + 1] - starts[k]), 0.0, 0.0, 0.0, 0.0, complete=True
        )
        for k in range(n)
    ]
    return right + left


def _sampled_phase_means(cycles: list, samples: int = 4000) -> np.ndarray:
    """The same means by brute force: each wing's phase sampled densely over each right cycle."""

    def phase(side, t):
        own = [c for c in cycles if c.side == side and c.t_start <= t]
        c = own[-1]
        return 2 * np.pi * c.index + c.omega * (t - c.t_start)

    out = []
    for c in (c for c in cycles if c.side == 1):
        ts = c.t_start + (np.arange(samples) + 0.5) / samples * c.period
        d = np.mean([phase(1, t) - phase(-1, t) for t in ts])
        out.append((d + np.pi) % (2 * np.pi) - np.pi)
    return np.array(out)


def test_cycle_mean_phase_difference_is_the_lag_in_wingbeat_phase():
    omega = 2 * np.pi * 120.0
    T = 2 * np.pi / omega
    # a constant lag of a tenth of a wingbeat: right ahead by 0.2 pi, every cycle
    ph = cycle_mean_phase_difference(_lagged_cycles(omega, np.full(20, 0.1 * T)))
    assert ph == pytest.approx(np.full(20, 0.2 * np.pi), abs=1e-9)
    # a lag drifting to half a wingbeat (antiphase) and beyond (wrapped to [-pi, pi]); checked
    # against the phases sampled densely (midpoint rule: error ~ 1/samples of a wingbeat)
    cycles = _lagged_cycles(omega, np.linspace(0.0, 0.7 * T, 30))
    ph = cycle_mean_phase_difference(cycles)
    assert ph == pytest.approx(_sampled_phase_means(cycles), abs=2e-3)
    assert np.max(np.abs(ph)) > 0.9 * np.pi


def test_antiphase_for_more_than_ten_wingbeats_is_degraded():
    omega = 2 * np.pi * 120.0
    T = 2 * np.pi / omega
    for n_out, degraded in ((ANTIPHASE_WINGBEATS, False), (ANTIPHASE_WINGBEATS + 1, True)):
        lags = np.zeros(60)
        lags[20 : 20 + n_out] = 0.5 * T  # half a wingbeat apart for n_out wingbeats
        h = assess(SimpleNamespace(status="ok", cycles=_lagged_cycles(omega, lags)))
        assert h["max_phase_difference_rad"] == pytest.approx(np.pi, abs=1e-9)
        assert (h["status"] == "degraded") is degraded
        assert any("wings flapping out of phase" in w for w in h["warnings"]) is degraded


def _rocking_rows(amp_rad: float, f_hz: float, duration: float, n_per_beat: int, ramp_rad_s: float):
    """Recorded rows (time, 6 unused state columns, quaternion): a pitch rocking of amplitude
    ``amp_rad`` at the wingbeat frequency on top of a slow turn about x (``ramp_rad_s``)."""
    t = np.arange(int(duration * f_hz * n_per_beat)) / (f_hz * n_per_beat)
    roll = ramp_rad_s * t
    pitch = amp_rad * np.sin(2 * np.pi * f_hz * t + 0.3)
    # q = q_x(roll) q_y(pitch)
    cr, sr, cp, sp = np.cos(roll / 2), np.sin(roll / 2), np.cos(pitch / 2), np.sin(pitch / 2)
    q = np.stack([cr * cp, sr * cp, cr * sp, sr * sp], axis=1)
    rows = np.zeros((t.size, 11))
    rows[:, 0], rows[:, 7:11] = t, q
    return rows


def test_rocking_observer_measures_the_peak_to_peak_and_ignores_a_slow_turn():
    f = 120.0
    amp = np.radians(2.0)  # 4 deg peak to peak
    rows = _rocking_rows(amp, f, 0.5, 48, ramp_rad_s=1.0)
    obs = RockingObserver(1.0 / f)
    obs(rows)
    # 48 samples per wingbeat catch the peaks within 1 - cos(pi/48) = 0.2 %; the turn (1 rad/s,
    # 0.5 deg per wingbeat) is taken out, and it crosses the pitch only at second order
    assert obs.max == pytest.approx(2 * amp, rel=5e-3)
    # chunks of any size give the same answer (windows are carried across chunks)
    chunked = RockingObserver(1.0 / f)
    rng = np.random.default_rng(3)
    cuts = np.sort(rng.choice(np.arange(1, len(rows)), 25, replace=False))
    for part in np.split(rows, cuts):
        chunked(part)
    assert chunked.max == pytest.approx(obs.max, rel=1e-12)


def test_rocking_beyond_the_tolerance_is_degraded():
    om = np.full(50, 2 * np.pi * 120.0)
    cyc = _cycles(om, om)
    calm = SimpleNamespace(status="ok", cycles=cyc, rocking=np.radians(4.0))
    rocking = SimpleNamespace(status="ok", cycles=cyc, rocking=np.radians(6.0))
    assert assess(calm)["status"] == "ok"
    h = assess(rocking)
    assert h["status"] == "degraded" and h["max_rocking_deg"] == pytest.approx(6.0)
    assert any("rocking" in w for w in h["warnings"])
    # the mission allows more
    assert assess(rocking, {"tolerance": {"rocking": np.radians(8.0)}})["status"] == "ok"


def test_limit_cycle_is_told_from_jitter_by_its_coherence():
    """A limit cycle repeats itself; the jitter noisy readings put on the frequency does not.
    Of three sequences with the same mean step from one wingbeat to the next (0.45 % of omega,
    more than twice the limit; the paper mission behind 0.1 mm, 0.2 deg and 5 deg/s of sensor
    noise read 0.65 % with unfiltered rate readings, 0.2 % as flown now), the
    period-2 alternation and the oscillation of period 9 wingbeats (the deliberately wrong
    gains of tests/acceptance/test_envelope.py swing at about that period) are limit cycles,
    and independent jitter is not."""
    n, rng = 1700, np.random.default_rng(3)
    k = np.arange(n)
    shapes = {
        "alternation": (-1.0) ** k,
        "period_9": np.sin(2 * np.pi * k / 9),
        "jitter": rng.standard_normal(n),
    }
    for name, shape in shapes.items():
        step = np.mean(np.abs(np.diff(shape[n // 2 :])))
        om = 754.0 * (1 + 0.0045 * shape / step)
        h = assess(SimpleNamespace(status="ok", cycles=_cycles(om, om)), {})
        assert h["limit_cycle_ratio"] == pytest.approx(0.0045, rel=0.02)
        coherent = name != "jitter"
        # a steady oscillation comes back whole one period later (coherence 1 to within the
        # sampling of a period of 9 at whole wingbeats: cos(2 pi / 18) at worst); 850 samples of
        # jitter without memory read about 2.5 / sqrt(850) = 0.09, the largest of 31 correlations
        if coherent:
            assert h["limit_cycle_coherence"] > 0.9
        else:
            assert h["limit_cycle_coherence"] < 0.2
        assert (h["status"] == "degraded") == coherent, (name, h)
        assert any("limit cycle" in w for w in h["warnings"]) == coherent


def test_a_limit_cycle_buried_in_jitter_is_still_caught():
    """A period-2 alternation of 0.4 % of omega with as much jitter again on top: the jitter
    lowers the coherence to about the alternation's share of the variance, not to 0, and the
    flight is degraded."""
    n, rng = 1700, np.random.default_rng(4)
    shape = 0.004 * (-1.0) ** np.arange(n) + 0.004 * rng.standard_normal(n)
    h = assess(SimpleNamespace(status="ok", cycles=_cycles(754.0 * (1 + shape), 754.0 * (1 + shape))), {})
    assert 0.3 < h["limit_cycle_coherence"] < 0.7
    assert h["status"] == "degraded"


def _rotation_from(q0: np.ndarray, q: np.ndarray) -> np.ndarray:
    w0, v0 = q0[:, 0], -q0[:, 1:]
    w1, v1 = q[:, 0], q[:, 1:]
    sc = w0 * w1 - np.sum(v0 * v1, axis=1)
    vec = w0[:, None] * v1 + w1[:, None] * v0 + np.cross(v0, v1)
    return 2.0 * vec * np.where(sc < 0, -1.0, 1.0)[:, None]


def _windows_plain(data: np.ndarray, period: float):
    """RockingObserver's windows as first written, in numpy (the reference of its compiled
    kernel): the index of the last window's start, each done window's peak to peak and rows."""
    win = np.floor(data[:, 0] / period).astype(np.int64)
    starts = np.flatnonzero(np.r_[True, win[1:] != win[:-1]])
    if starts.size < 2:
        return starts[-1], np.zeros(0), np.zeros(0, np.int64)
    n = starts[-1]
    counts = np.diff(starts)
    q = data[:, 1:5] / np.linalg.norm(data[:, 1:5], axis=1)[:, None]
    e = _rotation_from(np.repeat(q[starts[:-1]], counts, axis=0), q[:n])
    e_end = _rotation_from(q[starts[:-1]], q[starts[1:]])
    t = data[:, 0]
    t_a = np.repeat(t[starts[:-1]], counts)
    span = np.repeat(t[starts[1:]] - t[starts[:-1]], counts)
    e = e - ((t[:n] - t_a) / span)[:, None] * np.repeat(e_end, counts, axis=0)
    hi = np.maximum.reduceat(e, starts[:-1], axis=0)
    lo = np.minimum.reduceat(e, starts[:-1], axis=0)
    return starts[-1], np.max(hi - lo, axis=1), counts


@pytest.mark.parametrize("seed", range(6))
def test_the_compiled_rocking_windows_are_their_numpy_form_bit_for_bit(seed):
    """On rocking rows with noise on the quaternion (not normalised), windows of too few rows
    (a coarse record) and, for some seeds, a non-finite attitude: every window's peak to peak
    and rows, and the tail, as the numpy form gives them (bytes); fed in chunks of random sizes,
    the observer's largest peak to peak is the one of the whole."""
    from flapcli.control.healthkernel import rocking_windows

    rng = np.random.default_rng(seed)
    f = rng.uniform(40.0, 400.0)
    per_beat = int(rng.choice([3, 5, 24, 48]))
    rows = _rocking_rows(np.radians(rng.uniform(0.1, 8.0)), f, 0.3, per_beat, ramp_rad_s=rng.normal())
    rows[:, 7:11] *= 1.0 + 0.05 * rng.normal(size=(len(rows), 4))
    if seed % 3 == 2:
        rows[len(rows) // 2, 8] = np.nan
    data = np.ascontiguousarray(rows[:, [0, 7, 8, 9, 10]])
    ptp, counts = np.empty(len(data)), np.empty(len(data), np.int64)
    last, done = rocking_windows(data, 1.0 / f, ptp, counts)
    want = _windows_plain(data, 1.0 / f)
    assert last == want[0] and done == len(want[1]) > 10
    assert ptp[:done].tobytes() == want[1].tobytes() and counts[:done].tobytes() == want[2].tobytes()
    obs, chunked = RockingObserver(1.0 / f), RockingObserver(1.0 / f)
    obs(rows)
    for part in np.split(rows, np.sort(rng.choice(np.arange(1, len(rows)), 12, replace=False))):
        chunked(part)
    sel = want[1][want[2] >= RockingObserver.MIN_ROWS]
    whole = (float(sel.max()) if np.all(np.isfinite(sel)) else math.inf) if sel.size else math.nan
    assert [obs.max, chunked.max] == [whole, whole] or math.isnan(whole) and math.isnan(obs.max)
