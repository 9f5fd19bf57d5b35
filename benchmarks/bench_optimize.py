"""Benchmark: ``flapcli optimize`` on a flown problem with 1 and 2 local workers.

The problem: the paper vehicle's wing chord within 3.5-4.5 mm, the least hover power under a
flown constraint (the largest position error of a 1 s closed-loop hover, ``fly:``), by
differential evolution (one generation and the polish: about 40 designs, each a controller
design and a flight). Whole commands in fresh processes, run alternately, the best of
``--repeat`` kept; the speed-up of 2 workers over 1 is printed beside the machine's own
parallel ceiling (2 processes of pure CPU work, measured in the same run, before, between
and after the runs), with the CPU time of each run's whole process tree (what the workers
cost in all, whatever the machine's load), and the two answers are compared (they must be
identical: a flown design is one task wherever it runs). Issue 23 asks >= 1.4x.

Run: ``python benchmarks/bench_optimize.py`` (about a minute on a quiet 2-core machine).
"""

from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from bench_sweep import machine_ceiling

ROOT = Path(__file__).resolve().parents[1]
ENV = {**os.environ, "NUMBA_NUM_THREADS": "1"}
CPU: dict[int, list[float]] = {}  # CPU seconds of each run's whole process tree, by workers


def problem_file(folder: Path) -> Path:
    mission = folder / "hover_1s.yaml"
    text = (ROOT / "configs" / "hover_short.yaml").read_text()
    text = text.replace("vehicle: paper_vehicle.yaml", f"vehicle: {ROOT / 'configs' / 'paper_vehicle.yaml'}")
    mission.write_text(text.replace("duration: 2 s", "duration: 1 s"))
    f = folder / "optimize_flown.yaml"
    f.write_text(
        "name: flown-chord\n"
        f"vehicle: {ROOT / 'configs' / 'paper_vehicle.yaml'}\n"
        "variables:\n  wing.chord: {low: 3.5 mm, high: 4.5 mm}\n"
        "objective: {minimize: hover_power_W}\n"
        "constraints:\n  - {metric: fly_max_position_error_m, max: 0.005}\n"
        "method: differential_evolution\nmax_iterations: 1\nseed: 1\n"
        f"fly: {mission}\n"
    )
    return f


def cpu_of_children() -> float:
    """CPU seconds (user + system) of the finished child processes and theirs (the workers)."""
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def run(problem: Path, workers: int, out: Path) -> tuple[float, dict]:
    args = ["optimize", str(problem), "--workers", str(workers), "--out", str(out), "--force", "--json"]
    t0 = time.perf_counter()
    c0 = cpu_of_children()
    res = subprocess.run(
        [sys.executable, "-m", "flapcli", *args], capture_output=True, text=True, env=ENV, cwd=ROOT
    )
    wall = time.perf_counter() - t0
    CPU.setdefault(workers, []).append(cpu_of_children() - c0)
    if res.returncode not in (0, 3):  # 3: feasible but not converged within one generation
        raise SystemExit(f"optimize failed ({res.returncode}): {res.stderr[-800:]}")
    return wall, json.loads(res.stdout)


def main() -> None:
    import argparse

    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=2, help="fresh runs of each, the best kept")
    rep = ap.parse_args().repeat
    walls: dict[int, list[float]] = {1: [], 2: []}
    answers: dict[int, dict] = {}
    ceilings = [machine_ceiling()]  # before, between and after: a shared machine's load moves
    with tempfile.TemporaryDirectory() as d:
        problem = problem_file(Path(d))
        for k in range(rep):
            for w in (1, 2):
                t, answers[w] = run(problem, w, Path(d) / f"w{w}_{k}")
                walls[w].append(t)
            ceilings.append(machine_ceiling())
    ceiling = sum(ceilings) / len(ceilings)
    best = {w: min(ts) for w, ts in walls.items()}
    n = answers[1]["evaluations"]
    print(f"flapcli optimize (flown constraint, {n} designs evaluated; best of {rep} fresh processes):")
    for w, t in best.items():
        runs = ", ".join(f"{x:.1f}" for x in walls[w])
        print(f"  --workers {w}: {t:.1f} s ({t / n:.2f} s per design; every run, alternating: {runs} s)")
        cpu = ", ".join(f"{x:.1f}" for x in CPU[w])
        print(f"    CPU time of the whole process tree (user + system), every run: {cpu} s")
    same = answers[1] == answers[2]
    a, b = answers[1], answers[2]
    differ = sorted(k for k in a.keys() | b.keys() if a.get(k) != b.get(k))
    print(
        f"  speed-up 1 -> 2 workers: {best[1] / best[2]:.2f}x (target >= 1.4x); machine ceiling "
        f"(2 processes of pure CPU work): {ceiling:.2f}x (the mean of "
        f"{', '.join(f'{c:.2f}' for c in ceilings)}, measured before, between and after the runs); "
        f"answers identical: {same}"
    )
    if not same:
        for k in differ:
            print(f"  differs: {k}: {str(answers[1].get(k))[:150]} | {str(answers[2].get(k))[:150]}")


if __name__ == "__main__":
    main()
