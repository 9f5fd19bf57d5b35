"""Was a flight healthy? A pure function of a :class:`~flapcli.sim.FlightResult` and the
controller's summary: no flying, no files.

A flight that finished (simulator status ``ok``) is ``degraded`` when any of these holds, each
with one warning line:

* a wingbeat-to-wingbeat limit cycle: ``limit_cycle_ratio`` (the mean of |omega_i -
  omega_(i-1)| over the second half of each wing's cycles, divided by the mean omega there, the
  larger of the two wings) times the square root of ``limit_cycle_coherence`` above
  :data:`LIMIT_CYCLE_RATIO_MAX`. A smooth manoeuvre changes the frequency by far less per
  wingbeat (the fast mission: 2e-4); an alternating loop by percents. The coherence
  (:func:`frequency_coherence`) tells a limit cycle, which repeats itself, from the random
  jitter that noisy readings make the feedback put on the frequency: it is the share of the
  frequency's variance that comes back one period later (1 for a period-2 alternation or any
  steady oscillation of period up to :data:`COHERENCE_LAGS` wingbeats, near 0 for jitter);
* inputs at a limit (the allocation scaled a command down or an input sits on its bound) in
  more than :data:`SATURATED_FRACTION_MAX` of the wingbeats (``saturated_fraction``);
* a tracking error beyond what the mission allows: the largest position error or attitude
  error above ``controller.tolerance`` (``position``, ``attitude``; defaults
  :data:`DEFAULT_TOLERANCE`);
* wings flapping out of phase: the cycle-mean phase difference between the wings (right minus
  left, wrapped to [-pi, pi]) beyond :data:`ANTIPHASE_RAD` for more than
  :data:`ANTIPHASE_WINGBEATS` wingbeats in a row (``max_phase_difference_rad``,
  :func:`cycle_mean_phase_difference`). Out of phase, the wings' drag no longer cancels and the
  body rocks at the wingbeat; the cycle means can look fine while it does;
* within-wingbeat attitude rocking beyond ``controller.tolerance.rocking`` (default 5 deg peak
  to peak; ``max_rocking_deg``, :class:`RockingObserver`).

``diverged`` and ``interrupted`` flights keep their status; their warnings are still reported.
"""

from __future__ import annotations

import math

import numpy as np

from .specs import Tolerance

LIMIT_CYCLE_RATIO_MAX = 2e-3
COHERENCE_LAGS = 32  # wingbeats: the longest period a limit cycle is looked for at
SATURATED_FRACTION_MAX = 0.05
ANTIPHASE_RAD = 0.5 * math.pi  # cycle-mean phase difference beyond which the wings are out of phase
ANTIPHASE_WINGBEATS = 10  # ... for more than this many wingbeats in a row
DEFAULT_TOLERANCE = {
    "position": Tolerance().position,
    "attitude": Tolerance().attitude,
    "rocking": Tolerance().rocking,
}  # m, rad, rad peak to peak


def _clock_integral(starts: np.ndarray, index: np.ndarray, omega: np.ndarray, t: np.ndarray) -> np.ndarray:
    """The integral from the first start to ``t`` of one wing's phase (rad s), the phase being
    ``2 pi index + omega (t - start)`` within each cycle (exact: it is piecewise linear)."""
    dt = np.diff(starts)
    pieces = 2 * np.pi * index[:-1] * dt + 0.5 * omega[:-1] * dt**2
    cum = np.concatenate(([0.0], np.cumsum(pieces)))
    j = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(starts) - 1)
    s = t - starts[j]
    return cum[j] + 2 * np.pi * index[j] * s + 0.5 * omega[j] * s**2


def cycle_mean_phase_difference(cycles: list) -> np.ndarray:
    """The phase difference right minus left (rad of wingbeat phase) averaged over each
    complete right-wing cycle, wrapped to [-pi, pi] (one value per right cycle; empty when a
    wing has no cycles). Each wing's phase advances by 2 pi per cycle at its commanded
    frequency; the means are exact integrals of those piecewise linear clocks."""
    clocks = {}
    for side in (1, -1):
        own = [c for c in cycles if c.side == side]
        if not own:
            return np.zeros(0)
        clocks[side] = (
            np.array([c.t_start for c in own]),
            np.array([c.index for c in own], float),
            np.array([c.omega for c in own]),
        )
    ts, _, _ = clocks[1]
    right = [c for c in cycles if c.side == 1]
    ends = np.array([c.t_start + c.period if math.isfinite(c.period) else c.t_start for c in right])
    keep = np.array([c.complete for c in right]) & (ends > ts)
    a, b = ts[keep], ends[keep]
    if a.size == 0:
        return np.zeros(0)
    diff = (_clock_integral(*clocks[1], b) - _clock_integral(*clocks[1], a)) - (
        _clock_integral(*clocks[-1], b) - _clock_integral(*clocks[-1], a)
    )
    mean = diff / (b - a)
    return (mean + np.pi) % (2 * np.pi) - np.pi


