"""Release hygiene: the licence, the citation and the changelog agree with the package metadata."""

import re
from importlib.metadata import metadata

import tomllib
import yaml

import flapcli

from ..conftest import ROOT


def test_licence_is_mit_in_the_file_and_in_the_metadata():
    assert (ROOT / "LICENSE").read_text().startswith("MIT License")
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert project["license"] == "MIT" and "LICENSE" in project["license-files"]
    assert metadata("flapcli")["License-Expression"] == "MIT"


def test_citation_names_this_version_and_the_paper():
    cff = yaml.safe_load((ROOT / "CITATION.cff").read_text())
    for key in ("cff-version", "message", "title", "authors"):  # required by the CFF 1.2.0 schema
        assert cff[key], key
    assert cff["title"] == "flapcli" and cff["version"] == flapcli.__version__
    (paper,) = cff["references"]
    assert [a["family-names"] for a in paper["authors"]] == ["Oppenheimer", "Doman", "Sigthorsson"]
    assert paper["journal"] == "Journal of Guidance, Control, and Dynamics" and paper["year"] == 2011


def test_changelog_keeps_a_changelog_form():
    text = (ROOT / "CHANGELOG.md").read_text()
    versions = re.findall(r"^## \[([^\]]+)\]", text, flags=re.M)
    assert versions[0] == "Unreleased", "new entries go under [Unreleased], at the top"
    assert flapcli.__version__ in versions, "the current version has a section"
    kinds = set(re.findall(r"^### (\w+)", text, flags=re.M))
    assert kinds <= {"Added", "Changed", "Deprecated", "Removed", "Fixed", "Security"}, kinds
