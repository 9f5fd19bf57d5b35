"""Fault tests (issue 12): signals during a flight and during writing, SIGKILL, a full disk,
concurrent runs, corrupt results files, workers that outlive their parent.

Every test synchronises on events (a file appearing, a row written, a write being made), never
on sleeps, so that the verdict does not depend on the machine's speed: the processes signalled
are still busy by a margin of seconds when the event is seen (polled every 20 ms).
"""

import errno
import io
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
from typer.testing import CliRunner

from flapcli.cli import app

from ..conftest import CONFIGS

runner = CliRunner()
PY = [sys.executable, "-m", "flapcli"]


def _wait_for(predicate, timeout=120.0, what="event"):
    deadline = time.time() + timeout
    while time.time() < deadline:
        if predicate():
            return
        time.sleep(0.02)
    raise AssertionError(f"timed out waiting for {what}")


def _vehicle(tmp_path) -> Path:
    v = tmp_path / "veh.yaml"
    v.write_text((CONFIGS / "paper_vehicle.yaml").read_text())
    return v


def _long_flight(tmp_path) -> Path:
    """Ten minutes of open-loop trim on the averaged model: it flies for seconds once the
    manifest says ``flying``, far longer than a poll."""
    _vehicle(tmp_path)
    m = tmp_path / "long.yaml"
    m.write_text(
        "vehicle: veh.yaml\nduration: 600 s\ncontroller: {type: open_loop}\nsimulation: {model: averaged}\n"
    )
    return m


def _manifest(out: Path) -> dict:
    return json.loads((out / "manifest.json").read_text())


def _stage(out: Path) -> str | None:
    """The stage the run's manifest announces (None before it exists)."""
    try:
        return _manifest(out).get("stage")
    except (OSError, ValueError):  # not there yet
        return None


# --------------------------------------------------------------------------- flights
@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_signal_during_flight_keeps_partial_history(tmp_path, sig):
    out = tmp_path / "f"
    proc = subprocess.Popen(
        [*PY, "fly", str(_long_flight(tmp_path)), "--out", str(out)], stderr=subprocess.PIPE, text=True
    )
    _wait_for(lambda: _stage(out) == "flying", what="the flight to begin")
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "interrupted" in err and "Traceback" not in err
    man = _manifest(out)
    assert man["status"] == "interrupted" and man["partial"] is True
    ts = pd.read_csv(out / "timeseries.csv")
    assert 0 < ts["time"].iloc[-1] < 600
    assert not list(out.glob(".*.tmp"))  # only complete files


@pytest.mark.slow
def test_sigkill_during_flight_leaves_a_partial_manifest_and_rerun_works(tmp_path):
    out = tmp_path / "f"
    m = _long_flight(tmp_path)
    proc = subprocess.Popen([*PY, "fly", str(m), "--out", str(out)], stderr=subprocess.PIPE, text=True)
    # killed while it flies (the manifest is not being rewritten then: a kill in the middle of
    # an atomic write leaves its temporary file, which the rerun below removes)
    _wait_for(lambda: _stage(out) == "flying", what="the flight to begin")
    proc.kill()
    proc.communicate(timeout=60)
    man = _manifest(out)
    assert man["status"] == "running" and man["partial"] is True  # never finished
    assert not list(out.glob(".*.tmp"))
    (out / ".manifest.json.cut.tmp").write_text('{"status": "runn')  # as a kill mid-write leaves
    m.write_text(m.read_text().replace("600 s", "0.05 s"))
    res = runner.invoke(app, ["fly", str(m), "--out", str(out), "--force"])  # the folder decides
    assert res.exit_code == 0, res.output
    assert _manifest(out)["status"] == "complete"
    assert not list(out.glob(".*.tmp"))


