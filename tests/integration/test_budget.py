"""Work and memory are estimated before work starts: past --max-hours or --max-memory a run is
refused in one line (exit 2, nothing written) with the estimate and the option that runs it;
the shipped configs are never refused; degenerate controller weights are refused at load."""

import math
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
from typer.testing import CliRunner

from flapcli.cli import app
from flapcli.config import ConfigError, load_mission, load_optimize, load_sweep
from flapcli.study import budget

ROOT = Path(__file__).resolve().parents[2]
CONFIGS = ROOT / "configs"
PAPER = CONFIGS / "paper_vehicle.yaml"
runner = CliRunner()


def _estimate(path: Path):
    text = path.read_text()
    if "variables:" in text:
        return budget.estimate_optimize(load_optimize(path), 1)
    if "parameters:" in text:
        return budget.estimate_sweep(load_sweep(path), 2)
    if "duration:" in text:
        return budget.estimate_flight(load_mission(path))
    return None


@pytest.mark.parametrize("path", sorted(CONFIGS.glob("*.yaml")), ids=lambda p: p.name)
def test_no_shipped_config_is_past_the_default_budget(path):
    est = _estimate(path)
    if est is None:
        pytest.skip("a vehicle file")
    # with a margin of 4 below the default budget, so that a slower machine's recalibration
    # (the unit costs are rounded up from measurements) still leaves them well inside
    assert est.seconds * 4 < budget.DEFAULT_MAX_HOURS * 3600, est
    assert est.memory_bytes < budget.DEFAULT_MAX_MEMORY_GB * 1e9, est
    assert budget.over_budget(est, budget.DEFAULT_MAX_HOURS, budget.DEFAULT_MAX_MEMORY_GB) is None


def _write(folder: Path, name: str, body: str) -> Path:
    (folder / "v.yaml").write_text(PAPER.read_text())  # beside the file: no outside-folder note
    p = folder / name
    p.write_text(textwrap.dedent(body).replace("VEHICLE", "v.yaml"))
    return p


HOVER = """\
    vehicle: VEHICLE
    duration: {duration}
    waypoints:
      - {{time: 0 s, position: [0 mm, 0 mm, 0 mm]}}
    controller: {{type: wingbeat, allocation: hover}}
    simulation: {{model: truth, blade_elements: {elements}, steps_per_cycle: {steps}}}
"""


def _examples(folder: Path) -> dict[str, tuple[str, Path]]:
    """The unbounded runs of issue 22, as the files a user would write."""
    hover = _write(folder, "hover.yaml", HOVER.format(duration="2 s", elements=12, steps=48))
    long = _write(folder, "long.yaml", HOVER.format(duration="600 s", elements=12, steps=48))
    return {
        "grid of 10 million": (
            "sweep",
            _write(
                folder,
                "grid.yaml",
                """\
                vehicle: VEHICLE
                design: grid
                parameters:
                  wing.length: {start: 10 mm, stop: 20 mm, num: 1000}
                  wing.chord: {start: 3 mm, stop: 5 mm, num: 100}
                  mass: {start: 80 mg, stop: 100 mg, num: 100}
                metrics: [derivatives, rank, power]
                """,
            ),
        ),
        "sobol of 8 million": (
            "sweep",
            _write(
                folder,
                "sobol.yaml",
                """\
                vehicle: VEHICLE
                design: sobol
                samples: 2097152
                parameters:
                  wing.length: {low: 12 mm, high: 18 mm}
                  wing.chord: {low: 3 mm, high: 5 mm}
                metrics: [derivatives, rank, power]
                """,
            ),
        ),
        "sobol of 4096 flown": (
            "sweep",
            _write(
                folder,
                "sobol_fly.yaml",
                f"""\
                vehicle: VEHICLE
                design: sobol
                samples: 1024
                parameters:
                  wing.length: {{low: 12 mm, high: 18 mm}}
                  wing.chord: {{low: 3 mm, high: 5 mm}}
                metrics: [derivatives, {{fly: {hover.name}}}]
                """,
            ),
        ),
        "optimize flying 600 s": (
            "optimize",
            _write(
                folder,
                "opt_fly.yaml",
                f"""\
                vehicle: VEHICLE
                variables:
                  wing.length: {{low: 10 mm, high: 20 mm}}
                  wing.chord: {{low: 3 mm, high: 6 mm}}
                objective: {{minimize: fly_max_position_error_m}}
                fly: {long.name}
                """,
            ),
        ),
        "pareto 1000 x 1000": (
            "optimize",
            _write(
                folder,
                "pareto.yaml",
                """\
                vehicle: VEHICLE
                variables:
                  wing.length: {low: 10 mm, high: 20 mm}
                  wing.chord: {low: 3 mm, high: 6 mm}
                constraints:
                  - {metric: hover_frequency_hz, min: 110}
                pareto:
                  objectives: [{minimize: hover_power_W}, {maximize: attainable_My_Nm}]
                  points: 1000
                starts: 1000
                """,
            ),
        ),
        "4000 steps x 400 elements": (
            "fly",
            _write(folder, "fine.yaml", HOVER.format(duration="2 s", elements=400, steps=4000)),
        ),
    }


