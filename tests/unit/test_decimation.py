"""Min/max decimation of the time histories the flight figures draw (flightdata.envelope)."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from flapcli.flightdata import bucket_edges, envelope, envelope_times


@settings(max_examples=60, deadline=None)
@given(
    n=st.integers(2, 3000),
    buckets=st.integers(1, 400),
    cols=st.integers(1, 3),
    seed=st.integers(0, 2**31),
)
def test_envelope_keeps_every_spans_extremes_in_order_and_the_end_points(n, buckets, cols, seed):
    rng = np.random.default_rng(seed)
    y = rng.normal(size=(n, cols)).cumsum(axis=0) + np.sin(np.arange(n))[:, None]
    t = np.sort(rng.uniform(0, 10, n))
    edges = bucket_edges(n, buckets)
    assert edges[0] == 0 and edges[-1] == n and np.all(np.diff(edges) > 0)
    e, te = envelope(y, edges), envelope_times(t, edges)
    spans = len(edges) - 1
    assert e.shape == (2 * spans + 2, cols) and te.shape == (2 * spans + 2,)
    assert np.array_equal(e[0], y[0]) and np.array_equal(e[-1], y[-1])  # exact end points
    assert te[0] == t[0] and te[-1] == t[-1] and np.all(np.diff(te) >= 0)
    for k in range(spans):
        seg = y[edges[k] : edges[k + 1]]
        pair = e[1 + 2 * k : 3 + 2 * k]
        assert np.array_equal(np.sort(pair, axis=0), np.stack([seg.min(0), seg.max(0)]))
        # the extreme that occurs first comes first
        first_is_min = np.argmin(seg, 0) <= np.argmax(seg, 0)
        assert np.array_equal(pair[0], np.where(first_is_min, seg.min(0), seg.max(0)))
    # nothing is invented: every point drawn is a sample of its column
    for j in range(cols):
        assert np.isin(e[:, j], y[:, j]).all()


def test_envelope_of_a_1d_signal_is_1d_and_keeps_its_peak():
    t = np.linspace(0, 14, 28_000)
    y = 0.05 * np.sin(2 * np.pi * 120 * t) + 0.01 * t  # a wingbeat ripple on a drift
    edges = bucket_edges(len(t), 1500)
    e = envelope(y, edges)
    assert e.ndim == 1 and len(e) == 3002
    assert e.max() == y.max() and e.min() == y.min()