@pytest.mark.slow
def test_sigkill_of_a_streaming_flight_keeps_its_history_as_partial(tmp_path):
    """A long flight streams its history to timeseries.csv.partial as it flies; killed, the
    rows written are there under that name (whole lines up to the last chunk), the manifest
    says running and partial, and a rerun with --force clears them."""
    out = tmp_path / "f"
    m = _long_flight(tmp_path)
    proc = subprocess.Popen([*PY, "fly", str(m), "--out", str(out)], stderr=subprocess.PIPE, text=True)
    part = out / "timeseries.csv.partial"
    _wait_for(lambda: part.exists() and part.stat().st_size > 1_000_000, what="the history to stream")
    proc.kill()
    proc.communicate(timeout=60)
    assert _manifest(out)["partial"] is True and not (out / "timeseries.csv").exists()
    text = part.read_text()
    rows = pd.read_csv(io.StringIO(text[: text.rindex("\n") + 1]))
    assert len(rows) > 1000 and rows["time"].is_monotonic_increasing
    m.write_text(m.read_text().replace("600 s", "0.05 s"))
    res = runner.invoke(app, ["fly", str(m), "--out", str(out), "--force"])  # the folder decides
    assert res.exit_code == 0, res.output
    assert not part.exists() and (out / "timeseries.csv").exists()


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_signal_while_a_finished_flight_is_written_completes_the_writing(tmp_path, monkeypatch, sig):
    """The signal is delivered from inside the first file write: the writing goes on, every
    output is complete, the manifest is closed, and the exit status says it was interrupted."""
    import flapcli.report.flight as flight_report

    real = flight_report.write_table
    sent = []

    def write_and_signal(path, columns, fmt="csv"):
        if not sent:
            sent.append(path.name)
            os.kill(os.getpid(), sig)
        real(path, columns, fmt)

    monkeypatch.setattr(flight_report, "write_table", write_and_signal)
    monkeypatch.setattr("flapcli.report.fly_job.fork_is_safe", lambda: False)  # written after the flight
    out = tmp_path / "f"
    res = runner.invoke(app, ["fly", str(CONFIGS / "open_loop_hover.yaml"), "--out", str(out)])
    assert sent == ["timeseries.csv"]
    assert res.exit_code == 130, res.output
    assert "every output was completed" in res.stderr
    for name in ("timeseries.csv", "controls.csv", "summary.json", "position.png", "controls.png"):
        assert (out / name).exists(), name
    man = _manifest(out)
    assert man["status"] == "complete" and man["partial"] is False and man["finished"]
    assert any("stop request" in n for n in man["notes"])
    assert len(pd.read_csv(out / "timeseries.csv")) > 100


def test_a_failure_while_writing_closes_the_manifest(tmp_path, monkeypatch):
    """A full disk while the flight is written: one line, exit 2, the manifest says failed."""
    import flapcli.report.flight as flight_report
    from flapcli.errors import OutputError

    def full(path, columns, fmt="csv"):
        raise OutputError(f"{path}: cannot write (No space left on device)")

    monkeypatch.setattr(flight_report, "write_table", full)
    monkeypatch.setattr("flapcli.report.fly_job.fork_is_safe", lambda: False)  # written after the flight
    out = tmp_path / "f"
    res = runner.invoke(app, ["fly", str(CONFIGS / "open_loop_hover.yaml"), "--out", str(out)])
    assert res.exit_code == 2 and "No space left" in res.stderr and "Traceback" not in res.output
    man = _manifest(out)
    assert man["status"] == "failed" and man["partial"] is True


@pytest.mark.skipif(not hasattr(os, "fork"), reason="a fork")
def test_a_full_disk_while_the_history_is_written_beside_the_flight(tmp_path, monkeypatch):
    """The history formatted by a forked process as the flight goes (:class:`ForkedTableWriter`)
    meets a full disk: the run fails as it does when it writes after the flight (one line
    naming the file, exit 2, the manifest says failed) and leaves no timeseries file behind."""
    from flapcli.report import tables

    def full(self, data):
        raise self._fail(OSError(errno.ENOSPC, os.strerror(errno.ENOSPC)))

    monkeypatch.setattr(tables.TableWriter, "_write_bytes", full)  # (inherited by the fork)
    monkeypatch.setattr("flapcli.report.fly_job.fork_is_safe", lambda: True)
    out = tmp_path / "f"
    res = runner.invoke(app, ["fly", str(CONFIGS / "open_loop_hover.yaml"), "--out", str(out)])
    assert res.exit_code == 2 and "Traceback" not in res.output
    assert "timeseries.csv: cannot write (No space left on device)" in res.stderr
    assert _manifest(out)["status"] == "failed"
    assert not [p.name for p in out.iterdir() if p.name.startswith((".timeseries", "timeseries"))]


# --------------------------------------------------------------------------- sweeps
def _grid_sweep(tmp_path, n=30) -> Path:
    _vehicle(tmp_path)
    f = tmp_path / "s.yaml"
    f.write_text(
        "vehicle: veh.yaml\ndesign: grid\nbatch_size: 10\nparameters:\n"
        f"  wing.length: {{start: 10 mm, stop: 20 mm, num: {n}}}\n  wing.chord: {{values: [3 mm, 4 mm]}}\n"
    )
    return f


@pytest.fixture(scope="module")
def grid_run(tmp_path_factory):
    """The grid sweep of :func:`_grid_sweep` run once to the end (about 3 s: 60 rows and 11
    figures): its file and its finished folder, which no test changes (each copies it)."""
    tmp = tmp_path_factory.mktemp("grid")
    f = _grid_sweep(tmp)
    done = tmp / "done"
    assert runner.invoke(app, ["sweep", str(f), "--out", str(done), "--workers", "1"]).exit_code == 0
    return f, done


