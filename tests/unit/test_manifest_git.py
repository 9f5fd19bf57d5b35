"""The manifest's git revision, its two git commands run side by side
(flapcli.report.io.git_revision_later): the checkout's HEAD, "-dirty" when its files differ from
it, None where git cannot run."""

import subprocess
from pathlib import Path

import pytest

from flapcli.report import io

HERE = Path(io.__file__).resolve().parent


def _git(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(["git", *args], cwd=HERE, capture_output=True, text=True)


def test_the_revision_is_the_checkouts_head_and_says_dirty_as_git_does():
    try:
        head = _git("rev-parse", "HEAD")
    except OSError:
        pytest.skip("no git here")
    if head.returncode != 0:
        pytest.skip("flapcli is not a git checkout here")
    dirty = bool(_git("status", "--porcelain").stdout.strip())
    assert io.git_revision() == head.stdout.strip() + ("-dirty" if dirty else "")
    later = io.git_revision_later()  # started, then read: the same answer
    assert later() == io.git_revision()


def test_no_git_no_revision(monkeypatch):
    monkeypatch.setenv("PATH", "")
    assert io.git_revision() is None
