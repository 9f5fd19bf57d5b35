"""The public Python API (issue 11): what a notebook imports (the docs' examples run in
tests/docs/test_blocks.py)."""

import doctest
import subprocess
import sys

import numpy as np
import pytest

import flapcli

from ..conftest import ROOT


def test_all_lists_the_api_and_every_name_resolves():
    out = subprocess.run(
        [sys.executable, "-c", "import flapcli; print(flapcli.__all__)"], capture_output=True, text=True
    )
    assert out.returncode == 0
    for name in ("load_vehicle", "load_mission", "load_sweep", "make_vehicle", "control_derivatives"):
        assert name in out.stdout
    for name in flapcli.__all__:
        assert getattr(flapcli, name) is not None, name
    from flapcli import load_vehicle  # the failing import of the issue

    assert callable(load_vehicle)


def test_importing_flapcli_is_cheap():
    heavy = "('numba', 'scipy', 'pandas', 'matplotlib')"
    code = f"import sys, flapcli; print(sorted(m for m in {heavy} if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.stdout.strip() == "[]"


@pytest.mark.parametrize("flag", ["--version", "-V"])
def test_python_dash_m_runs_the_cli(flag):
    out = subprocess.run([sys.executable, "-m", "flapcli", flag], capture_output=True, text=True)
    assert out.returncode == 0 and out.stdout.strip() == f"flapcli {flapcli.__version__}"


def test_version_has_one_source():
    """The version is written once, in flapcli/__init__.py; the package metadata reads it."""
    from importlib.metadata import version

    import tomllib

    assert flapcli.__version__ == version("flapcli")
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert "version" not in project["project"] and "version" in project["project"]["dynamic"]
    assert project["tool"]["setuptools"]["dynamic"]["version"] == {"attr": "flapcli.__version__"}


def test_state_space_goes_into_scipy_signal():
    import scipy.signal

    ss = flapcli.hover_state_space(flapcli.paper_vehicle(), "sccpfm")
    sys_ = scipy.signal.StateSpace(*ss[:4])
    assert sys_.A.shape == (12, 12) and len(ss.inputs) == 4 and ss.states[6] == "phi_x"
    # the open-loop hover has the unstable fore/aft-pitch pair (docs/theory/model.md)
    assert np.max(np.linalg.eigvals(ss.A).real) > 1.0


@pytest.mark.parametrize(
    "module",
    [
        "flapcli.config.files",
        "flapcli.analysis",
        "flapcli.stability",
        "flapcli.study.sweep",
        "flapcli.fly_mission",
    ],
)
def test_docstring_examples(module, monkeypatch):
    import importlib

    monkeypatch.chdir(ROOT)
    mod = importlib.import_module(module)
    res = doctest.testmod(mod, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert res.failed == 0
