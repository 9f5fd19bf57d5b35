"""Forcing-function invariants: period, segment continuity, continuity across cycles."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from flapcli.kinematics import StrokeCycle, cycle_from_bias

OMEGA0 = 754.28


@settings(max_examples=60, deadline=None)
@given(frac=st.floats(-0.45, 0.45), w=st.floats(300, 1500))
def test_period_is_two_pi_over_omega_for_any_delta(frac, w):
    cyc = StrokeCycle(w, frac * w)
    b = cyc.segment_bounds()
    assert b[-1] == pytest.approx(2 * np.pi / w, rel=1e-14)
    assert np.all(np.diff(b) > 0)
    # the upstroke lasts pi/(w - delta) and the downstroke the rest
    assert b[1] == pytest.approx(np.pi / (w - frac * w), rel=1e-14)
    # phase reaches exactly pi at the end of the upstroke and 2 pi at the end of the cycle
    th, _ = cyc.phase(np.array([b[1] * (1 - 1e-15), b[1], b[-1] * (1 - 1e-15)]))
    assert th[0] == pytest.approx(np.pi, rel=1e-12)
    assert th[1] == pytest.approx(np.pi, rel=1e-12)
    assert th[2] == pytest.approx(2 * np.pi, rel=1e-12)


@settings(max_examples=40, deadline=None)
@given(frac=st.floats(-0.4, 0.4), off=st.floats(-0.3, 0.3), dA=st.floats(-0.3, 0.3))
def test_position_continuous_inside_cycle(frac, off, dA):
    cyc = StrokeCycle(OMEGA0, frac * OMEGA0, off, dA)
    eps = 1e-12 * cyc.period
    for tb in cyc.segment_bounds()[1:3]:
        left, right = cyc.position(np.array([tb - eps, tb]))
        assert left == pytest.approx(right, abs=1e-9)


@settings(max_examples=30, deadline=None)
@given(
    etas=st.lists(st.floats(-0.2, 0.2), min_size=3, max_size=8),
    fracs=st.lists(st.floats(-0.3, 0.3), min_size=8, max_size=8),
)
def test_realizable_timing_is_continuous_across_cycles(etas, fracs):
    """Position and rate match at every cycle boundary, whatever the bias sequence."""
    prev = 0.0
    cycles = []
    for i, eta in enumerate(etas):
        cycles.append(cycle_from_bias(OMEGA0 * (1 + 0.1 * fracs[i]), fracs[i] * 200, eta, prev, "realizable"))
        prev = eta
    for a, b in zip(cycles[:-1], cycles[1:], strict=True):
        end = a.position(a.period * (1 - 1e-14))
        assert end == pytest.approx(b.position(0.0), abs=1e-9)
        assert a.rate(a.period * (1 - 1e-14)) == pytest.approx(0.0, abs=1e-6)
        assert b.rate(0.0) == pytest.approx(0.0, abs=1e-12)


def test_paper_timing_jumps_by_second_difference():
    # docs/theory/model.md: the paper timing jumps by eta_(i+1) - 2 eta_i + eta_(i-1) at boundaries
    e0, e1, e2 = 0.0, 0.05, 0.02
    a = cycle_from_bias(OMEGA0, 0.0, e1, e0, "paper")
    b = cycle_from_bias(OMEGA0, 0.0, e2, e1, "paper")
    jump = b.position(0.0) - a.position(a.period * (1 - 1e-14))
    assert jump == pytest.approx(e2 - 2 * e1 + e0, abs=1e-9)
