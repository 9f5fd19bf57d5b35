"""Issue 5's corpus of bad inputs: every case exits 2 with one clear line per problem, no
traceback, and nothing written; plus generated cases (50 MB file, symlink escape)."""

import json
import os
import random
import subprocess
import sys
import time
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


# --------------------------------------------------------------------------- generated cases
# Inputs too large, too odd or too machine-specific for files in the corpus (huge strings, FIFOs,
# symlink loops, unreadable files): each is made here and goes through validate and the command.
_VEHICLE = (CORPUS / "vehicle_ok.yaml").read_text()


def _refused_by_validate(f: Path, *subs: str) -> str:
    """validate exits 2 with error lines holding ``subs``."""
    res = runner.invoke(app, ["validate", str(f)])
    assert res.exit_code == 2, res.output
    assert "Traceback" not in res.output
    _only_problem_lines(res.stderr, summary=True)
    for sub in subs:
        assert sub in res.stderr, (sub, res.stderr[:2000])
    return res.stderr


def _refused(tmp_path, f: Path, *subs: str, command: str = "derivatives") -> str:
    """validate and the command both exit 2 with error lines holding ``subs``, writing nothing."""
    err = _refused_by_validate(f, *subs)
    out = tmp_path / "out"
    res2 = runner.invoke(app, [command, str(f), "--out", str(out)])
    assert res2.exit_code == 2, res2.output[:2000]
    assert "Traceback" not in res2.output
    _only_problem_lines(res2.stderr)
    assert not out.exists()
    return err


def _subprocess(args: list[str], timeout: float = 60):
    """flapcli in a child process (for inputs that could hang: a hang fails the test, not CI)."""
    return subprocess.run(
        [sys.executable, "-m", "flapcli.cli", *args], capture_output=True, text=True, timeout=timeout
    )


def test_unit_string_of_200k_characters_is_refused_fast(tmp_path):
    f = tmp_path / "v.yaml"
    f.write_text(_VEHICLE.replace("mass: 90 mg", 'mass: "90 ' + "m*" * 100_000 + 'g"'))
    t0 = time.time()
    _refused(tmp_path, f, "mass", "at most 80 characters")
    assert time.time() - t0 < 20


def test_key_of_100k_characters_is_cut_short_in_its_one_line(tmp_path):
    f = tmp_path / "v.yaml"
    f.write_text(_VEHICLE + "? " + "k" * 100_000 + "\n: 1\n")
    err = _refused(tmp_path, f, "unknown key", "(100000 characters)")
    assert max(len(ln) for ln in err.splitlines()) < 300


def test_choice_value_of_100k_characters_is_cut_short(tmp_path):
    f = tmp_path / "m.yaml"
    f.write_text(
        f"vehicle: {CORPUS / 'vehicle_ok.yaml'}\nduration: 0.05 s\nsimulation: {{model: {'x' * 100_000}}}\n"
    )
    err = _refused(tmp_path, f, "simulation.model", "(100000 characters)", command="fly")
    assert max(len(ln) for ln in err.splitlines()) < 300


@pytest.mark.parametrize(
    "text",
    [
        "x: " + "[" * 100_000 + "]" * 100_000,
        "x:\n  " + "- " * 3000 + "1\n",
    ],
    ids=["flow", "block"],
)
def test_thousands_of_nesting_levels(tmp_path, text):
    f = tmp_path / "deep.yaml"
    f.write_text(_VEHICLE + text)
    _refused(tmp_path, f, "nested more than 40 levels")


def test_nesting_beyond_a_megabyte_is_refused_unread(tmp_path):
    f = tmp_path / "deep.yaml"
    f.write_text("x: " + "[" * 600_000 + "]" * 600_000)
    _refused(tmp_path, f, "limited to 1000000 bytes")


def test_hundreds_of_thousands_of_nodes_hit_the_expansion_budget(tmp_path):
    f = tmp_path / "wide.yaml"
    # 210,000 scalars: beyond the 200,000-node budget (the whole document is composed before
    # the budget is counted, so every node costs time)
    f.write_text(_VEHICLE + "x: [" + ",".join(["1"] * 210_000) + "]\n")
    # validate alone: the budget is counted as the file is read (load_yaml), as every command
    # reads its file; that a command turns the budget's error into its one line, exit 2 and
    # nothing written is tested on the corpus's alias bomb (test_bad_input: the same error, its
    # nodes made by aliases). What is new here is real nodes, counted by the one parse; a
    # second parse of 210,000 nodes by the command (pure-Python YAML, 6 s) would add nothing.
    _refused_by_validate(f, "more than 200000 nodes")


def test_random_binary_is_refused(tmp_path):
    f = tmp_path / "junk.yaml"
    f.write_bytes(bytes(random.Random(12).randrange(256) for _ in range(65_536)))
    _refused(tmp_path, f, "not UTF-8 text")


@pytest.mark.parametrize("kind", ["fifo", "symlink_loop", "too_long", "unreadable"])
def test_vehicle_paths_the_os_refuses(tmp_path, kind):
    """The vehicle of a mission is a FIFO (never opened: no hang), a symlink loop, a name longer
    than the OS allows, or a file without read permission: one line, exit 2, nothing written."""
    target = {"fifo": "pipe.yaml", "symlink_loop": "loop.yaml", "too_long": "a" * 5000 + ".yaml"}.get(
        kind, "secret.yaml"
    )
    expected = {
        "fifo": "not a regular file",
        "symlink_loop": "file not found",
        "too_long": "File name too long",
        "unreadable": "Permission denied",
    }[kind]
    if kind == "fifo":
        os.mkfifo(tmp_path / target)
    elif kind == "symlink_loop":
        os.symlink(tmp_path / "loop2.yaml", tmp_path / target)
        os.symlink(tmp_path / target, tmp_path / "loop2.yaml")
    elif kind == "unreadable":
        if os.geteuid() == 0:
            pytest.skip("root reads any file")
        (tmp_path / target).write_text(_VEHICLE)
        (tmp_path / target).chmod(0)
    m = tmp_path / "m.yaml"
    m.write_text(f"vehicle: {target}\nduration: 0.05 s\n")
    out = tmp_path / "out"
    for args in (["validate", str(m)], ["fly", str(m), "--out", str(out)]):
        res = _subprocess(args)
        assert res.returncode == 2, res.stderr
        assert "Traceback" not in res.stderr and res.stdout.count("\n") == 0
        assert expected in res.stderr and "referenced by" in res.stderr, res.stderr[:500]
    assert not out.exists()
    if kind == "fifo":  # the file itself, too
        res = _subprocess(["derivatives", str(tmp_path / target), "--out", str(out)])
        assert res.returncode == 2 and "not a regular file" in res.stderr
        assert not out.exists()
