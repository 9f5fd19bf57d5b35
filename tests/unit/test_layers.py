"""The floors of flapcli are enforced (issue 20): import-linter's contracts in pyproject.toml,
run by .ci/run, hold on the tree and fail on a planted upward import or circle."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from ..conftest import ROOT

LINT_IMPORTS = Path(sys.executable).parent / "lint-imports"


def _lint(root: Path) -> subprocess.CompletedProcess:
    # the package analysed is the one first on the path: the tree under test, not the install
    env = {**os.environ, "PYTHONPATH": str(root)}
    return subprocess.run(
        [str(LINT_IMPORTS), "--no-cache"], cwd=root, env=env, capture_output=True, text=True
    )


@pytest.fixture
def tree(tmp_path):
    shutil.copytree(ROOT / "flapcli", tmp_path / "flapcli", ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy(ROOT / "pyproject.toml", tmp_path / "pyproject.toml")
    return tmp_path


def _plant(tree: Path, module: str, line: str) -> None:
    f = tree / module
    f.write_text(f.read_text() + f"\n{line}  # planted by the test\n")


def test_the_contracts_hold_on_the_tree(tree):
    res = _lint(tree)
    assert res.returncode == 0, res.stdout + res.stderr
    assert "2 kept, 0 broken" in res.stdout


@pytest.mark.parametrize(
    "module, line, upward",
    [
        ("flapcli/vehicle.py", "from .study import metrics", "flapcli.vehicle -> flapcli.study.metrics"),
        (
            "flapcli/study/sweep.py",
            "from ..config import files",
            "flapcli.study.sweep -> flapcli.config.files",
        ),
        ("flapcli/config/files.py", "from ..report import io", "flapcli.config.files -> flapcli.report.io"),
    ],
)
def test_a_planted_upward_import_breaks_the_layers(tree, module, line, upward):
    _plant(tree, module, line)
    res = _lint(tree)
    assert res.returncode != 0
    assert "floors import only downward BROKEN" in res.stdout
    assert upward in res.stdout


def test_a_planted_circle_breaks_the_acyclic_contract(tree):
    # designs -> sensitivity is lazy; sensitivity -> designs at the top closes a circle
    _plant(tree, "flapcli/study/sensitivity.py", "from . import designs")
    res = _lint(tree)
    assert res.returncode != 0
    assert "no circles between the modules of any package BROKEN" in res.stdout
