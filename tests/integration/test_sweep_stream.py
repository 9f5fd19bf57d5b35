"""Streamed sweeps: designs made as they run, a bounded number of batches in flight, and a
large results file summarised in chunks, with the same rows and extremes as the ordinary path."""

import itertools
import json
import operator
import tracemalloc

import numpy as np
import pytest
from typer.testing import CliRunner

from flapcli.cli import app
from flapcli.config import load_sweep
from flapcli.report import sweep as sweep_report
from flapcli.study import budget
from flapcli.study import sweep as study_sweep
from flapcli.study.designs import design_sequence, generate_designs
from flapcli.study.executors import InProcess, LocalPool

from ..conftest import CONFIGS

runner = CliRunner()

GRID = (
    "design: grid\nparameters:\n"
    "  wing.length: {{start: 10 mm, stop: 20 mm, num: {a}}}\n"
    "  wing.chord: {{start: 3 mm, stop: 5 mm, num: {b}}}\n"
    "  mass: {{start: 80 mg, stop: 120 mg, num: {c}}}\n"
    "metrics: [derivatives, rank, power]\n"
)


def _write(tmp_path, body: str, name="s.yaml"):
    (tmp_path / "veh.yaml").write_text((CONFIGS / "paper_vehicle.yaml").read_text())
    f = tmp_path / name
    f.write_text("vehicle: veh.yaml\n" + body)
    return f


def test_the_designs_of_a_10_million_grid_are_lazy(tmp_path):
    spec = load_sweep(_write(tmp_path, GRID.format(a=250, b=200, c=200)))
    tracemalloc.start()
    designs = design_sequence(spec)
    first = list(itertools.islice(iter(designs), 3))
    last = designs[len(designs) - 1]
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    assert len(designs) == 10_000_000
    # the three axes (650 floats) and a few dicts; a list of the designs' dicts would be ~4 GB
    assert peak < 1_000_000, peak
    # index arithmetic in itertools.product's order: the last parameter varies fastest
    axes = [p.grid() for p in spec.parameters]
    assert first[1] == dict(zip(spec.paths, (axes[0][0], axes[1][0], axes[2][1]), strict=True))
    assert last == dict(zip(spec.paths, (axes[0][-1], axes[1][-1], axes[2][-1]), strict=True))
    k = 7_654_321
    i, j, m = np.unravel_index(k, [len(a) for a in axes])
    assert designs[k] == dict(zip(spec.paths, (axes[0][i], axes[1][j], axes[2][m]), strict=True))


@pytest.mark.parametrize("path", ["sweep_wing.yaml", "monte_carlo.yaml", "tolerance_study.yaml"])
def test_design_sequences_equal_their_lists(path):
    """Indexing, iterating and the list give the same designs, the same floats."""
    spec = load_sweep(CONFIGS / path)
    seq, listed = design_sequence(spec), generate_designs(spec)
    assert list(seq) == listed == [seq[i] for i in range(len(seq))]
    assert all(type(v) is float for d in listed for v in d.values())


@pytest.mark.parametrize("pool", [False, True])
def test_tasks_in_flight_are_capped(pool):
    """A lazy task iterable is drawn no further than max_in_flight ahead of the results."""
    drawn, handed, ahead = [0], [0], []

    def tasks():
        for x in range(40):
            drawn[0] += 1
            yield (x,)

    def on_result(r):
        handed[0] += 1
        ahead.append(drawn[0] - handed[0])
        results.append(r)

    results: list = []
    ex = LocalPool(2, spawn=False) if pool else InProcess()
    with ex:
        assert ex.run(operator.neg, tasks(), on_result, max_in_flight=3)
    assert sorted(results) == sorted(-x for x in range(40))
    assert max(ahead) <= 3 - 1  # after a result is handed back, at most cap - 1 others are out


def test_streamed_sweep_equals_the_ordinary_one(tmp_path, monkeypatch):
    """Small batches, two workers (rows land out of order), the merge sort of results.csv and
    the chunked summary, forced on a 60-design grid: the same results.csv byte for byte, the
    same summary and figures as the ordinary path; with a subsample smaller than the sweep the
    extremes are still over every design."""
    f = _write(tmp_path, GRID.format(a=3, b=4, c=5))
    plain = tmp_path / "plain"
    assert runner.invoke(app, ["sweep", str(f), "--out", str(plain), "--workers", "1"]).exit_code == 0

    monkeypatch.setattr(study_sweep, "auto_batch_size", lambda spec, n, w: 4)
    monkeypatch.setattr(study_sweep, "BATCHES_IN_FLIGHT_PER_WORKER", 1)
    monkeypatch.setattr(sweep_report, "SORT_IN_MEMORY_BYTES", 0)
    monkeypatch.setattr(sweep_report, "SORT_RUN_LINES", 7)
    monkeypatch.setattr(sweep_report, "LARGE_RESULTS_ROWS", 10)
    monkeypatch.setattr(sweep_report, "SUMMARY_CHUNK_ROWS", 9)
    streamed = tmp_path / "streamed"
    res = runner.invoke(app, ["sweep", str(f), "--out", str(streamed), "--workers", "2"])
    assert res.exit_code == 0, res.output
    assert (streamed / "results.csv").read_bytes() == (plain / "results.csv").read_bytes()
    a = json.loads((plain / "summary.json").read_text())
    b = json.loads((streamed / "summary.json").read_text())
    assert b["subsample"]["designs"] == 60  # every design: the subsample bound is 20,000
    for k in ("designs", "status_counts", "best_worst", "plotted_metrics", "constant_metrics"):
        assert a[k] == b[k], k
    assert sorted(p.name for p in plain.glob("*.png")) == sorted(p.name for p in streamed.glob("*.png"))

    monkeypatch.setattr(sweep_report, "SUBSAMPLE_ROWS", 13)
    sub = tmp_path / "sub"
    assert runner.invoke(app, ["sweep", str(f), "--out", str(sub), "--workers", "1"]).exit_code == 0
    c = json.loads((sub / "summary.json").read_text())
    assert c["subsample"]["designs"] == 13
    assert c["designs"] == 60 and c["best_worst"] == a["best_worst"]
    man = json.loads((sub / "manifest.json").read_text())
    assert any("subsample of 13" in n for n in man["notes"])


def test_a_10_million_closed_form_grid_needs_only_the_time_option(tmp_path):
    spec = load_sweep(_write(tmp_path, GRID.format(a=250, b=200, c=200)))
    est = budget.estimate_sweep(spec, 2)
    assert est.memory_bytes < budget.DEFAULT_MAX_MEMORY_GB * 1e9
    line = budget.over_budget(est, budget.DEFAULT_MAX_HOURS, budget.DEFAULT_MAX_MEMORY_GB)
    assert "--max-hours" in line and "--max-memory" not in line
    # a list of Sobol' designs is still held whole: its estimate grows with the designs
    small = budget.estimate_sweep(load_sweep(CONFIGS / "sobol_wing.yaml"), 2)
    assert small.memory_bytes > budget.BASE_BYTES
