"""Compiled kernels of the moving air (:mod:`flapcli.environment` holds its specs and tables):
the turbulence's Gauss-Markov recursion and the wind at a time, on plain float arrays."""

from __future__ import annotations

import math

from ..jit import njit


@njit(cache=True)
def gauss_markov(e, a, sigma, out):
    """``out[k] = a out[k-1] + sigma sqrt(1 - a^2) e[k]``, ``out[0] = sigma e[0]`` (per column)."""
    b = sigma * math.sqrt(max(0.0, 1.0 - a * a))
    for j in range(3):
        out[0, j] = sigma * e[0, j]
    for k in range(1, e.shape[0]):
        for j in range(3):
            out[k, j] = a * out[k - 1, j] + b * e[k, j]


@njit(cache=True)
def wind_at(t, wind, gusts, turbulence, dt, out):
    """The wind (m/s, inertial) at time ``t`` (s) into ``out`` (3,) (see
    :class:`flapcli.environment.AirField`)."""
    for j in range(3):
        out[j] = wind[j]
    for g in range(gusts.shape[0]):
        tau = (t - gusts[g, 0]) / gusts[g, 1]
        if tau < 0.0 or tau >= 1.0:
            continue
        s = 1.0 if gusts[g, 5] == 1.0 else 0.5 * (1.0 - math.cos(2.0 * math.pi * tau))
        for j in range(3):
            out[j] += s * gusts[g, 2 + j]
    n = turbulence.shape[0]
    if n > 0 and dt > 0.0:
        x = t / dt
        if x <= 0.0:
            i, f = 0, 0.0
        elif x >= n - 1:
            i, f = n - 2, 1.0
        else:
            i = int(math.floor(x))
            f = x - i
        for j in range(3):
            out[j] += (1.0 - f) * turbulence[i, j] + f * turbulence[i + 1, j]
