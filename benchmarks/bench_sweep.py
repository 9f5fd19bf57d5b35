"""Benchmark: designs per second of a sweep with metrics [derivatives, rank], 1 and 2 workers.

Closed forms only (no per-design quadrature). Measures the whole evaluation path of
``flapcli sweep``: design generation is excluded, batched evaluation, CSV formatting in the
workers and the appends in the parent are included. Run: ``python benchmarks/bench_sweep.py``.
"""

import os
import tempfile
import time
from pathlib import Path

from flapcli.report.sweep import ResultsCSV
from flapcli.sweep import ParameterSpec, SweepSpec, evaluate_batch, generate_designs, run_sweep
from flapcli.vehicle import paper_vehicle


def _spin(n: int) -> int:
    s = 0
    for i in range(n):
        s += i * i
    return s


def machine_ceiling(n: int = 8_000_000) -> float:
    """Throughput speed-up of 2 processes over 1 on pure CPU work with no communication: what
    the machine itself allows (a VM's vCPUs may share a physical core)."""
    import multiprocessing as mp

    t0 = time.perf_counter()
    _spin(n)
    t1 = time.perf_counter() - t0
    with mp.get_context("fork").Pool(2) as p:
        t0 = time.perf_counter()
        p.map(_spin, [n, n])
        t2 = time.perf_counter() - t0
    return 2 * t1 / t2


def main(n: int = 60000) -> None:
    spec = SweepSpec(
        "bench",
        paper_vehicle(),
        (
            ParameterSpec("wing.length", low=10e-3, high=20e-3),
            ParameterSpec("wing.chord", low=3e-3, high=5e-3),
            ParameterSpec("mass", low=80e-6, high=100e-6),
        ),
        design="lhs",
        samples=n,
        seed=1,
        batch_size=1000,
    )
    designs = list(enumerate(generate_designs(spec)))
    probe = evaluate_batch(spec.base, [(0, {})], spec.metrics)[0]
    cols = ["design_index", "design_id", *spec.paths, "status", "reason"]
    cols += [k for k in probe if k not in cols]
    rates = {}
    for workers in (1, 2):
        with tempfile.TemporaryDirectory() as d:
            csvw = ResultsCSV(Path(d) / "results.csv", cols)
            t0 = time.perf_counter()
            run_sweep(spec, designs, csvw.append_text, workers=workers, columns=cols)
            dt = time.perf_counter() - t0
        rates[workers] = n / dt
        print(f"{workers} worker(s): {n} designs in {dt:.2f} s -> {rates[workers]:.0f} designs/s")
    print(
        f"speed-up 1 -> 2 workers: {rates[2] / rates[1]:.2f}x "
        f"(targets: >= 2000 designs/s with 2 workers, >= 1.7x); cpu_count={os.cpu_count()}"
    )
    print(f"machine ceiling (2 processes of pure CPU work, no communication): {machine_ceiling():.2f}x")


if __name__ == "__main__":
    main()
