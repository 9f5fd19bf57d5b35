"""CONTRIBUTING.md names files and registries; they exist where it says (modules move: this
fails when the page is left behind)."""

from __future__ import annotations

import re

from .blocks import ROOT

TEXT = (ROOT / "CONTRIBUTING.md").read_text(encoding="utf-8")


def _table() -> list[str]:
    section = TEXT.split("## Where a new piece goes", 1)[1].split("\n## ", 1)[0]
    return [ln for ln in section.splitlines() if ln.startswith("| ") and not ln.startswith("| to add")]


def test_every_file_the_table_names_exists():
    for row in _table():
        for path in re.findall(r"`((?:[\w]+/)*[\w]+\.py)`", row):
            assert (ROOT / "flapcli" / path).exists(), f"CONTRIBUTING names flapcli/{path}: {row[:60]}"


def test_every_registry_the_table_names_is_defined_in_its_file():
    for row in _table():
        for path, name in re.findall(r"`((?:\w+/)*\w+\.py)` \(`([A-Z_]+)`", row):
            source = (ROOT / "flapcli" / path).read_text()
            assert re.search(rf"^{name}\b.*=", source, re.M), f"{name} is not defined in flapcli/{path}"
        for module, name in re.findall(r"`(\w+)\.([A-Z_]{4,})`", row):
            hits = [
                p
                for p in (ROOT / "flapcli").rglob(f"{module}.py")
                if re.search(rf"^{name}\b", p.read_text(), re.M)
            ]
            assert hits, f"{module}.{name} named by CONTRIBUTING is not defined"


def test_every_path_of_the_layout_exists():
    (tree,) = re.findall(r"## Layout.*?```text\n(.*?)```", TEXT, re.S)
    folder = ""
    for line in tree.splitlines():
        for name in line[:33].replace(",", " ").split():  # the left column: paths, continued
            if "/" in name:
                path = ROOT / name
                folder = name.rstrip("/") if name.endswith("/") else name.rsplit("/", 1)[0]
            else:
                path = ROOT / folder / name
            assert path.exists(), f"CONTRIBUTING's layout names {path.relative_to(ROOT)}"
