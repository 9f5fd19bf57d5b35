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
    assert "3.24 s" in block
    assert _unquoted(block.replace("3.24 s", "3.25 s")) == ["3.25"]


def _quoted_lines(text: str) -> list[str]:
    """The benchmark output a page quotes: its ``> `` lines, as the run printed them."""
    out = []
    for line in text.splitlines():
        if line.startswith("> "):
            out.append(line[2:].removesuffix("<br>").replace("&nbsp;", " ").rstrip())
    return out


def _unrecorded_quotes(guide: str) -> list[str]:
    recorded = {line.rstrip() for line in RUN.read_text(encoding="utf-8").splitlines()}
    return [q for q in _quoted_lines(guide) if q not in recorded]


GUIDE = ROOT / "docs" / "guides" / "speed.md"


def test_the_speed_guide_quotes_the_recorded_run_line_for_line():
    # the guide's example output is the recorded run's lines, verbatim (so its numbers are
    # README's numbers and cannot drift from them)
    guide = GUIDE.read_text(encoding="utf-8")
    assert len(_quoted_lines(guide)) > 10, "the speed guide quotes no run"
    missing = _unrecorded_quotes(guide)
    assert not missing, f"the speed guide quotes lines the recorded run did not print: {missing}"


def test_a_quoted_line_one_digit_off_is_caught():
    guide = GUIDE.read_text(encoding="utf-8")
    line = next(ln for ln in guide.splitlines() if ln.startswith("> ") and "--workers 1:" in ln)
    changed = line.replace("--workers 1: ", "--workers 1: 9", 1)
    assert _unrecorded_quotes(guide.replace(line, changed, 1)) == _quoted_lines(changed)
