"""Regenerate every figure in docs/figures from flapcli's own commands.

    python docs/figures/make_figures.py [--only NAME ...] [--keep DIR]

Runs the commands the docs show (the paper mission, configs/fast_mission.yaml's legs flown in
0.8 s each, the derivatives and rank of Table 2, the shipped sweeps and optimisations, a one-
and a three-parameter sweep), each into a fresh folder, and copies the figures named in
:data:`FIGURES` here, scaled from the reports' 120 dpi to 80 dpi. ``--only trajectory
landscape`` regenerates just the figures named (and runs only the commands behind them).
Takes a few minutes (the paper mission and the Monte Carlo sweep fly).
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
CONFIGS = ROOT / "configs"
DPI_REPORT, DPI_DOCS = 120, 80

# the legs of configs/fast_mission.yaml (about 0.5 m each) flown in 0.8 s each: the controls
# at their limits
FAST_LEGS = """\
name: fast-0.8s
vehicle: {configs}/paper_vehicle.yaml
duration: 5 s
waypoints:
  - {{time: 0 s, position: [0 mm, 0 mm, 0 mm]}}
  - {{time: 0.8 s, position: [0 mm, 500 mm, 0 mm]}}
  - {{time: 1.6 s, position: [250 mm, 500 mm, 500 mm]}}
  - {{time: 2.4 s, position: [250 mm, 500 mm, 1000 mm]}}
  - {{time: 3.2 s, position: [250 mm, 0 mm, 1000 mm]}}
  - {{time: 4.0 s, position: [0 mm, 0 mm, 1000 mm]}}
controller: {{type: wingbeat, allocation: hover}}
simulation: {{model: truth, blade_elements: 12, steps_per_cycle: 48}}
"""
LINE_SWEEP = """\
name: sweep-alpha
vehicle: {configs}/paper_vehicle.yaml
design: grid
parameters:
  wing.alpha: {{start: 20 deg, stop: 70 deg, num: 26}}
metrics: [derivatives, power]
"""
THREE_SWEEP = """\
name: sweep-three
vehicle: {configs}/paper_vehicle.yaml
design: grid
parameters:
  wing.length: {{start: 12 mm, stop: 18 mm, num: 5}}
  wing.chord: {{start: 3 mm, stop: 5 mm, num: 5}}
  mass: {{start: 80 mg, stop: 100 mg, num: 5}}
metrics: [power]
"""

#: run name -> (command arguments, {figure in the run folder: name in docs/figures})
RUNS: dict[str, tuple[list[str], dict[str, str]]] = {
    "paper": (
        ["fly", str(CONFIGS / "paper_mission.yaml")],
        {f"{n}.png": f"{n}.png" for n in ("trajectory", "position", "attitude", "controls", "wing_forces")},
    ),
    "fast": (["fly", "{tmp}/fast.yaml"], {"controls.png": "controls_at_limits.png"}),
    "derivatives": (["derivatives"], {"B_A1.png": "B_A1.png"}),
    "rank": (["rank"], {"singular_values.png": "singular_values.png"}),
    "grid": (
        ["sweep", str(CONFIGS / "sweep_wing.yaml"), "--workers", "1"],
        {"heatmap_hover_power_W.png": "heatmap_hover_power_W.png"},
    ),
    "line": (
        ["sweep", "{tmp}/line.yaml", "--workers", "1"],
        {"metrics_vs_wing_alpha.png": "metrics_vs_wing_alpha.png"},
    ),
    "three": (["sweep", "{tmp}/three.yaml", "--workers", "1"], {"main_effects.png": "main_effects.png"}),
    "monte_carlo": (
        ["sweep", str(CONFIGS / "monte_carlo.yaml"), "--workers", "2"],
        {f"{n}.png": f"{n}.png" for n in ("histograms", "correlations", "scatter")},
    ),
    "sobol": (
        ["sweep", str(CONFIGS / "sobol_wing.yaml"), "--workers", "1"],
        {
            "scatter.png": "sobol_scatter.png",
            **{f"{n}.png": f"{n}.png" for n in ("sensitivity_bars", "sensitivity_total")},
        },
    ),
    "min_power": (
        ["optimize", str(CONFIGS / "min_power.yaml")],
        {"convergence.png": "convergence.png", "landscape.png": "landscape.png"},
    ),
    "pareto": (["optimize", str(CONFIGS / "pareto_power_pitch.yaml")], {"pareto.png": "pareto.png"}),
}
FIGURES = sorted(v for _, names in RUNS.values() for v in names.values())


def _scaled_copy(src: Path, dst: Path) -> None:
    from PIL import Image  # (matplotlib's own dependency)

    with Image.open(src) as im:
        w, h = im.size
        k = DPI_DOCS / DPI_REPORT
        im.resize((round(w * k), round(h * k)), Image.LANCZOS).save(dst, optimize=True)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", nargs="*", default=None, help="figure names (without .png)")
    ap.add_argument("--keep", type=Path, default=None, help="keep the report folders here")
    args = ap.parse_args(argv)
    want = None if args.only is None else {f"{n.removesuffix('.png')}.png" for n in args.only}
    unknown = (want or set()) - set(FIGURES)
    if unknown:
        print(f"unknown figures: {', '.join(sorted(unknown))}; known: {', '.join(FIGURES)}", file=sys.stderr)
        return 2
    flapcli = [sys.executable, "-m", "flapcli"]
    with tempfile.TemporaryDirectory(prefix="flapcli-figures-") as tmp_:
        tmp = Path(args.keep) if args.keep else Path(tmp_)
        tmp.mkdir(parents=True, exist_ok=True)
        for name, text in (("fast", FAST_LEGS), ("line", LINE_SWEEP), ("three", THREE_SWEEP)):
            (tmp / f"{name}.yaml").write_text(text.format(configs=CONFIGS))
        for run, (cmd, names) in RUNS.items():
            names = {k: v for k, v in names.items() if want is None or v in want}
            if not names:
                continue
            out = tmp / run
            argv_ = [*flapcli, *(c.format(tmp=tmp) for c in cmd), "--out", str(out), "--force"]
            print("$", " ".join(argv_[2:]), flush=True)
            subprocess.run(argv_, check=True, cwd=ROOT, stdout=subprocess.DEVNULL)
            for src, dst in names.items():
                _scaled_copy(out / src, HERE / dst)
                print(f"  docs/figures/{dst}", flush=True)
        if args.keep is None:
            shutil.rmtree(tmp, ignore_errors=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
