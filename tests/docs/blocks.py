"""The code blocks of the documentation, and how each kind is checked.

Pages: README.md, CONTRIBUTING.md and every ``docs/**/*.md``. A fenced block's language says
what it is and so how the tests run it:

- ``yaml``: a whole configuration file; ``flapcli validate`` must accept it (written beside a
  copy of ``configs/``, so that ``vehicle: paper_vehicle.yaml`` resolves). A block that the
  paragraph before introduces as "`configs/NAME.yaml`:" must also be part of that shipped file.
- ``bash``: commands, run as written by bash (``set -e``) in a scratch folder holding a copy of
  ``configs/``, one folder per page, the page's blocks in order. A line that is one plain
  ``flapcli`` command (no pipe, redirection, glob or variable) runs in the test's process, as
  the console script would (the same exit status and output), to spare a process start each.
  A ``yaml`` block introduced by "... (`NAME.yaml`):" is written there as NAME.yaml first, for
  the commands that use it.
- ``console``: ``$ command`` lines, each followed by lines of its output. The command runs as in
  ``bash``; each output line shown must appear in what it prints, in that order (lines it prints
  in between may be left out), with ``...`` standing for any text and every number compared
  within :func:`tolerance`.
- ``pycon``: a doctest, run from the repository root; a page's blocks share one namespace.
- ``json``: output that a named test compares (:data:`CHECKED_ELSEWHERE`).
- ``text``: a picture in characters (a folder tree), with nothing to run.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def pages() -> list[Path]:
    """Every page of the documentation (generated reference pages included: they have no blocks)."""
    docs = sorted(p for p in (ROOT / "docs").rglob("*.md") if "hooks" not in p.parts)
    return [ROOT / "README.md", ROOT / "CONTRIBUTING.md", *docs]


@dataclass(frozen=True)
class Block:
    page: Path
    line: int  # 1-based line of the opening fence
    lang: str
    text: str
    before: str  # the paragraph just before the block (its last non-empty line)

    @property
    def name(self) -> str:
        return f"{self.page.relative_to(ROOT)}:{self.line}"


FENCE = re.compile(r"^(\s*)```(\S*)\s*$")


def blocks(page: Path) -> list[Block]:
    """The fenced blocks of a page, in order, with ``--8<-- "path"`` snippet lines expanded."""
    lines = page.read_text(encoding="utf-8").splitlines()
    out, i = [], 0
    while i < len(lines):
        m = FENCE.match(lines[i])
        if not m:
            i += 1
            continue
        indent, lang, start = m.group(1), m.group(2), i
        body = []
        i += 1
        while i < len(lines) and lines[i].strip() != "```":
            body.append(lines[i][len(indent) :] if lines[i].startswith(indent) else lines[i].lstrip())
            i += 1
        before = next((ln.strip() for ln in reversed(lines[:start]) if ln.strip()), "")
        text = "\n".join(_expand(ln) for ln in body) + "\n"
        out.append(Block(page, start + 1, lang, text, before))
        i += 1
    return out


def _expand(line: str) -> str:
    m = re.fullmatch(r'\s*--8<--\s+"([^"]+)"\s*', line)
    return (ROOT / m.group(1)).read_text(encoding="utf-8").rstrip("\n") if m else line


# ------------------------------------------------------------------ console output, compared
NUMBER = r"[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?"
TOKEN = re.compile(rf"(\.\.\.)|({NUMBER})")

#: relative tolerance of any number quoted with a fractional part (see :func:`tolerance`)
RTOL = 1e-6


def tolerance(quoted: str) -> float:
    """How far a number the docs quote may be from the one the command prints now.

    A whole number (a count, a rank, a status code) must be exact. A number with decimals or an
    exponent is rounded where it is printed, so a value at a rounding edge may flip by one unit
    in its last printed digit (from one machine's last bits to another's): one unit in the last
    digit, or RTOL of the value for numbers printed with more digits than that (an optimum
    printed to 17 digits agrees to the optimiser's accuracy, not to its last bit)."""
    mant, _, exp = quoted.lower().partition("e")
    if "." not in mant and not exp:
        return 0.0
    decimals = len(mant.split(".")[1]) if "." in mant else 0
    unit = 10.0 ** (int(exp or 0) - decimals)
    return max(unit, RTOL * abs(float(quoted)))


def line_pattern(expected: str) -> tuple[re.Pattern, list[str]]:
    """A regex matching a printed line against a quoted one, and the quoted numbers in order."""
    parts, numbers, pos = [], [], 0
    for m in TOKEN.finditer(expected):
        parts.append(re.escape(expected[pos : m.start()]))
        if m.group(1):
            parts.append(".*?")
        else:
            parts.append(f"({NUMBER})")
            numbers.append(m.group(2))
        pos = m.end()
    parts.append(re.escape(expected[pos:]))
    return re.compile("".join(parts)), numbers


def line_matches(expected: str, actual: str) -> bool:
    pattern, quoted = line_pattern(expected.rstrip())
    m = pattern.fullmatch(actual.rstrip())
    if not m:
        return False
    for q, got in zip(quoted, m.groups(), strict=True):
        if not math.isclose(float(q), float(got), rel_tol=0.0, abs_tol=tolerance(q) * (1 + 1e-9)):
            return False
    return True


def missing_lines(expected: list[str], printed: str) -> list[str]:
    """The quoted lines not found in the printed output, in order (empty when all are there)."""
    actual = printed.splitlines()
    cursor, missing = 0, []
    for want in expected:
        for k in range(cursor, len(actual)):
            if line_matches(want, actual[k]):
                cursor = k + 1
                break
        else:
            missing.append(want)
    return missing


def console_steps(text: str) -> list[tuple[str, list[str]]]:
    """A console block as (command, quoted output lines) pairs."""
    steps: list[tuple[str, list[str]]] = []
    for ln in text.splitlines():
        if ln.startswith("$ "):
            steps.append((ln[2:], []))
        elif steps and ln.strip():
            steps[-1][1].append(ln)
        elif ln.strip():
            raise ValueError(f"output before any command: {ln!r}")
    return steps
