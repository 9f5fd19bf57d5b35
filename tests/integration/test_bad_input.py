"""Issue 5's corpus of bad inputs: every case exits 2 with one clear line per problem, no
traceback, and nothing written; plus generated cases (50 MB file, symlink escape)."""

import json
import os
from pathlib import Path

import pytest
from typer.testing import CliRunner

from flapcli.cli import app
from flapcli.config import detect_kind, load_yaml

CORPUS = Path(__file__).resolve().parents[1] / "corpus"
EXPECTED = json.loads((CORPUS / "expected.json").read_text())
runner = CliRunner()


def test_corpus_is_large_and_covers_every_kind():
    assert len(EXPECTED) >= 120
    assert sorted(EXPECTED) == sorted(str(p.relative_to(CORPUS)) for p in CORPUS.glob("*/*.yaml"))
    cats = {k.split("/")[0] for k in EXPECTED}
    assert {
        "yaml_construct",
        "units",
        "controller",
        "limits",
        "references",
        "yaml_syntax",
        "duplicate_keys",
        "wrong_types",
        "unknown_keys",
        "wrong_dimensions",
        "not_finite",
        "zero_negative",
        "physics",
        "empty",
        "missing_files",
        "yaml_tags",
        "alias_bomb",
        "sweep",
        "mission",
        "optimize",
    } <= cats


def _command_for(path: Path) -> list[str]:
    try:
        kind = detect_kind(load_yaml(path).data)
    except Exception:  # noqa: BLE001 - unreadable files go to the vehicle command
        kind = "vehicle"
    return {"vehicle": ["derivatives"], "mission": ["fly"], "sweep": ["sweep"], "optimize": ["optimize"]}[
        kind
    ]


@pytest.mark.parametrize("case", sorted(EXPECTED))
def test_bad_input(case, tmp_path):
    f = CORPUS / case
    res = runner.invoke(app, ["validate", str(f)])
    assert res.exit_code == 2, res.output
    assert "Traceback" not in res.output
    errors = [ln for ln in res.stderr.splitlines() if ln.startswith("error: ")]
    assert errors, res.stderr
    for ln in errors:  # one line per problem, naming the file
        assert ln.startswith("error: " + str(f.parent)) or "referenced by" in ln or "no_such" in ln
    for sub in EXPECTED[case]:
        assert sub in res.stderr, (sub, res.stderr)
    _only_problem_lines(res.stderr, summary=True)
    # the command that would run it refuses too, with the same lines, writing nothing
    out = tmp_path / "out"
    res2 = runner.invoke(app, [*_command_for(f), str(f), "--out", str(out)])
    assert res2.exit_code == 2, res2.output
    assert "Traceback" not in res2.output
    assert res2.stdout == ""
    _only_problem_lines(res2.stderr)
    assert [ln for ln in res2.stderr.splitlines() if ln.startswith("error: ")] == errors
    assert not out.exists()
    assert "SECRET" not in res.output + res2.output  # a referenced file's contents are not echoed


def _only_problem_lines(stderr: str, summary: bool = False) -> None:
    """Every line is an error (or a note on a file read from elsewhere); validate adds its tally."""
    lines = stderr.splitlines()
    if summary:
        assert lines and lines[-1] == "1 of 1 file(s) invalid", stderr
        lines = lines[:-1]
    for ln in lines:
        assert ln.startswith(("error: ", "note: ")) and len(ln) < 600, ln


def test_fifty_megabyte_file_is_refused_unread(tmp_path):
    big = tmp_path / "big.yaml"
    with open(big, "wb") as fh:
        fh.write(b"mass: 90 mg\n")
        fh.truncate(50 * 1024 * 1024)
    res = runner.invoke(app, ["validate", str(big)])
    assert res.exit_code == 2 and "limited to" in res.stderr
    out = tmp_path / "o"
    assert runner.invoke(app, ["derivatives", str(big), "--out", str(out)]).exit_code == 2
    assert not out.exists()


def test_shipped_configs_validate():
    cfgs = sorted((CORPUS.parents[1] / "configs").glob("*.yaml"))
    res = runner.invoke(app, ["validate", *map(str, cfgs)])
    assert res.exit_code == 0, res.output
    assert res.stdout.count("ok: ") == len(cfgs)


def test_vehicle_path_escaping_the_mission_folder_is_allowed_and_reported(tmp_path):
    outside = tmp_path / "elsewhere"
    outside.mkdir()
    (outside / "veh.yaml").write_text((CORPUS / "vehicle_ok.yaml").read_text())
    mdir = tmp_path / "missions"
    mdir.mkdir()
    os.symlink(outside / "veh.yaml", mdir / "link.yaml")
    for ref in ("../elsewhere/veh.yaml", "link.yaml"):
        m = mdir / "m.yaml"
        m.write_text(f"vehicle: {ref}\nduration: 0.02 s\n")
        out = tmp_path / f"out_{ref.replace('/', '_')}"
        res = runner.invoke(app, ["fly", str(m), "--out", str(out)])
        assert res.exit_code == 0, res.output
        man = json.loads((out / "manifest.json").read_text())
        assert man["inputs"]["vehicle_path_escapes"] is True
        assert any("outside" in n for n in man["notes"])
