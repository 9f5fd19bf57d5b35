"""Every docstring example in flapcli/ runs (issue 20): the modules with ``>>>`` examples are
found by reading the sources, so a new example is run without being listed here."""

import doctest
import importlib

import pytest

from ..conftest import ROOT

MODULES = sorted(
    ".".join(p.relative_to(ROOT).with_suffix("").parts).removesuffix(".__init__")
    for p in (ROOT / "flapcli").rglob("*.py")
    if ">>>" in p.read_text(encoding="utf-8")
)


def test_the_examples_are_found():
    assert "flapcli" in MODULES and "flapcli.study.sweep" in MODULES


@pytest.mark.parametrize("module", MODULES)
def test_docstring_examples_run(module, monkeypatch):
    monkeypatch.chdir(ROOT)  # the examples name files under configs/
    res = doctest.testmod(
        importlib.import_module(module), optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE
    )
    assert res.failed == 0
