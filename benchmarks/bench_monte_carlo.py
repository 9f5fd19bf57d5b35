"""Benchmark: ``flapcli sweep configs/monte_carlo.yaml`` (16 designs, each flown for 2 s on the
truth model with its own controller) with 1 and 2 local workers: whole commands in fresh
processes, with the machine's own parallel ceiling beside the speed-up (issue 11 asks >= 1.6x
on a 2-core machine; a machine whose two vCPUs share a core cannot give it).

Then the same sweep with ``fly_design: nominal`` (the controller designed once, for the base
vehicle, and flown by every design: issue 23 asks it to be at least 3x faster than the
per-design mode on one worker), measured in the same run, and its ratio to the per-design mode.

For each mode's best run it also prints the 1-minute load average at its start, the CPU time
of its process tree (the figure processes included) and where its seconds went (start-up and
exit, the evaluation, the report after it: ``timings_s`` of its manifest), and the nominal
mode's ratio to the issue's baseline of 10.7 s.

Run: ``python benchmarks/bench_monte_carlo.py`` (about two minutes); ``--nominal-only`` runs
the nominal mode on one worker alone, each run printed with its split.
"""

from __future__ import annotations

import json
import math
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


def nominal_file(folder: Path) -> Path:
    """configs/monte_carlo.yaml with ``fly_design: nominal`` (its files named absolutely)."""
    text = (ROOT / "configs" / "monte_carlo.yaml").read_text()
    text = text.replace("vehicle: paper_vehicle.yaml", f"vehicle: {ROOT / 'configs' / 'paper_vehicle.yaml'}")
    text = text.replace("{fly: hover_short.yaml}", f"{{fly: {ROOT / 'configs' / 'hover_short.yaml'}}}")
    f = folder / "monte_carlo_nominal.yaml"
    f.write_text(text + "fly_design: nominal\n")
    return f


#: The per-design mode's command on one worker when issue 23 was written (quiet, 2 cores)
ISSUE_BASELINE_S = 10.7


def _tree_cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def run(workers: int, out: Path, config: str = "configs/monte_carlo.yaml") -> tuple[float, dict]:
    """One fresh ``flapcli sweep``: its wall time and its ``--json`` summary, with ``load`` (the
    1-minute load average at its start), ``cpu_s`` (its process tree's CPU time) and
    ``timings`` (its manifest's stages) added."""
    args = [
        "sweep",
        config,
        "--workers",
        str(workers),
        "--out",
        str(out),
        "--force",
        "--json",
    ]
    load, cpu0 = os.getloadavg()[0], _tree_cpu()
    t0 = time.perf_counter()
    res = subprocess.run(
        [sys.executable, "-m", "flapcli", *args], capture_output=True, text=True, env=ENV, cwd=ROOT
    )
    wall = time.perf_counter() - t0
    if res.returncode != 0:
        raise SystemExit(f"sweep failed ({res.returncode}): {res.stderr[-800:]}")
    s = json.loads(res.stdout)
    assert s["status_counts"].get("ok", 0) == 16, s["status_counts"]
    s["load"], s["cpu_s"] = load, _tree_cpu() - cpu0
    s["timings"] = json.loads((out / "manifest.json").read_text())["timings_s"]
    return wall, s


def best(runs: list[tuple[float, dict]]) -> tuple[float, dict]:
    return min(runs, key=lambda r: r[0])


