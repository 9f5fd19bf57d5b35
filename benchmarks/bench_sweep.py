"""Benchmark: designs per second of ``flapcli sweep`` with metrics [derivatives, rank], as a
user runs it (whole commands, fresh processes, results.csv written).

For 1 and 2 local workers, and on a local Dask cluster of 2 single-threaded workers when
dask is installed: the wall time of a 40,000-design grid and of a 4,000-design grid; the
marginal rate is ``36,000 / (t_40k - t_4k)`` (start-up, design generation and the figures of
the summary cancel), the overall rate ``40,000 / t_40k``. Beside them, the machine's own
parallel ceiling: the speed-up of 2 processes over 1 on pure CPU work with no communication
(a VM's vCPUs may share a physical core).

Run: ``python benchmarks/bench_sweep.py`` (about a minute).
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
ENV = {**os.environ, "NUMBA_NUM_THREADS": "1"}


def _spin(n: int) -> int:
    s = 0
    for i in range(n):
        s += i * i
    return s


def machine_ceiling(n: int = 8_000_000) -> float:
    """Throughput speed-up of 2 processes over 1 on pure CPU work, no communication."""
    import multiprocessing as mp

    t0 = time.perf_counter()
    _spin(n)
    t1 = time.perf_counter() - t0
    with mp.get_context("fork").Pool(2) as p:
        t0 = time.perf_counter()
        p.map(_spin, [n, n])
        t2 = time.perf_counter() - t0
    return 2 * t1 / t2


def sweep_file(folder: Path, n_length: int, n_chord: int) -> Path:
    f = folder / f"grid_{n_length * n_chord}.yaml"
    f.write_text(
        f"name: bench\nvehicle: {ROOT / 'configs' / 'paper_vehicle.yaml'}\ndesign: grid\n"
        "parameters:\n"
        f"  wing.length: {{start: 10 mm, stop: 20 mm, num: {n_length}}}\n"
        f"  wing.chord: {{start: 3 mm, stop: 6 mm, num: {n_chord}}}\n"
        "metrics: [derivatives, rank]\n"
    )
    return f


def run(args: list[str]) -> float:
    t0 = time.perf_counter()
    out = subprocess.run(
        [sys.executable, "-m", "flapcli", *args], capture_output=True, text=True, env=ENV, cwd=ROOT
    )
    if out.returncode != 0:
        raise SystemExit(f"flapcli {' '.join(args)} failed ({out.returncode}): {out.stderr[-800:]}")
    return time.perf_counter() - t0


def measure(tmp: Path, label: str, extra: list[str]) -> float:
    big, small = sweep_file(tmp, 200, 200), sweep_file(tmp, 40, 100)
    t_big = min(
        run(["sweep", str(big), "--out", str(tmp / "big"), "--force", "--json", *extra]) for _ in range(2)
    )
    t_small = min(
        run(["sweep", str(small), "--out", str(tmp / "s"), "--force", "--json", *extra]) for _ in range(2)
    )
    rows = sum(1 for _ in open(tmp / "big" / "results.csv")) - 1
    assert rows == 40000, rows
    marginal = 36000 / (t_big - t_small)
    print(
        f"  {label:28s} 40k grid {t_big:5.2f} s ({40000 / t_big:6.0f} designs/s overall), "
        f"4k grid {t_small:4.2f} s -> marginal {marginal:6.0f} designs/s"
    )
    return marginal


def main() -> None:
    print("flapcli sweep, metrics [derivatives, rank], results.csv included (best of 2 fresh processes):")
    rates = {}
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        rates[1] = measure(tmp, "--workers 1", ["--workers", "1"])
        rates[2] = measure(tmp, "--workers 2", ["--workers", "2"])
        try:
            from dask.distributed import LocalCluster
        except ImportError:
            print("  (dask not installed: no Dask run)")
        else:
            with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0") as c:
                rates["dask"] = measure(tmp, "Dask, 2 workers x 1 thread", ["--dask", c.scheduler_address])
    print(
        f"  target: >= 10000 designs/s marginal with --workers 1: {'met' if rates[1] >= 10000 else 'NOT met'}"
    )
    print(f"  speed-up 1 -> 2 workers: {rates[2] / rates[1]:.2f}x", end="")
    if "dask" in rates:
        print(f"; Dask 2 workers over 1 local worker: {rates['dask'] / rates[1]:.2f}x", end="")
    ceiling = machine_ceiling()
    print(f"; machine ceiling (2 processes of pure CPU work): {ceiling:.2f}x; cpu_count={os.cpu_count()}")


if __name__ == "__main__":
    main()
