"""The designs of a study: a full grid, a Latin hypercube, random samples, or Saltelli's design
for Sobol' indices, each in a fixed order (the same seed gives the same designs), and the stable
id of a design.
"""

from __future__ import annotations

import hashlib
import itertools
import json
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # annotations only (specs imports normal_ppf from here)
    from .specs import SweepSpec


def design_id(params: dict) -> str:
    """Stable 12-hex hash of a design's parameter values (paths sorted, floats as repr)."""
    key = json.dumps({k: repr(float(v)) for k, v in sorted(params.items())}, sort_keys=True)
    return hashlib.sha1(key.encode()).hexdigest()[:12]


def latin_hypercube(n: int, d: int, seed: int | None) -> np.ndarray:
    """``n`` Latin hypercube samples on (0, 1)^d: each column takes one value in each of the
    ``n`` equal strata, in a random order, at a random point of the stratum. The same numbers as
    ``scipy.stats.qmc.LatinHypercube(d, seed=np.random.default_rng(seed)).random(n)`` (the
    scrambled design, tested), without importing scipy.stats (0.7 s)."""
    # scipy draws from a child of the seed's generator (SeedSequence.spawn), so do we
    rng = np.random.Generator(np.random.PCG64(np.random.default_rng(seed).bit_generator.seed_seq.spawn(1)[0]))
    jitter = rng.uniform(size=(n, d))
    perms = np.tile(np.arange(1, n + 1), (d, 1))
    for i in range(d):
        rng.shuffle(perms[i, :])
    return (perms.T - jitter) / n


def normal_ppf(u: np.ndarray) -> np.ndarray:
    """The standard normal distribution's quantile function at ``u`` in (0, 1) (Wichura's
    AS241 through :class:`statistics.NormalDist`, to round-off)."""
    from statistics import NormalDist

    inv = NormalDist().inv_cdf
    u = np.asarray(u, float)
    return np.fromiter((inv(x) for x in u.ravel()), float, u.size).reshape(u.shape)


def generate_designs(spec: SweepSpec) -> list[dict]:
    """The designs of a sweep, in a fixed order (the same seed gives the same designs)."""
    paths = spec.paths
    if spec.design == "grid":
        combos = itertools.product(*(p.grid() for p in spec.parameters))
        return [dict(zip(paths, map(float, c), strict=True)) for c in combos]
    n, d = spec.samples, len(spec.parameters)
    if spec.design == "sobol":
        from .sensitivity import sobol_designs

        return sobol_designs(spec.parameters, n, spec.seed)
    if spec.design == "lhs":
        u = latin_hypercube(n, d, spec.seed)
    elif spec.design in ("random", "monte_carlo"):
        u = np.random.default_rng(spec.seed).random((n, d))
    else:
        raise ValueError(f"unknown design {spec.design!r}")
    cols = [p.from_unit(u[:, j]) for j, p in enumerate(spec.parameters)]
    return [{paths[j]: float(cols[j][i]) for j in range(d)} for i in range(n)]
