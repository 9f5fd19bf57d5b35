"""A kernel compiled in this process flies exactly as the same kernel loaded from numba's cache.

numba optimises a freshly compiled caller together with the callees it inlines; loaded from the
cache, the object code is the one written then. With some floating-point freedoms (no signed
zeros beside reassociation and contraction) the two differed by about 1e-15 relative, so a
clean clone (cold cache) flew a mission differently from every later run, and a sweep's pool
workers (loading the cache) differed from the parent that compiled. The test compiles the
flight kernel in a fresh cache folder, then loads it in a second process, and compares the
final states bit for bit: there is no tolerance, since the claim is identity.
"""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

SCRIPT = """
import numpy as np
from flapcli.averaging import hover_frequency
from flapcli.dynamics import initial_state, kernel_args, rk4_interval
from flapcli.vehicle import paper_vehicle
v = paper_vehicle()
w0 = hover_frequency(v)
k = kernel_args(v, "truth", 12)
y = initial_state((0, 0, 0), (0.01, 0.02, 0.0), (1, 0, 0, 0), (0.1, 0.2, 0.3))
# two unequal wings, so that no term cancels by symmetry
wings = np.array([[1.0, w0, 0.0, 0.0, 0.0, -1.0], [0.9, 1.01 * w0, 0.1, 0.0, 0.01, -1.0]])
states = np.empty((2000, 13))
rk4_interval(0.0, y, 2e-6, 2000, wings, k, np.zeros(6), states, np.zeros(19))
print(states[-1].tobytes().hex())
"""


@pytest.mark.slow
def test_compiled_and_cached_kernels_fly_identically(tmp_path):
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "numba"))

    def run() -> str:
        done = subprocess.run(
            [sys.executable, "-c", SCRIPT], env=env, capture_output=True, text=True, check=True
        )
        return done.stdout.strip()

    compiled = run()  # cold: compiles and writes the cache
    assert any((tmp_path / "numba").rglob("*.nbi")), "the first run wrote no cache"
    loaded = run()  # warm: loads what the first run wrote
    assert loaded == compiled
