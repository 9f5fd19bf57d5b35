"""The command line's sweep designs its nominal controller with the cyclic collector paused and
freezes what exists after it until the sweep ends (execute_sweep's freeze_design): the same
rows, the collector running while they come and nothing left frozen after; a caller's own
setting (a paused collector, objects it froze) left as it was."""

import gc

import pytest

from flapcli.config import load_sweep
from flapcli.study.designs import generate_designs
from flapcli.study.sweep import execute_sweep

from ..conftest import write_nominal_fly_sweep


@pytest.fixture
def spec(tmp_path):
    return load_sweep(write_nominal_fly_sweep(tmp_path, "0.2 s"))


def _rows(spec, seen: list | None = None, **kw) -> list:
    rows: list = []

    def on_rows(batch):
        if seen is not None:  # the collector's state while the rows come
            seen.append((gc.isenabled(), gc.get_freeze_count()))
        rows.extend(batch)

    assert execute_sweep(spec, list(enumerate(generate_designs(spec))), on_rows, **kw)
    return sorted(rows, key=lambda r: r["design_index"])


def test_frozen_design_flies_the_same_rows_and_the_collector_runs_again(spec):
    plain = _rows(spec)
    assert gc.isenabled() and gc.get_freeze_count() == 0
    seen: list = []
    frozen = _rows(spec, seen, freeze_design=True)
    assert frozen == plain and {r["status"] for r in plain} == {"ok"}
    assert len(seen) == 2 and all(on and n > 1000 for on, n in seen)  # running, the design frozen
    assert gc.isenabled() and gc.get_freeze_count() == 0  # unfrozen when the sweep ended


@pytest.mark.parametrize("state", ["paused", "frozen"])
def test_a_callers_collector_is_left_as_it_was(spec, state):
    """Paused by the caller: left paused; something frozen already: nothing frozen more, nor
    unfrozen at the end."""
    gc.disable() if state == "paused" else gc.freeze()
    try:
        before = gc.get_freeze_count()
        seen: list = []
        _rows(spec, seen, freeze_design=True)
        # (frozen objects whose last reference goes are freed: the count only falls)
        assert all(n <= before for _, n in seen) and gc.get_freeze_count() <= before
        assert (gc.get_freeze_count() > 0) == (state == "frozen")  # not unfrozen at the end
        assert gc.isenabled() == (state != "paused")
    finally:
        gc.enable()
        gc.unfreeze()
