"""Benchmark: ``flapcli sweep configs/tolerance_study.yaml`` (64 paper-mission flights with one
nominal controller, ``fly_design: nominal``) on 1 and 2 local workers, whole commands in fresh
processes: flights/s and seconds per flight from each run's summary (the nominal design
included), and the speed-up beside the machine's parallel ceiling measured in the same run
(before, between and after the two runs: the load of a shared machine moves within minutes).

Run: ``python benchmarks/bench_tolerance_study.py`` (a few minutes; ``--samples N`` for fewer).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from bench_sweep import machine_ceiling

ROOT = Path(__file__).resolve().parents[1]
ENV = {**os.environ, "NUMBA_NUM_THREADS": "1"}


def config(folder: Path, samples: int) -> Path:
    """configs/tolerance_study.yaml with its files named absolutely (and ``samples`` designs)."""
    text = (ROOT / "configs" / "tolerance_study.yaml").read_text()
    for name in ("paper_vehicle.yaml", "paper_mission_draught.yaml"):
        text = text.replace(f" {name}", f" {ROOT / 'configs' / name}")
    text = text.replace("samples: 64", f"samples: {samples}")
    f = folder / "tolerance_study.yaml"
    f.write_text(text)
    return f


def run(cfg: Path, workers: int, out: Path) -> tuple[float, dict]:
    args = ["sweep", str(cfg), "--workers", str(workers), "--out", str(out), "--force", "--json"]
    t0 = time.perf_counter()
    res = subprocess.run([sys.executable, "-m", "flapcli", *args], capture_output=True, text=True, env=ENV)
    wall = time.perf_counter() - t0
    if res.returncode != 0:
        raise SystemExit(f"sweep failed ({res.returncode}): {res.stderr[-800:]}")
    return wall, json.loads(res.stdout)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--samples", type=int, default=64)
    ap.add_argument("--keep", type=Path, help="keep the two runs' folders here (w1, w2)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        d = args.keep or Path(tmp)
        d.mkdir(parents=True, exist_ok=True)
        cfg = config(Path(d), args.samples)
        # the ceiling before, between and after the runs: a shared machine's load moves in minutes
        ceilings = [machine_ceiling()]
        runs = {}
        for w in (1, 2):
            runs[w] = run(cfg, w, Path(d) / f"w{w}")
            ceilings.append(machine_ceiling())
        same = (Path(d) / "w1" / "results.csv").read_bytes() == (Path(d) / "w2" / "results.csv").read_bytes()
    ceiling = sum(ceilings) / len(ceilings)
    n = args.samples
    print(f"flapcli sweep configs/tolerance_study.yaml ({n} paper-mission flights, fly_design: nominal):")
    for w, (wall, s) in runs.items():
        print(
            f"  --workers {w}: {wall:.1f} s for the command; evaluation {s['elapsed_s']:.1f} s "
            f"(nominal design {s['nominal_design_s']:.1f} s): {s['flights_per_second']:.3f} flights/s, "
            f"{s['seconds_per_flight']:.2f} s per flight"
        )
    r = runs[2][1]["flights_per_second"] / runs[1][1]["flights_per_second"]
    print(
        f"  speed-up 1 -> 2 workers: {r:.2f}x; machine ceiling (2 processes of pure CPU work): "
        f"{ceiling:.2f}x (the mean of {', '.join(f'{c:.2f}' for c in ceilings)}: before, between and "
        "after the runs); "
        f"{r / ceiling:.0%} of the ceiling"
    )
    fr = runs[1][1]["fly_status_fractions"]
    print(f"  fractions: {', '.join(f'{k} {v:.3g}' for k, v in fr.items() if v is not None)}")
    print(f"  results.csv identical on 1 and 2 workers: {same}")


if __name__ == "__main__":
    main()