def longest_run(flags: np.ndarray) -> int:
    """Length of the longest run of consecutive true values."""
    best = run = 0
    for f in np.asarray(flags, bool).tolist():
        run = run + 1 if f else 0
        best = max(best, run)
    return best


class RockingObserver:
    """Largest within-wingbeat attitude rocking of a flight (rad, peak to peak), fed with the
    rows the flight loop records (time, then the state: quaternion in columns 7-10).

    The time is cut into windows of one hover period ``period`` from t = 0. In each window the
    attitude is taken relative to its first row (small rotation vector, body axes), the straight
    line from its first row to the next window's first row (one period on) is taken out (the
    slow motion of a manoeuvre; the rocking, periodic, is back where it started), and the peak to
    peak of each axis is kept; ``max`` is the largest over axes and windows. A window needs at
    least 4 rows (``record_every`` small enough), else ``max`` stays nan; the last window of a
    flight, never followed by another, is not measured."""

    MIN_ROWS = 4

    def __init__(self, period: float):
        self.period = float(period)
        self.max = math.nan
        self._tail = np.zeros((0, 5))

    def __call__(self, rows: np.ndarray) -> None:
        if rows.shape[0] == 0 or not math.isfinite(self.period) or self.period <= 0:
            return
        from .healthkernel import rocking_windows  # (compiled: imported with the first rows)

        data = np.concatenate((self._tail, rows[:, [0, 7, 8, 9, 10]]))
        ptp, counts = np.empty(len(data)), np.empty(len(data), np.int64)
        last, done = rocking_windows(data, self.period, ptp, counts)
        # a window is done once the next one has begun: its line ends at the next one's first row
        self._tail = data[last:]
        ptp = ptp[:done][counts[:done] >= self.MIN_ROWS]
        if ptp.size:
            m = float(ptp.max()) if np.all(np.isfinite(ptp)) else math.inf
            self.max = m if math.isnan(self.max) else max(self.max, m)


