"""``flapcli validate`` as a job: every problem and warning of each file; nothing run, nothing
written."""

from __future__ import annotations

import warnings
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

from ..config import validate_file
from ..errors import UnflyableWarning


@dataclass
class Checked:
    """One file checked: its kind, its problems (none: valid) and the warnings it raised
    (``unflyable``: one says a valid vehicle cannot be flown)."""

    file: Path
    kind: str
    problems: list
    warnings: list

    @property
    def unflyable(self) -> bool:
        return any(issubclass(w.category, UnflyableWarning) for w in self.warnings)


def run_validate_job(files: list[Path], kind: str | None = None) -> Iterator[Checked]:
    """Each file checked, in order, as it is (``kind``: all of that kind; None: each from its
    keys)."""
    for f in files:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", UserWarning)
            k, problems = validate_file(f, kind)
        yield Checked(f, k, problems, list(caught))