def main() -> None:
    import argparse

    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=2, help="fresh runs of each, the best kept")
    ap.add_argument(
        "--nominal-only",
        action="store_true",
        help="only the nominal mode on one worker (issue 23's item 1), each run and its split",
    )
    opts = ap.parse_args()
    rep = opts.repeat
    if opts.nominal_only:
        nominal_only(rep)
        return
    with tempfile.TemporaryDirectory() as d:
        nom_cfg = str(nominal_file(Path(d)))
        got: dict[tuple[str, int], list] = {}
        for k in range(rep):  # alternating, so that a change of the machine's load hits both modes
            for w in (1, 2):
                got.setdefault(("each", w), []).append(run(w, Path(d) / f"w{w}_{k}"))
                got.setdefault(("nominal", w), []).append(run(w, Path(d) / f"n{w}_{k}", nom_cfg))
    ceiling = machine_ceiling()
    walls = {w: best(got[("each", w)]) for w in (1, 2)}
    nominal = {w: best(got[("nominal", w)]) for w in (1, 2)}
    print(f"flapcli sweep configs/monte_carlo.yaml (16 designs flown; best of {rep} fresh processes):")
    for w, (t, s) in walls.items():
        print(
            f"  --workers {w}: {t:.1f} s ({16 / t:.2f} designs/s, {t / 16:.2f} s per design; "
            f"evaluation {s['elapsed_s']:.1f} s)"
        )
    print(
        f"  speed-up 1 -> 2 workers: {walls[1][0] / walls[2][0]:.2f}x (target >= 1.6x); machine ceiling "
        f"(2 processes of pure CPU work): {ceiling:.2f}x; cpu_count={os.cpu_count()}"
    )
    print("the same sweep with fly_design: nominal (one controller design for the 16 flights):")
    for w, (t, s) in nominal.items():
        print(
            f"  --workers {w}: {t:.1f} s ({16 / t:.2f} flights/s, {t / 16:.2f} s per flight; evaluation "
            f"{s['elapsed_s']:.1f} s of which the nominal design {s['nominal_design_s']:.1f} s)"
        )
    for mode, runs in (("per-design", walls), ("nominal", nominal)):
        for w, (t, s) in runs.items():
            tm = s["timings"]
            figs = tm.get("report", float("nan"))
            other = tm["total"] - tm["evaluation"] - figs
            print(
                f"  {mode}, --workers {w} (its best run, load {s['load']:.1f} at its start): CPU of the "
                f"process tree {s['cpu_s']:.1f} s; start-up and exit {t - tm['total']:.1f} s, "
                f"evaluation {tm['evaluation']:.1f} s, tables and figures after it {figs:.1f} s, "
                f"the rest {other:.1f} s"
            )
    e1, n1 = walls[1][1], nominal[1][1]
    flights = n1["elapsed_s"] - n1["nominal_design_s"]
    print(
        f"  nominal against per-design, one worker: {walls[1][0] / nominal[1][0]:.2f}x faster "
        f"(target >= 3x); two workers: {walls[2][0] / nominal[2][0]:.2f}x; nominal 1 -> 2 workers: "
        f"{nominal[1][0] / nominal[2][0]:.2f}x (machine ceiling {ceiling:.2f}x)"
    )
    print(
        f"  one worker, evaluation only: {e1['elapsed_s'] / n1['elapsed_s']:.2f}x; the rest of each command "
        f"(start-up, tables, figures): {walls[1][0] - e1['elapsed_s']:.1f} s per-design, "
        f"{nominal[1][0] - n1['elapsed_s']:.1f} s nominal; a nominal row {flights / 16:.3f} s, a per-design "
        f"row {(e1['elapsed_s'] - n1['nominal_design_s']) / 16:.3f} s"
    )
    print(
        f"  nominal, one worker, against the issue's baseline (the per-design command then, "
        f"{ISSUE_BASELINE_S} s quiet): {ISSUE_BASELINE_S / nominal[1][0]:.2f}x faster (target >= 3x)"
    )


def split(wall: float, s: dict) -> str:
    """Where a nominal run's seconds went: start-up and exit, the nominal design, the rows, the
    report after the last row (its manifest's ``timings_s``)."""
    tm = s["timings"]
    design = s["nominal_design_s"] or 0.0
    rows, report = tm["evaluation"] - design, tm.get("report", math.nan)
    return (
        f"start-up and exit {wall - tm['total']:.2f} s, nominal design {design:.2f} s, 16 rows "
        f"{rows:.2f} s ({rows / 16:.3f} s a row), report after the last row {report:.2f} s"
    )


def nominal_only(rep: int) -> None:
    """``--nominal-only``: the nominal sweep on one worker, ``rep`` fresh runs, each printed with
    its load and split, the best against the issue's baseline."""
    runs = []
    with tempfile.TemporaryDirectory() as d:
        cfg = str(nominal_file(Path(d)))
        for k in range(rep):
            wall, s = run(1, Path(d) / f"n1_{k}", cfg)
            runs.append((wall, s))
            print(f"  run {k + 1}: {wall:.2f} s (load {s['load']:.1f} at its start): {split(wall, s)}")
    t, s = best(runs)
    print(
        f"flapcli sweep configs/monte_carlo.yaml with fly_design: nominal, --workers 1, best of {rep}: "
        f"{t:.2f} s, {ISSUE_BASELINE_S / t:.2f}x faster than the issue's {ISSUE_BASELINE_S} s (target >= 3x, "
        f"<= {ISSUE_BASELINE_S / 3:.2f} s)"
    )


if __name__ == "__main__":
    main()