@pytest.mark.parametrize(
    "case",
    [
        "grid of 10 million",
        "sobol of 8 million",
        "sobol of 4096 flown",
        "optimize flying 600 s",
        "pareto 1000 x 1000",
        "4000 steps x 400 elements",
    ],
)
def test_unbounded_runs_are_refused_with_their_estimate(tmp_path, case):
    command, path = _examples(tmp_path)[case]
    out = tmp_path / "out"
    res = runner.invoke(app, [command, str(path), "--out", str(out)])
    assert res.exit_code == 2, res.output
    assert "Traceback" not in res.output and res.stdout == ""
    lines = res.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: {path}: about "), res.stderr
    assert "past the budget" in lines[0] and "--max-" in lines[0] and "to run it" in lines[0]
    assert not out.exists()  # refused before the folder is made
    # the option it names is enough to pass the estimate (not run here: that is the point)
    est = _estimate(path)
    hours = budget.DEFAULT_MAX_HOURS
    memory = budget.DEFAULT_MAX_MEMORY_GB
    words = lines[0].split()
    if "--max-hours" in words:
        hours = float(words[words.index("--max-hours") + 1])
    if "--max-memory" in words:
        memory = float(words[words.index("--max-memory") + 1])
    assert budget.over_budget(est, hours, memory) is None


def test_the_10_million_grid_is_refused_in_bounded_memory(tmp_path):
    """Counted, not generated: the refusal costs no more memory than starting flapcli."""
    _, path = _examples(tmp_path)["grid of 10 million"]
    # a parent whose only child is the flapcli command: RUSAGE_CHILDREN is that command's peak
    code = textwrap.dedent(
        f"""
        import resource, subprocess, sys
        cmd = [sys.executable, "-m", "flapcli", "sweep", {str(path)!r}, "--out", {str(tmp_path / "o")!r}]
        r = subprocess.run(cmd, capture_output=True, text=True)
        sys.stderr.write(r.stderr)
        print(r.returncode, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)
        """
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    status, rss_kb = res.stdout.split()[-2:]
    assert status == "2", res.stderr
    assert "past the budget" in res.stderr
    assert int(rss_kb) < 500_000, rss_kb  # the bound: 500 MB (Linux reports kB)


def test_a_budget_large_enough_lets_the_estimate_through(tmp_path):
    est = budget.Estimate(seconds=7200.0, memory_bytes=3e9, workers=2, what="of flights", detail="x")
    line = budget.over_budget(est, 1.0, 2.0)
    assert "about 2.0 h of flights on 2 workers" in line and "about 3.0 GB" in line
    assert "--max-hours 3" in line and "--max-memory 4" in line
    assert budget.over_budget(est, 3.0, 4.0) is None


def test_sweep_designs_counts_without_generating():
    spec = load_sweep(CONFIGS / "sobol_wing.yaml")
    assert budget.sweep_designs(spec) == 512 * (4 + 2)  # N (D + 2), as the file's comment says
    from flapcli.study.designs import generate_designs

    grid = load_sweep(CONFIGS / "sweep_wing.yaml")
    assert budget.sweep_designs(grid) == len(generate_designs(grid)) == 21 * 11


def test_flight_cost_grows_with_steps_elements_and_duration():
    m = load_mission(CONFIGS / "hover_short.yaml")
    from dataclasses import replace

    base, _ = budget.flight_cost(m.vehicle, 2.0, m.settings)
    finer, _ = budget.flight_cost(m.vehicle, 2.0, replace(m.settings, steps_per_cycle=96))
    longer, _ = budget.flight_cost(m.vehicle, 4.0, m.settings)
    open_loop, _ = budget.flight_cost(m.vehicle, 2.0, m.settings, controller="open_loop")
    assert base < finer < 2 * base and base < longer < 2 * base and open_loop < base
    assert math.isclose(finer - base, base - budget.FLIGHT_SETUP_S, rel_tol=1e-12)


@pytest.mark.parametrize(
    "weights, key",
    [
        ("{position: 1e30 m}", "controller.weights.position"),
        ("{position: 1e-30 m}", "controller.weights.position"),
        ("{tilt: 1e9 deg}", "controller.weights.tilt"),
        ("{My: 1e20 N m}", "controller.weights.My"),
        ("{nu: 1e30 Hz}", "controller.weights.nu"),
    ],
)
def test_degenerate_controller_weights_are_refused_at_load(tmp_path, weights, key):
    p = _write(
        tmp_path,
        "m.yaml",
        f"""\
        vehicle: VEHICLE
        duration: 1 s
        waypoints: [{{time: 0 s, position: [0 mm, 0 mm, 0 mm]}}]
        controller: {{type: wingbeat, weights: {weights}}}
        """,
    )
    with pytest.raises(ConfigError) as e:
        load_mission(p)
    assert key in str(e.value)
