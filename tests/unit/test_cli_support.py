"""The command line's choices are the library's registries: an Enum of cli_support lists the
values a registry holds, so that a new scheme, timing or file kind cannot be left out of
``--help`` and the option checks."""

import pytest

from flapcli import cli_support
from flapcli.averaging import TIMINGS
from flapcli.config import FILE_KINDS, ConfigError
from flapcli.schemes import SCHEMES


@pytest.mark.parametrize(
    "choices, registry",
    [
        (cli_support.Timing, set(TIMINGS)),
        (cli_support.Scheme, {*SCHEMES, "all"}),
        (cli_support.Kind, set(FILE_KINDS)),
    ],
)
def test_each_choice_enum_is_its_registry(choices, registry):
    assert {c.value for c in choices} == registry


def test_a_choice_outside_the_enum_is_one_problem_naming_the_option():
    cli_support.choice("--timing", "paper", cli_support.Timing)  # accepted
    cli_support.choice("--timing", None, cli_support.Timing)  # not given
    with pytest.raises(ConfigError) as exc:
        cli_support.choice("--timing", "papre", cli_support.Timing)
    (problem,) = exc.value.problems
    assert str(problem) == "--timing: must be realizable or paper; got 'papre'"


def test_quick_coercion_leaves_a_typer_without_its_private_modules_alone(monkeypatch):
    """pyproject allows typer >= 0.12, whose private modules differ from 0.29's: where one of
    them cannot be imported, ``coercion_without_pydantic`` changes nothing (typer's own route
    stays) instead of failing every command at import."""
    import sys

    import typer

    before = typer.core.build_runtime_param if hasattr(typer.core, "build_runtime_param") else None
    monkeypatch.setitem(sys.modules, "typer._param_types", None)  # (None: importing it raises ImportError)
    if before is not None:
        monkeypatch.setattr(typer.core, "build_runtime_param", getattr(before, "__wrapped__", before))
        monkeypatch.delattr(typer.core.build_runtime_param, "_flapcli", raising=False)
    original = getattr(typer.core, "build_runtime_param", None)
    cli_support.coercion_without_pydantic()
    assert getattr(typer.core, "build_runtime_param", None) is original
