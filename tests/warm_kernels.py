"""Compile every numba kernel the suite uses into flapcli's kernel cache, once, in one process.

Run by tests/conftest.py before the tests of an xdist session when the cache is cold (a clean
clone): otherwise each worker, and every ``flapcli`` child a test starts before the cache is
written, compiles the same kernels again (about 30 s of CPU each time). What it runs covers
every kernel and every signature the suite compiles: the flight kernels of every aero model
(:func:`flapcli.sim.warm_up`), a closed-loop truth flight along waypoints in wind, turbulence
and sensor noise (the control law, the reference and the wind kernels), a sweep with power
and flown metrics (the power kernels) and a flight on the averaged model with its figures
(its power after the fact, the reference curves of the figures).

Usage: ``python tests/warm_kernels.py STAMP TEXT``; writes ``TEXT`` to ``STAMP`` when every
command succeeded.
"""

import sys
import tempfile
from pathlib import Path

CONFIGS = Path(__file__).resolve().parents[1] / "configs"

MISSION = """vehicle: v.yaml
duration: 0.3 s
waypoints: [{time: 0 s, position: [0, 0, 0]}, {time: 0.2 s, position: [0.1 mm, 0, 0]}]
controller: {type: wingbeat, allocation: hover}
simulation: {model: truth, blade_elements: 6, steps_per_cycle: 24}
environment:
  wind: [0 m/s, 0 m/s, 0.1 m/s]
  turbulence: {intensity: 0.05 m/s, length_scale: 0.1 m, seed: 4}
sensors: {position_noise: 0.1 mm, attitude_noise: 0.2 deg, seed: 1}
"""
AVERAGED = """vehicle: v.yaml
duration: 0.3 s
waypoints: [{time: 0 s, position: [0, 0, 0]}, {time: 0.2 s, position: [0.1 mm, 0, 0]}]
simulation: {model: averaged}
"""
SWEEP = """vehicle: v.yaml
parameters: {mass: {values: [85 mg, 90 mg]}}
metrics: [derivatives, power, {fly: m.yaml}]
"""


def main(stamp: Path, text: str) -> int:
    from typer.testing import CliRunner

    from flapcli.cli import app
    from flapcli.sim import warm_up

    warm_up()
    runner = CliRunner()
    with tempfile.TemporaryDirectory() as tmp_name:
        tmp = Path(tmp_name)
        (tmp / "v.yaml").write_text((CONFIGS / "paper_vehicle.yaml").read_text())
        (tmp / "m.yaml").write_text(MISSION)
        (tmp / "a.yaml").write_text(AVERAGED)
        (tmp / "s.yaml").write_text(SWEEP)
        for i, args in enumerate(
            (
                ["fly", str(tmp / "m.yaml"), "--format", "none"],
                ["sweep", str(tmp / "s.yaml"), "--workers", "1"],
                ["fly", str(tmp / "a.yaml")],
            )
        ):
            out = str(tmp / f"out{i}")
            res = runner.invoke(app, [*args, "--out", out], env={"FLAPCLI_FIGURE_PROCESSES": "0"})
            if res.exit_code != 0:
                sys.stderr.write(f"warm_kernels: {' '.join(args[:1])} exited {res.exit_code}\n{res.output}\n")
                return 1
    stamp.write_text(text)
    return 0


if __name__ == "__main__":
    sys.exit(main(Path(sys.argv[1]), sys.argv[2]))
