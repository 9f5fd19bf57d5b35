"""Compiled kernel of :class:`flapcli.control.health.RockingObserver` (the flight loop hands it
every chunk of recorded rows): the same numbers as the numpy form it replaced, bit for bit (the
same IEEE operations in the same order; tests/unit/test_health.py holds it to that form)."""

from __future__ import annotations

import math

import numpy as np

from ..jit import njit
from .lawkernel import _np_max, _np_min


@njit(cache=True, inline="always")
def _rotation_from(q0, a, q, b, out):
    """Rotation vector (3,) of ``q0[a]^-1 q[b]`` (body axes of ``q0[a]``), small-angle: twice the
    vector part, its scalar part made positive (:func:`flapcli.control.health._rotation_from`)."""
    w0, x0, y0, z0 = q0[a, 0], -q0[a, 1], -q0[a, 2], -q0[a, 3]
    w1, x1, y1, z1 = q[b, 0], q[b, 1], q[b, 2], q[b, 3]
    sc = w0 * w1 - ((x0 * x1 + y0 * y1) + z0 * z1)
    s = -1.0 if sc < 0 else 1.0
    out[0] = 2.0 * ((w0 * x1 + w1 * x0) + (y0 * z1 - z0 * y1)) * s
    out[1] = 2.0 * ((w0 * y1 + w1 * y0) + (z0 * x1 - x0 * z1)) * s
    out[2] = 2.0 * ((w0 * z1 + w1 * z0) + (x0 * y1 - y0 * x1)) * s


@njit(cache=True)
def rocking_windows(data, period, ptp, rows):
    """The windows of one ``period`` (s) in ``data`` (m, 5: time, attitude quaternion) done in
    this chunk (each followed by the next one's first row), as
    :class:`flapcli.control.health.RockingObserver` takes them: each window's peak to peak (rad,
    the largest of the three axes) into ``ptp`` and its number of rows into ``rows`` (both (m,)).
    Returns the index of the last window's first row (the tail carried to the next chunk) and
    the number of windows done."""
    m = data.shape[0]
    starts = np.empty(m, np.int64)
    ns = 0
    prev = np.int64(0)
    for i in range(m):
        w = np.int64(np.floor(data[i, 0] / period))
        if i == 0 or w != prev:
            starts[ns] = i
            ns += 1
        prev = w
    last = starts[ns - 1]
    q = np.empty((m, 4))
    for i in range(last + 1):
        a, b, c, d = data[i, 1], data[i, 2], data[i, 3], data[i, 4]
        nq = math.sqrt(((a * a + b * b) + c * c) + d * d)
        q[i, 0], q[i, 1], q[i, 2], q[i, 3] = a / nq, b / nq, c / nq, d / nq
    e = np.empty(3)
    e_end = np.empty(3)
    hi = np.empty(3)
    lo = np.empty(3)
    for k in range(ns - 1):
        a, b = starts[k], starts[k + 1]
        # the straight line from the window's first row to the next window's first row
        _rotation_from(q, a, q, b, e_end)
        t_a = data[a, 0]
        span = data[b, 0] - t_a
        for i in range(a, b):
            _rotation_from(q, a, q, i, e)
            f = (data[i, 0] - t_a) / span
            for j in range(3):
                v = e[j] - f * e_end[j]
                if i == a:
                    hi[j] = lo[j] = v
                else:
                    hi[j] = _np_max(hi[j], v)
                    lo[j] = _np_min(lo[j], v)
        ptp[k] = _np_max(_np_max(hi[0] - lo[0], hi[1] - lo[1]), hi[2] - lo[2])
        rows[k] = b - a
    return last, ns - 1