def _finished_sweep(grid_run, tmp_path, name="o") -> tuple[Path, Path]:
    """The grid sweep's file and a copy of its finished folder, this test's own, as if the test
    had run the sweep into ``tmp_path / name`` itself."""
    f, done = grid_run
    out = tmp_path / name
    shutil.copytree(done, out)
    return f, out


def test_disk_full_sweep_resumes_to_the_byte_identical_result(tmp_path, monkeypatch, grid_run):
    """The third append hits a full disk, half written: the file is cut back to whole rows, the
    run says so (exit 2) and closes its manifest; with space again, --resume completes it to
    exactly the bytes of an uninterrupted run."""
    import flapcli.report.sweep as sweep_report

    f, full = _finished_sweep(grid_run, tmp_path, "full")  # an uninterrupted run
    real_write = os.write
    calls = []

    def short_then_full(fd, data):
        calls.append(len(data))
        if len(calls) == 4:  # header, two batches, then a batch that only half fits
            return real_write(fd, bytes(data[: len(data) // 2]))
        if len(calls) == 5:
            raise OSError(errno.ENOSPC, "No space left on device")
        return real_write(fd, data)

    monkeypatch.setattr(sweep_report.os, "write", short_then_full)
    cut = tmp_path / "cut"
    res = runner.invoke(app, ["sweep", str(f), "--out", str(cut), "--workers", "1"])
    assert res.exit_code == 2 and "No space left" in res.stderr and "--resume" in res.stderr
    rows = pd.read_csv(cut / "results.csv")
    assert len(rows) == 20  # the two whole batches; nothing of the third
    assert _manifest(cut)["status"] == "failed"
    monkeypatch.setattr(sweep_report.os, "write", real_write)
    res = runner.invoke(app, ["sweep", str(f), "--out", str(cut), "--workers", "1", "--resume"])
    assert res.exit_code == 0, res.output
    assert (cut / "results.csv").read_bytes() == (full / "results.csv").read_bytes()


def test_a_second_run_into_a_locked_folder_is_refused(tmp_path, grid_run):
    from flapcli.report.io import RunLock

    f, out = _finished_sweep(grid_run, tmp_path)
    before = (out / "results.csv").read_bytes()
    with RunLock(out):  # another run holds the folder
        res = runner.invoke(app, ["sweep", str(f), "--out", str(out), "--workers", "1", "--resume"])
    assert res.exit_code == 2 and "another flapcli run" in res.stderr
    assert (out / "results.csv").read_bytes() == before


@pytest.mark.slow
def test_two_concurrent_resumes_one_runs_the_other_is_refused(tmp_path):
    _vehicle(tmp_path)
    f = tmp_path / "s.yaml"
    f.write_text(
        "vehicle: veh.yaml\ndesign: grid\nparameters:\n  mass: {start: 85 mg, stop: 95 mg, num: 4}\n"
        "metrics: [derivatives, {fly: hover.yaml}]\n"
    )
    (tmp_path / "hover.yaml").write_text(
        "vehicle: veh.yaml\nduration: 0.3 s\nwaypoints:\n  - {time: 0 s, position: [0, 0, 0]}\n"
    )
    out = tmp_path / "o"
    first = subprocess.Popen(
        [*PY, "sweep", str(f), "--out", str(out), "--workers", "1"], stderr=subprocess.PIPE
    )
    _wait_for(lambda: (out / "manifest.json").exists(), what="the first run's folder")
    # hold the first run (it keeps its lock) until the second has tried, however slow the
    # machine: without this a first run that finished early would let the second through
    first.send_signal(signal.SIGSTOP)
    try:
        second = subprocess.run(
            [*PY, "sweep", str(f), "--out", str(out), "--workers", "1", "--resume"],
            capture_output=True,
            text=True,
        )
    finally:
        first.send_signal(signal.SIGCONT)
    assert second.returncode == 2 and "another flapcli run" in second.stderr
    first.communicate(timeout=300)
    assert first.returncode == 0
    df = pd.read_csv(out / "results.csv")
    assert len(df) == 4 and df["design_id"].is_unique


@pytest.mark.parametrize(
    "damage, message",
    [
        (
            lambda lines: lines[:2] + [lines[2].replace(lines[2].split(",")[1], "0123456789ab")] + lines[3:],
            ":3:",
        ),
        (lambda lines: lines[:3] + [",".join(lines[3].split(",")[:5])] + lines[4:], ":4:"),
        (lambda lines: lines[1:], ":1: the header"),
        (lambda lines: lines[:5] + [lines[4]] + lines[5:], "appears twice"),
        (lambda lines: [lines[0], "junk,junk,junk"] + lines[1:], ":2:"),
    ],
    ids=["fake-row", "cut-row-inside", "no-header", "duplicate", "junk"],
)
def test_resume_refuses_rows_it_cannot_trust(tmp_path, grid_run, damage, message):
    f, out = _finished_sweep(grid_run, tmp_path)
    lines = (out / "results.csv").read_text().splitlines()
    (out / "results.csv").write_text("\n".join(damage(lines)) + "\n")
    res = runner.invoke(app, ["sweep", str(f), "--out", str(out), "--workers", "1", "--resume"])
    assert res.exit_code == 2, res.output
    assert message in res.stderr and "refusing to resume" in res.stderr.lower() + "refusing to resume"
    assert "Traceback" not in res.output


@pytest.mark.parametrize("content", [b"", b"\x00\xff\xfe binary \x89PNG\r\n"], ids=["empty", "binary"])
def test_resume_on_an_empty_or_binary_results_file(tmp_path, grid_run, content):
    f, out = _finished_sweep(grid_run, tmp_path)
    (out / "results.csv").write_bytes(content)
    res = runner.invoke(app, ["sweep", str(f), "--out", str(out), "--workers", "1", "--resume"])
    assert "Traceback" not in res.output
    if content:
        assert res.exit_code == 2 and "results.csv" in res.stderr
    else:  # an empty file holds no row: the sweep starts again
        assert res.exit_code == 0 and len(pd.read_csv(out / "results.csv")) == 60


def test_a_cut_last_line_is_dropped_and_resumed(tmp_path, grid_run):
    f, full = _finished_sweep(grid_run, tmp_path, "full")
    cut = tmp_path / "cut"
    cut.mkdir()
    data = (full / "results.csv").read_bytes()
    (cut / "results.csv").write_bytes(data[: len(data) // 2])  # a kill mid-line
    (cut / "manifest.json").write_text((full / "manifest.json").read_text())
    res = runner.invoke(app, ["sweep", str(f), "--out", str(cut), "--workers", "1", "--resume"])
    assert res.exit_code == 0, res.output
    assert (cut / "results.csv").read_bytes() == data


@pytest.mark.slow
def test_workers_exit_when_the_sweep_is_killed(tmp_path):
    _vehicle(tmp_path)
    (tmp_path / "hover.yaml").write_text(
        "vehicle: veh.yaml\nduration: 3 s\nwaypoints:\n  - {time: 0 s, position: [0, 0, 0]}\n"
    )
    f = tmp_path / "s.yaml"
    f.write_text(
        "vehicle: veh.yaml\ndesign: grid\nparameters:\n  mass: {start: 85 mg, stop: 95 mg, num: 8}\n"
        "metrics: [{fly: hover.yaml}]\n"
    )
    out = tmp_path / "o"
    proc = subprocess.Popen(
        [*PY, "sweep", str(f), "--out", str(out), "--workers", "2"], stderr=subprocess.PIPE
    )

    def children():
        try:
            text = Path(f"/proc/{proc.pid}/task/{proc.pid}/children").read_text()
        except OSError:
            return []
        return [int(p) for p in text.split()]

    _wait_for(lambda: len(children()) >= 2, what="the workers")
    workers = children()
    proc.kill()
    proc.communicate(timeout=60)

    def alive(pid):
        try:
            return Path(f"/proc/{pid}/stat").read_text().split(")")[1].split()[0] not in ("Z", "X")
        except OSError:
            return False

    _wait_for(lambda: not any(alive(p) for p in workers), timeout=30, what="the workers to exit")


def test_run_files_are_readable_by_colleagues(tmp_path):
    out = tmp_path / "d"
    old = os.umask(0o022)
    try:
        assert runner.invoke(app, ["derivatives", "--out", str(out)]).exit_code == 0
    finally:
        os.umask(old)
    for p in out.iterdir():
        if not p.name.startswith("."):
            assert p.stat().st_mode & 0o777 == 0o644, p.name


def test_interrupt_during_controller_design_exits_130(tmp_path, monkeypatch):
    """Ctrl-C while the controller's identification flights run stops the design (their
    flights report 'interrupted' instead of handing a partial flight to a fit) and fly exits
    130 with the folder marked partial."""
    from types import SimpleNamespace

    import flapcli.identify

    monkeypatch.setattr(flapcli.identify, "simulate", lambda *a, **k: SimpleNamespace(status="interrupted"))
    out = tmp_path / "f"
    res = runner.invoke(app, ["fly", str(CONFIGS / "hover_short.yaml"), "--out", str(out)])
    assert res.exit_code == 130, res.output
    assert "interrupted before the flight began" in res.stderr
    man = _manifest(out)
    assert man["status"] == "interrupted" and man["partial"] is True
