"""The designs of a study: a full grid, a Latin hypercube, random samples, or Saltelli's design
for Sobol' indices, each in a fixed order (the same seed gives the same designs), and the stable
id of a design.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
from collections.abc import Iterator, Sequence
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


class GridDesigns(Sequence):
    """The designs of a full grid, each made from its index when asked for (the order of
    :func:`itertools.product`: the last parameter varies fastest), so that a grid of ten million
    designs is a few hundred bytes until it is walked. ``len``, indexing and iteration."""

    def __init__(self, paths: Sequence[str], values: Sequence[Sequence[float]]):
        self.paths = tuple(paths)
        self.values = [tuple(map(float, v)) for v in values]
        self._n = math.prod(len(v) for v in self.values)

    def __len__(self) -> int:
        return self._n

    def __getitem__(self, i):  # type: ignore[override]
        if isinstance(i, slice):
            return [self[j] for j in range(*i.indices(self._n))]
        i = int(i)
        if i < 0:
            i += self._n
        if not 0 <= i < self._n:
            raise IndexError(f"design {i} of a grid of {self._n}")
        picked = []
        for vals in reversed(self.values):
            i, r = divmod(i, len(vals))
            picked.append(vals[r])
        return dict(zip(self.paths, reversed(picked), strict=True))

    def __iter__(self) -> Iterator[dict]:
        for combo in itertools.product(*self.values):
            yield dict(zip(self.paths, combo, strict=True))


class ArrayDesigns(Sequence):
    """Sampled designs kept as one float array (parameter x design, 8 bytes a value), each
    design made into a dict only when asked for."""

    def __init__(self, paths: Sequence[str], columns: np.ndarray):
        self.paths = tuple(paths)
        self.columns = np.asarray(columns, float).reshape(len(self.paths), -1)

    def __len__(self) -> int:
        return int(self.columns.shape[1])

    def __getitem__(self, i):  # type: ignore[override]
        if isinstance(i, slice):
            return [self[j] for j in range(*i.indices(len(self)))]
        return dict(zip(self.paths, map(float, self.columns[:, i]), strict=True))

    def __iter__(self) -> Iterator[dict]:
        for k in range(0, len(self), 4096):
            block = self.columns[:, k : k + 4096].T.tolist()
            for row in block:
                yield dict(zip(self.paths, row, strict=True))


def design_sequence(spec: SweepSpec) -> Sequence[dict]:
    """The designs of a sweep as a sequence that holds them compactly (a grid: nothing but its
    axes; a sample: one float array), in the order and with the values of
    :func:`generate_designs`. Sobol' designs are a list."""
    paths = spec.paths
    if spec.design == "grid":
        return GridDesigns(paths, [p.grid() for p in spec.parameters])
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
    cols = np.array([p.from_unit(u[:, j]) for j, p in enumerate(spec.parameters)], float).reshape(d, n)
    return ArrayDesigns(paths, cols)


def generate_designs(spec: SweepSpec) -> list[dict]:
    """The designs of a sweep, in a fixed order (the same seed gives the same designs)."""
    designs = design_sequence(spec)
    return designs if isinstance(designs, list) else list(designs)
