"""results.csv's rows reach the disk at most SYNC_INTERVAL_S apart and when the run ends
(flapcli.report.sweep.ResultsCSV): the header at once, rows appended sooner than that after the
last fsync wait for the next one or for sync(); finalize_sorted leaves a file already in order
as it is (the same file, its rows synced) and sorts one that is not, lines byte for byte."""

import os

import pytest

from flapcli.report import sweep as sweep_report
from flapcli.report.sweep import ResultsCSV

COLS = ["design_index", "design_id", "mass", "status", "reason"]


@pytest.fixture
def synced(monkeypatch):
    """The descriptors fsynced (their files' inode numbers), in order."""
    done: list[int] = []
    real = os.fsync

    def spy(fd):
        done.append(os.fstat(fd).st_ino)
        real(fd)

    monkeypatch.setattr(sweep_report.os, "fsync", spy)
    return done


def _row(i: int) -> str:
    return f"{i},id{i},9e-05,ok,\n"


def test_rows_sooner_than_the_interval_wait_for_sync(tmp_path, monkeypatch, synced):
    monkeypatch.setattr(sweep_report, "SYNC_INTERVAL_S", 1e9)  # no append is due for one
    f = tmp_path / "results.csv"
    w = ResultsCSV(f, COLS)
    assert len(synced) == 1  # the header
    for i in range(5):
        w.append_text(_row(i))
    assert len(synced) == 1  # none of the rows yet
    w.sync()
    w.sync()  # nothing appended since: no fsync
    assert len(synced) == 2 and set(synced) == {f.stat().st_ino}
    assert f.read_text() == ",".join(COLS) + "\n" + "".join(map(_row, range(5)))


def test_every_row_is_synced_when_the_interval_is_zero(tmp_path, monkeypatch, synced):
    monkeypatch.setattr(sweep_report, "SYNC_INTERVAL_S", 0.0)
    w = ResultsCSV(tmp_path / "results.csv", COLS)
    for i in range(4):
        w.append_text(_row(i))
    assert len(synced) == 5
    w.sync()
    assert len(synced) == 5


def test_finalize_leaves_rows_in_order_and_sorts_the_others(tmp_path, monkeypatch, synced):
    monkeypatch.setattr(sweep_report, "SYNC_INTERVAL_S", 1e9)
    ordered = tmp_path / "a.csv"
    w = ResultsCSV(ordered, COLS)
    for i in range(3):
        w.append_text(_row(i))
    ino, before = ordered.stat().st_ino, ordered.read_bytes()
    w.finalize_sorted()
    assert ordered.stat().st_ino == ino and ordered.read_bytes() == before  # not rewritten
    assert synced == [ino, ino]  # the header, then the rows at the end

    shuffled = tmp_path / "b.csv"
    w = ResultsCSV(shuffled, COLS)
    for i in (2, 0, 1):
        w.append_text(_row(i))
    w.finalize_sorted()
    assert shuffled.read_bytes() == before  # sorted: the same lines as the ordered file
    assert shuffled.stat().st_ino in synced  # the sorted file, written atomically, synced