def limit_cycle_ratio(cycles: list) -> float:
    """mean |omega_i - omega_(i-1)| / mean omega over the second half of each wing's
    complete cycles, the larger of the two wings (0 with fewer than three complete cycles)."""
    out = 0.0
    for side in (1, -1):
        om = np.array([c.omega for c in cycles if c.side == side and c.complete])
        om = om[len(om) // 2 :]
        if len(om) < 2 or not np.all(np.isfinite(om)) or np.mean(om) <= 0:
            continue
        out = max(out, float(np.mean(np.abs(np.diff(om))) / np.mean(om)))
    return out


def _second_halves(cycles: list):
    for side in (1, -1):
        om = np.array([c.omega for c in cycles if c.side == side and c.complete])
        yield om[len(om) // 2 :]


def frequency_coherence(cycles: list) -> float:
    """How much the wingbeat frequency repeats itself over the second half of each wing's
    complete cycles, the larger of the two wings (1 with fewer than three cycles there, so that
    the limit-cycle ratio alone decides).

    The frequency sequence less its straight-line trend (a manoeuvre's slow change) is
    correlated with itself shifted by 2 to :data:`COHERENCE_LAGS` wingbeats; the coherence is
    the largest of these correlations, at least 0. A limit cycle is periodic: a period-2
    alternation reads 1 at a shift of 2, a steady oscillation of period P reads about 1 at a
    shift of P. Independent jitter from wingbeat to wingbeat (noisy readings through the
    feedback) reads about 2.5 / sqrt(n) for n wingbeats (0.09 over 840): the largest of 31
    sample correlations of a sequence without memory. A shift of 1 is left out: jitter the
    loop answers in the next wingbeat is negatively correlated there, whatever its cause."""
    out = 0.0
    for om in _second_halves(cycles):
        if len(om) < 3 or not np.all(np.isfinite(om)):
            if len(om) >= 1:
                out = 1.0
            continue
        t = np.arange(len(om), dtype=float)
        x = om - np.polyval(np.polyfit(t, om, 1), t)
        var = float(x @ x)
        if var <= 0.0:
            continue
        lags = range(2, min(COHERENCE_LAGS, len(om) - 1) + 1)
        best = max((float(x[:-k] @ x[k:]) / var for k in lags), default=1.0)
        out = max(out, best)
    return min(max(out, 0.0), 1.0)


def saturated_fraction(cycles: list) -> float:
    """Share of the controller's computations (wingbeats) with an input at a limit, from
    the ``saturated`` flag it reports per cycle (0 for a controller that reports none)."""
    flags = [c.controller["saturated"] for c in cycles if "saturated" in c.controller]
    return float(np.mean(flags)) if flags else 0.0


def assess(res, summary: dict | None = None) -> dict:
    """``status`` (``ok``, ``degraded``, ``diverged``, ``interrupted``), ``warnings`` (one
    line per cause), ``limit_cycle_ratio``, ``saturated_fraction``,
    ``max_phase_difference_rad`` and ``max_rocking_deg`` of a flight (``res.rocking``: the
    :class:`RockingObserver`'s largest peak to peak, rad; nan when not measured)."""
    summary = summary or {}
    lcr = limit_cycle_ratio(res.cycles)
    coherence = frequency_coherence(res.cycles)
    sat = saturated_fraction(res.cycles)
    phase = cycle_mean_phase_difference(res.cycles)
    max_phase = float(np.max(np.abs(phase))) if phase.size else 0.0
    antiphase = longest_run(np.abs(phase) > ANTIPHASE_RAD)
    rocking = float(getattr(res, "rocking", math.nan))
    warnings = []
    if lcr * math.sqrt(coherence) > LIMIT_CYCLE_RATIO_MAX:
        warnings.append(
            f"wingbeat-to-wingbeat limit cycle: the frequency changes by {100 * lcr:.2g} % of omega "
            f"per wingbeat over the second half, and repeats itself (limit_cycle_ratio {lcr:.3g} "
            f"times the square root of limit_cycle_coherence {coherence:.2g} > {LIMIT_CYCLE_RATIO_MAX:g})"
        )
    if sat > SATURATED_FRACTION_MAX:
        warnings.append(
            f"inputs at a limit in {100 * sat:.3g} % of the wingbeats (more than "
            f"{100 * SATURATED_FRACTION_MAX:g} %)"
        )
    tol = dict(DEFAULT_TOLERANCE)
    tol.update(summary.get("tolerance") or {})
    err = summary.get("max_position_error_m")
    if err is not None and math.isfinite(err) and err > tol["position"]:
        warnings.append(
            f"tracking: position error up to {1e3 * err:.3g} mm, beyond the {1e3 * tol['position']:.3g} mm "
            "the mission allows (controller.tolerance.position)"
        )
    att = summary.get("max_attitude_error_deg")
    att_tol = math.degrees(tol["attitude"])
    if att is not None and math.isfinite(att) and att > att_tol:
        warnings.append(
            f"tracking: attitude error up to {att:.3g} deg, beyond the {att_tol:.3g} deg the mission "
            "allows (controller.tolerance.attitude)"
        )
    if antiphase > ANTIPHASE_WINGBEATS:
        warnings.append(
            f"wings flapping out of phase: the cycle-mean phase difference stays beyond "
            f"{math.degrees(ANTIPHASE_RAD):g} deg for {antiphase} wingbeats in a row (up to "
            f"{math.degrees(max_phase):.3g} deg; more than {ANTIPHASE_WINGBEATS} is degraded)"
        )
    if not math.isnan(rocking) and rocking > tol["rocking"]:
        warnings.append(
            f"attitude rocking of {math.degrees(rocking):.3g} deg peak to peak within a wingbeat, "
            f"beyond the {math.degrees(tol['rocking']):.3g} deg the mission allows "
            "(controller.tolerance.rocking)"
        )
    status = res.status
    if status == "ok" and warnings:
        status = "degraded"
    return {
        "status": status,
        "warnings": warnings,
        "limit_cycle_ratio": lcr,
        "limit_cycle_coherence": coherence,
        "saturated_fraction": sat,
        "max_phase_difference_rad": max_phase,
        "max_rocking_deg": math.degrees(rocking),
    }
