"""A sweep's report written by forked processes (flapcli.report.sweep_figure_workers): the same
files, byte for byte, and the same summary as flapcli's own process writes; a failure in them
fails the sweep as it would in flapcli's process; a cancelled child is gone.

The children are started from fresh Python processes: the test process may run other threads
(xdist's), and no figure process is forked then."""

import json
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from flapcli.cli import app
from flapcli.report.sweep_figure_workers import FORK_OK, shares

from ..conftest import CONFIGS

pytestmark = pytest.mark.skipif(not FORK_OK, reason="figure processes are forked on Linux only")

runner = CliRunner()

# a sampled sweep of closed forms: three figures (histograms, correlations, scatter), cheap
BODY = (
    "design: lhs\nsamples: 24\nseed: 5\nparameters:\n"
    "  mass: {distribution: normal, mean: 90 mg, std: 4 mg}\n  wing.length: {low: 13 mm, high: 17 mm}\n"
    "metrics: [derivatives, power]\n"
)

# runs flapcli's command line in a fresh process, recording whether the figure processes wrote
# the report; an optional patch makes writing one figure fail as a full disk would
RUN = """
import json, sys
import flapcli.report.io as io
import flapcli.report.sweep_figure_workers as w
record, fail = sys.argv[1], sys.argv[2]
sys.argv = ["flapcli", *sys.argv[3:]]
seen = []
report = w.SweepFigureWorkers.report
def spy(self, *a):
    seen.append(self.alive)
    return report(self, *a)
w.SweepFigureWorkers.report = spy
if fail:
    save = io.atomic_savefig
    def refuse(path, *a, **k):
        if path.stem == fail:
            raise io.OutputError(f"{path}: no space left on device")
        return save(path, *a, **k)
    io.atomic_savefig = refuse  # inherited by the forked figure processes
from flapcli.cli import app
from flapcli.cli_support import run_app
code = run_app(app)
open(record, "w").write(json.dumps(seen))
sys.exit(code)
"""


# a sobol sweep: its scatter grid and the Sobol' report (sensitivity.csv and its figures)
SOBOL = (
    "design: sobol\nsamples: 16\nseed: 3\nparameters:\n"
    "  wing.length: {low: 13 mm, high: 17 mm}\n  mass: {low: 86 mg, high: 94 mg}\n"
    "metrics: [derivatives]\n"
)


def _file(tmp_path: Path, body: str = BODY) -> Path:
    (tmp_path / "veh.yaml").write_text((CONFIGS / "paper_vehicle.yaml").read_text())
    f = tmp_path / "s.yaml"
    f.write_text("vehicle: veh.yaml\n" + body)
    return f


@pytest.fixture(scope="module")
def here(tmp_path_factory):
    """``here(body)``: the sweep file of ``body`` and its run by flapcli in this process (the
    figures drawn here), made once per body for the module's tests, which only read it."""
    made: dict = {}

    def run(body: str) -> tuple[Path, Path]:
        if body not in made:
            tmp = tmp_path_factory.mktemp("here")
            f = _file(tmp, body)
            res = runner.invoke(app, ["sweep", str(f), "--out", str(tmp / "here"), "--workers", "1"])
            assert res.exit_code == 0, res.output
            made[body] = (f, tmp / "here")
        return made[body]

    return run


def _fresh(tmp_path: Path, processes: str, out: Path, fail: str = "", f: Path | None = None):
    import os

    record = tmp_path / f"seen-{processes}-{fail}.json"
    env = {**os.environ, "FLAPCLI_FIGURE_PROCESSES": processes}
    f = f or _file(tmp_path)  # the figure tests pass the very file of flapcli's own run
    args = ["sweep", str(f), "--out", str(out), "--workers", "1", "--force"]
    res = subprocess.run(
        [sys.executable, "-c", RUN, str(record), fail, *args], capture_output=True, text=True, env=env
    )
    return res, json.loads(record.read_text()) if record.exists() else None


def test_shares_cover_every_figure_once_and_balance_the_panels():
    weights = [2, 6, 2, 6]  # a flight sweep's tracking, histograms, correlations, scatter
    parts = shares(weights, 2)
    assert sorted(i for p in parts for i in p) == [0, 1, 2, 3]
    assert sorted(sum(weights[i] for i in p) for p in parts) == [8, 8]
    assert shares(weights, 8) == [[1], [3], [0], [2]]  # no more processes than figures
    assert shares([3], 1) == [[0]] and shares([], 2) == []


