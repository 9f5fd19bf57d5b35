"""Flight health (flapcli.control.health): the limit-cycle ratio, the saturated fraction and
the tracking tolerance decide degraded; diverged stays diverged."""

from types import SimpleNamespace

import numpy as np
import pytest

from flapcli.control.health import LIMIT_CYCLE_RATIO_MAX, assess, limit_cycle_ratio, saturated_fraction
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
    assert h == {"status": "ok", "warnings": [], "limit_cycle_ratio": 0.0, "saturated_fraction": 0.0}
    bad = SimpleNamespace(status="diverged", cycles=_cycles(om, om))
    h = assess(bad, {"max_position_error_m": 1.0, "max_attitude_error_deg": 90.0})
    assert h["status"] == "diverged" and len(h["warnings"]) == 2
    assert saturated_fraction(bad.cycles) == 0.0  # an open-loop controller reports none
