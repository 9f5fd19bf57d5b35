"""A flown sweep row keeps only its flight's first and last recorded states
(flapcli.study.metrics.ROW_KEEP_EVERY): every column of the row is the same as with the whole
history kept, for a controller designed per design, a nominal one read through noisy sensors in
a wind, and an open-loop flight (whose summary reads no observer)."""

import pytest

import flapcli.study.metrics as metrics
from flapcli.config import load_sweep
from flapcli.study.designs import generate_designs
from flapcli.study.sweep import evaluate_columns, format_columns, nominal_controller

from ..conftest import CONFIGS, KICK_YAML

NUMERICS = "simulation: {model: truth, blade_elements: 6, steps_per_cycle: 24}\n"
CASES = {
    "per design": ("controller: {type: wingbeat}\n" + KICK_YAML, "each"),
    "nominal, sensors, wind": (
        "controller: {type: wingbeat}\n" + KICK_YAML + "environment: {wind: [0, 0, 0.2 m/s]}\n"
        "sensors: {position_noise: 0.1 mm, attitude_noise: 0.2 deg, seed: 1}\n",
        "nominal",
    ),
    "open loop": ("controller: {type: open_loop}\n", "each"),
}


@pytest.mark.parametrize("case", list(CASES))
def test_a_flown_row_is_the_same_as_with_the_whole_history_kept(tmp_path, monkeypatch, case):
    body, fly_design = CASES[case]
    (tmp_path / "veh.yaml").write_text((CONFIGS / "paper_vehicle.yaml").read_text())
    (tmp_path / "m.yaml").write_text(
        "vehicle: veh.yaml\nduration: 0.3 s\nwaypoints:\n  - {time: 0 s, position: [0, 0, 0]}\n"
        + body
        + NUMERICS
    )
    f = tmp_path / "s.yaml"
    f.write_text(
        f"vehicle: veh.yaml\ndesign: lhs\nsamples: 2\nseed: 4\nfly_design: {fly_design}\n"
        "parameters:\n  mass: {low: 86 mg, high: 94 mg}\n"
        + ("  fly.seed: {low: 0, high: 100}\n" if "sensors" in body else "")
        + "metrics: [{fly: m.yaml}]\n"
    )
    spec = load_sweep(f)
    designs = list(enumerate(generate_designs(spec)))
    ctl = nominal_controller(spec) if spec.nominal_design else None
    assert metrics.ROW_KEEP_EVERY > 10**6  # the rows keep their first and last states only
    kept = evaluate_columns(spec.base, designs, ("fly",), spec, ctl)
    monkeypatch.setattr(metrics, "ROW_KEEP_EVERY", 1)
    whole = evaluate_columns(spec.base, designs, ("fly",), spec, ctl)
    assert set(kept["status"]) == {"ok"}, kept["reason"]
    assert list(kept) == list(whole)
    cols = list(whole)
    assert format_columns(kept, cols, len(designs)) == format_columns(whole, cols, len(designs))