@pytest.mark.parametrize(
    "processes, body, files",
    [
        ("1", BODY, ["correlations.png", "histograms.png", "scatter.png", "statistics.csv"]),
        ("2", BODY, ["correlations.png", "histograms.png", "scatter.png", "statistics.csv"]),
        ("2", SOBOL, ["scatter.png", "sensitivity.csv", "sensitivity_bars.png", "sensitivity_total.png"]),
    ],
)
def test_figure_processes_write_the_same_files_as_flapcli_itself(tmp_path, here, processes, body, files):
    f, mine = here(body)  # written here
    theirs = tmp_path / "children"
    done, seen = _fresh(tmp_path, processes, theirs, f=f)
    assert done.returncode == 0, done.stderr
    assert seen == [True]  # the figure processes wrote the report
    pngs = sorted(p.name for p in mine.glob("*.png"))
    assert set(pngs) == {f for f in files if f.endswith(".png")}
    assert sorted(p.name for p in theirs.glob("*.png")) == pngs
    for name in [*files, "results.csv"]:
        assert (theirs / name).read_bytes() == (mine / name).read_bytes(), name
    summaries = [json.loads((d / "summary.json").read_text()) for d in (mine, theirs)]
    for s in summaries:  # this run's own
        del s["elapsed_s"], s["designs_per_second"], s["results"]
    assert summaries[0] == summaries[1]
    man = json.loads((theirs / "manifest.json").read_text())
    assert man["status"] == "complete" and set(pngs) <= set(man["files"])
    assert man["timings_s"]["report"] > 0


@pytest.mark.parametrize("processes", ["0", "2"])
def test_a_figure_the_disk_refuses_fails_the_sweep_wherever_it_is_drawn(tmp_path, processes):
    out = tmp_path / "o"
    res, seen = _fresh(tmp_path, processes, out, fail="scatter")
    assert seen == [processes != "0"]  # written (and refused) by the figure processes, or here
    assert res.returncode == 2, (res.returncode, res.stderr)  # an output error: exit status 2
    lines = [ln for ln in res.stderr.strip().splitlines() if "outside this file's folder" not in ln]
    assert len(lines) == 1 and "scatter.png: no space left on device" in lines[0], res.stderr
    assert "Traceback" not in res.stderr
    man = json.loads((out / "manifest.json").read_text())
    assert man["status"] == "failed" and "no space left" in man["reason"]
    assert not (out / "scatter.png").exists()


def test_a_cancelled_figure_process_is_gone_and_the_caller_draws():
    code = """
import os
from flapcli.report.sweep_figure_workers import SweepFigureWorkers
w = SweepFigureWorkers(2)
assert w.alive, "no figure process was forked"
pid = w.pid
w.cancel()
try:
    os.kill(pid, 0)
    print("still there")
except ProcessLookupError:
    print("gone")
assert not w.alive and w.report(None, "x", "x", {}, ("png",)) is None  # the caller writes it
none = SweepFigureWorkers(0)
print("none" if not none.alive else "forked")
"""
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    assert res.stdout.split() == ["gone", "none"]


def test_panels_made_ahead_draw_the_same_files(tmp_path, here):
    """The panels a figure process makes while the sweep runs (prepare_sweep_figures) are all
    taken by the figures, which come out the same bytes as figures that make their own."""
    import flapcli.report.sweep as sweep_report
    from flapcli.config import load_sweep
    from flapcli.report.sweep import ResultsCSV, prepare_sweep_figures, save_sweep_figures, sweep_figure_plan
    from flapcli.study.sweep import SweepResult

    f, out = here(BODY)
    spec = load_sweep(f)
    res = SweepResult(spec, ResultsCSV.read(out / "results.csv"), 1.0)
    drawn = {}
    for ahead in (False, True):
        folder = tmp_path / f"ahead-{ahead}"
        folder.mkdir()
        if ahead:
            prepare_sweep_figures(spec)
            assert (
                sum(len(v) for v in sweep_report._PREPARED.values()) == 3
            )  # histograms, correlations, scatter
        save_sweep_figures(folder, sweep_figure_plan(res.table, spec, res.statistics))
        drawn[ahead] = {p.name: p.read_bytes() for p in folder.glob("*.png")}
    assert not any(sweep_report._PREPARED.values())  # every panel made ahead was taken
    assert sorted(drawn[True]) == ["correlations.png", "histograms.png", "scatter.png"]
    assert drawn[True] == drawn[False]
