"""The command line's sweep designs its nominal controller with the cyclic collector paused and
freezes what exists after it (execute_sweep's freeze_design): the same rows, the collector
running again afterwards, and a caller's own setting (a paused collector) left as it was."""

import gc

import pytest

from flapcli.config import load_sweep
from flapcli.study.designs import generate_designs
from flapcli.study.sweep import execute_sweep

from ..conftest import CONFIGS, KICK_YAML


@pytest.fixture
def spec(tmp_path):
    (tmp_path / "veh.yaml").write_text((CONFIGS / "paper_vehicle.yaml").read_text())
    (tmp_path / "m.yaml").write_text(
        "vehicle: veh.yaml\nduration: 0.2 s\nwaypoints:\n  - {time: 0 s, position: [0, 0, 0]}\n"
        "controller: {type: wingbeat}\n" + KICK_YAML + "simulation: {model: truth, blade_elements: 6, "
        "steps_per_cycle: 24}\n"
    )
    (tmp_path / "s.yaml").write_text(
        "vehicle: veh.yaml\ndesign: lhs\nsamples: 2\nseed: 4\nfly_design: nominal\n"
        "parameters:\n  mass: {low: 86 mg, high: 94 mg}\nmetrics: [{fly: m.yaml}]\n"
    )
    return load_sweep(tmp_path / "s.yaml")


def _rows(spec, **kw) -> list:
    rows: list = []
    assert execute_sweep(spec, list(enumerate(generate_designs(spec))), rows.extend, **kw)
    return sorted(rows, key=lambda r: r["design_index"])


def test_frozen_design_flies_the_same_rows_and_the_collector_runs_again(spec):
    plain = _rows(spec)
    assert gc.isenabled()
    frozen_before = gc.get_freeze_count()
    try:
        frozen = _rows(spec, freeze_design=True)
        assert gc.isenabled() and gc.get_freeze_count() > frozen_before
    finally:
        gc.unfreeze()  # this test process goes on
    assert frozen == plain and {r["status"] for r in plain} == {"ok"}


def test_a_paused_collector_is_left_paused_and_nothing_frozen(spec):
    gc.disable()
    try:
        before = gc.get_freeze_count()
        _rows(spec, freeze_design=True)
        assert not gc.isenabled() and gc.get_freeze_count() == before
    finally:
        gc.enable()
