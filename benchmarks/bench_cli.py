"""Benchmark: what a user waits for, whole commands in fresh processes.

Prints, for ``flapcli fly configs/paper_mission.yaml`` (default outputs): the whole process's
wall time and its split (start-up and exit, controller design, flight loop, writing, figures,
from the run's manifest), the same without figures, the loop's real-time factor and its ratio
to the kernel limit (the compiled truth-model right-hand side alone, 4 calls per RK4 step, 48
steps per wingbeat); the start-up of ``flapcli --help``, ``validate`` and ``derivatives``; and
a 600 s hover's wall time and peak RSS (memory stays bounded: the history streams to disk).

Run: ``python benchmarks/bench_cli.py [--long]`` (``--long`` adds the 600 s hover).
"""

from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from datetime import datetime
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PY = [sys.executable, "-m", "flapcli"]
ENV = {**os.environ, "NUMBA_NUM_THREADS": "1"}


def run(args: list[str], cwd: Path = ROOT) -> tuple[float, int, str]:
    """Wall time (s), peak RSS of the child (MB) and stdout of one command in a fresh process."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    t0 = time.perf_counter()
    out = subprocess.run([*PY, *args], cwd=cwd, capture_output=True, text=True, env=ENV)
    wall = time.perf_counter() - t0
    if out.returncode != 0:
        raise SystemExit(f"{' '.join(args)} failed ({out.returncode}): {out.stderr[-500:]}")
    rss = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    return wall, max(rss, before) // 1024, out.stdout


def kernel_limit() -> float:
    """Simulated seconds per wall second the RK4 kernel alone allows on the paper vehicle."""
    import numpy as np

    from flapcli.aero.quasi_steady import hover_frequency
    from flapcli.dynamics import initial_state, kernel_args, rk4_interval
    from flapcli.sim import warm_up
    from flapcli.vehicle import paper_vehicle

    warm_up()
    v = paper_vehicle()
    w0 = hover_frequency(v)
    k = kernel_args(v, "truth", 12)
    y = initial_state((0, 0, 0), (0.01, 0.02, 0.0), (1, 0, 0, 0), (0.1, 0.2, 0.3))
    wings = np.array([[1.0, w0, 0.0, 0.0, 0.0, -1.0]] * 2)
    n = 48 * 200
    best = float("inf")
    for _ in range(3):
        t0 = time.perf_counter()
        rk4_interval(
            0.0, y.copy(), 2 * np.pi / w0 / 48, n, wings, k, np.zeros(6), np.empty((n, 13)), np.zeros(19)
        )
        best = min(best, time.perf_counter() - t0)
    return (n / 48 * 2 * np.pi / w0) / best


def _fly_runs(tmp: Path, extra: list[str], n: int = 3):
    out = tmp / "fly"
    runs = []
    for _i in range(n):
        args = ["fly", "configs/paper_mission.yaml", "--json", "--out", str(out), "--force", *extra]
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        launched = time.time()
        wall, rss, _ = run(args)
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        manifest = json.loads((out / "manifest.json").read_text())
        timings = manifest["timings_s"]
        # from the launch to the manifest's start (interpreter, imports, options, the mission)
        started = datetime.fromisoformat(manifest["started"]).timestamp()
        timings["startup_s"] = started - launched - timings.get("manifest_setup", 0.0)
        # CPU of the whole tree (flapcli, its figure children and table writer: each waited for)
        timings["tree_cpu_s"] = after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime
        runs.append((wall, timings, rss))
    return min(runs, key=lambda r: r[0]), sorted(r[0] for r in runs)


def fly_paper(tmp: Path) -> None:
    (wall, t, rss), walls = _fly_runs(tmp, [])
    loop = t.get("flight_loop", float("nan"))
    inside = t.get("total", float("nan"))
    g = {
        k: t.get(k, 0.0)
        for k in ("controller_design", "figure_data", "writing", "figures", "figures_drawing")
    }
    print("flapcli fly configs/paper_mission.yaml (14 s of flight; best of 3 fresh processes):")
    print(f"  whole process: {wall:.2f} s wall -> {14.0 / wall:.1f}x real time end to end (target >= 7x)")
    print(f"                 (the 3 runs: {', '.join(f'{w:.2f}' for w in walls)} s)")
    print(f"  split: start-up and exit {wall - inside:.2f} s (imports, mission, numba's set-up)")
    print(f"         controller design {g['controller_design']:.2f} s, flight loop {loop:.2f} s")
    tables = g["writing"] - g["figure_data"]
    print(f"         tables and summary {tables:.2f} s, figure data {g['figure_data']:.2f} s")
    print(f"         waiting for the figures {g['figures']:.2f} s (each child drew for up to")
    print(f"         {g['figures_drawing']:.2f} s, in parallel with the tables); peak RSS {rss} MB")
    (wall_nf, t_nf, _), _ = _fly_runs(tmp, ["--format", "csv,none"])
    print(f"  without figures (--format csv,none): {wall_nf:.2f} s wall -> {14.0 / wall_nf:.1f}x real time")
    limit = kernel_limit()
    print(f"  flight loop: {14.0 / loop:.1f}x real time (target >= 20x); kernel limit {limit:.1f}x;")
    print(f"               the loop runs at {14.0 / loop / limit:.0%} of the kernel limit")


def startup(tmp: Path) -> None:
    print("start-up (whole command, fresh process, best of 3):")
    for name, args in (
        ("flapcli --help", ["--help"]),
        ("flapcli validate configs/paper_vehicle.yaml", ["validate", "configs/paper_vehicle.yaml"]),
        ("flapcli derivatives", ["derivatives", "--json", "--out", str(tmp / "d"), "--force"]),
    ):
        best = min(run(args)[0] for _ in range(3))
        print(f"  {name}: {best:.2f} s")


def long_hover(tmp: Path) -> None:
    m = tmp / "long_hover.yaml"
    m.write_text(
        f"vehicle: {ROOT / 'configs' / 'paper_vehicle.yaml'}\nduration: 600 s\n"
        "waypoints:\n  - {time: 0 s, position: [0, 0, 0]}\n"
    )
    wall, rss, _ = run(["fly", str(m), "--json", "--out", str(tmp / "long"), "--force"])
    size = sum(p.stat().st_size for p in (tmp / "long").iterdir()) / 1e6
    print(f"600 s hover: {wall:.1f} s wall ({600 / wall:.1f}x real time), peak RSS {rss} MB,", end=" ")
    print(f"outputs {size:.0f} MB")


def main() -> None:
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        startup(tmp)
        fly_paper(tmp)
        if "--long" in sys.argv:
            long_hover(tmp)


if __name__ == "__main__":
    main()
