"""README's Speed table quotes one recorded run of the benchmarks (docs/guides/speed_run.txt).

Timings are what a machine decides, so no test reruns them; what this holds is that every
number README's table shows is one the recorded run printed, so the table cannot drift from
the run it says it quotes (re-record the run and the table together).
"""

import re

from .blocks import ROOT

RUN = ROOT / "docs" / "guides" / "speed_run.txt"
NUMBER = re.compile(r"\d+(?:\.\d+)?")


def _block() -> str:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    start = text.index("<!-- speed: quoted from docs/guides/speed_run.txt")
    return text[text.index("\n", start) : text.index("<!-- end of speed -->")]


def _numbers(text: str) -> set[str]:
    return set(NUMBER.findall(text))


def _unquoted(block: str) -> list[str]:
    """The numbers of ``block`` that the recorded run did not print."""
    recorded = _numbers(RUN.read_text(encoding="utf-8"))
    return sorted(_numbers(block) - recorded, key=float)


def test_readme_speed_numbers_are_the_recorded_runs():
    # every number of the table, its counts included (14 s of flight, 64 flights, 16 and 38
    # designs), is printed by the run it quotes
    block = _block()
    assert _numbers(block), "README's Speed table is empty"
    missing = _unquoted(block)
    assert not missing, f"README's Speed table quotes numbers the recorded run does not: {missing}"


def test_one_digit_off_is_caught():
    block = _block()
    assert "4.55 s" in block
    assert _unquoted(block.replace("4.55 s", "4.56 s")) == ["4.56"]
