"""Every code block of the documentation runs (see :mod:`tests.docs.blocks` for how each kind
is checked), so that no command, file or quoted output in the docs can go stale unseen."""

from __future__ import annotations

import doctest
import hashlib
import os
import re
import shutil
import socket
import subprocess
import sys
from pathlib import Path

import pytest

from .blocks import ROOT, blocks, console_steps, missing_lines, pages

KINDS = {"yaml", "bash", "console", "pycon", "json", "text"}

#: (page, the line introducing a json block) -> the test that compares it with what flapcli prints
CHECKED_ELSEWHERE = {
    (
        "docs/guides/design-studies.md",
        "`flapcli optimize configs/min_power.yaml --json` prints, for example:",
    ): "tests/integration/test_cli_optimize.py::test_the_design_guide_quotes_this_output",
}

ALL = [b for p in pages() if p.exists() for b in blocks(p)]

#: Blocks that break the rules above, by page and first line, each to be made runnable by the
#: page's author: a fragment of a file (checked to be YAML only) or an output quoted as text.
#: Keep this list short; it exists so that a page can land before its blocks run.
EXEMPT = {
    ("docs/guides/robustness.md", "vehicle: as_built.yaml                 # the vehicle flown"): "fragment",
    ("docs/guides/robustness.md", "fly_design: nominal"): "fragment",
    (
        "docs/guides/environment.md",
        "# the paper mission in a draught, with a motion-capture feed",
    ): "fragment",
    ("docs/guides/limits.md", "$ flapcli sweep grid.yaml"): "output of a 10-million-design file not shipped",
}


def _exempt(b) -> bool:
    return (str(b.page.relative_to(ROOT)), b.text.splitlines()[0] if b.text.strip() else "") in EXEMPT


CI = (ROOT / ".ci" / "run").read_text()

#: commands shown but not run here, and why
NOT_RUN = {
    "uv pip compile": "refreshes the pins from the package registry: it needs the network and its "
    "answer is whatever the registry holds that day",
}


def _commands(b) -> list[str]:
    return [ln.split(" #")[0].strip() for ln in b.text.splitlines() if ln.strip() and not ln.startswith("#")]


def _front_door(b) -> bool:
    """Blocks that CI runs: the install, the test suite, the gates (test_the_front_door_is_what_ci_runs
    and test_the_gates_are_what_ci_runs check that they are .ci/run's), and those in NOT_RUN."""
    if "pip install" in b.text or "python -m pytest" in b.text or any(k in b.text for k in NOT_RUN):
        return True
    ci_lines = {ln.strip() for ln in CI.splitlines()}
    return all(c in ci_lines for c in _commands(b))


def _dask(b) -> bool:
    return "dask scheduler" in b.text


def _env(tmp_path: Path) -> dict:
    env = dict(os.environ)
    env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{env['PATH']}"
    env["COLUMNS"] = "80"  # the docs show the terminal at 80 columns
    env["FLAPCLI_REPORTS"] = str(tmp_path / "reports")
    env.pop("FORCE_COLOR", None)
    env["NO_COLOR"] = "1"
    return env


def _scratch(tmp_path: Path) -> Path:
    work = tmp_path / "work"
    shutil.copytree(ROOT / "configs", work / "configs")
    (work / "docs" / "reference").mkdir(parents=True)  # where the generated pages are written
    return work


def _bash(script: str, cwd: Path, env: dict, timeout: float = 600) -> subprocess.CompletedProcess:
    return subprocess.run(
        ["bash", "-ec", script], cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout
    )


#: characters that give bash something to do on a line beyond starting one program with words
#: (pipes, redirections, globs, variables, quoting, sequencing, comments)
SHELL_CHARACTERS = set("|&;<>()$`\\\"'*?[]{}~!#")

#: a line that changes the shell's state for the lines after it, or spans several lines
SHELL_STATE = re.compile(
    r"^\s*(?:(?:cd|pushd|popd|export|unset|source|set|shopt|alias|declare|local|trap|umask|function)\b|\.\s)"
    r"|^\s*\w+="
    r"|\b(if|then|else|fi|for|while|until|do|done|case|esac)\b"
    r"|[\\&]\s*$"
)


def _flapcli_words(line: str) -> list[str] | None:
    """The arguments of a line that is one ``flapcli`` command and nothing else for bash to do."""
    words = line.split()
    if not words or words[0] != "flapcli" or SHELL_CHARACTERS & set(line):
        return None
    return words[1:]


def _in_process(args: list[str], cwd: Path, env: dict) -> subprocess.CompletedProcess:
    """``flapcli ARGS`` as bash would run it (in ``cwd``, with ``env``), but in this process.

    The pages' commands are tested here for what they do and print, not for how a process
    starts (tests/integration/test_startup.py runs the real console script): each start of
    ``flapcli`` costs its imports and numba's cache load again (about 0.5 s of CPU, 1-1.5 s with
    matplotlib for the figures), and the docs run dozens of them. The exit status is the one
    the console script would return, and the output is its standard output and error."""
    import traceback

    from typer.testing import CliRunner

    from flapcli.cli import app

    changed: dict[str, str | None] = {k: v for k, v in env.items() if os.environ.get(k) != v}
    changed.update({k: None for k in os.environ if k not in env})
    here, argv = Path.cwd(), sys.argv
    os.chdir(cwd)
    sys.argv = [shutil.which("flapcli", path=env.get("PATH")) or "flapcli", *args]  # the manifest's argv
    try:
        res = CliRunner().invoke(app, args, env=changed, prog_name="flapcli")
    finally:
        os.chdir(here)
        sys.argv = argv
    err = res.stderr
    if res.exception is not None and not isinstance(res.exception, SystemExit):
        err += "".join(traceback.format_exception(res.exception))
    return subprocess.CompletedProcess(["flapcli", *args], res.exit_code, res.stdout, err)


#: finished runs of the pages' plain flapcli commands (see :func:`_shared_run`)
RUNS: dict[tuple, subprocess.CompletedProcess] = {}


def _folder_digest(folder: Path) -> str:
    """A hash of every file under ``folder``: its path there and its bytes."""
    h = hashlib.sha256()
    for p in sorted(folder.rglob("*")):
        if p.is_file():
            h.update(f"{p.relative_to(folder)}\0".encode() + p.read_bytes() + b"\0")
    return h.hexdigest()


def _shared_run(args: list[str], cwd: Path, env: dict) -> subprocess.CompletedProcess:
    """:func:`_in_process`, run once for the pages that run the very same command on the very
    same files: the key is the arguments, every file of the scratch folder (where the page's
    commands run) and the environment; only the reports root (each page's own) and pytest's
    variables are left out of it. A run that wrote into the scratch folder is not shared (a
    later line of its page may read what it wrote); the others write under the reports root,
    which the pages' later commands do not read. (The design-studies and getting-started pages
    both sweep configs/sweep_wing.yaml, three pages print `flapcli derivatives`, two
    `flapcli rank`.)"""
    same = {k: v for k, v in env.items() if k != "FLAPCLI_REPORTS" and not k.startswith("PYTEST_")}
    key = (tuple(args), _folder_digest(cwd), tuple(sorted(same.items())))
    if key in RUNS:
        return RUNS[key]
    out = _in_process(args, cwd, env)
    if _folder_digest(cwd) == key[1]:
        RUNS[key] = out
    return out


def _line(line: str, cwd: Path, env: dict) -> subprocess.CompletedProcess:
    """One line of a block: a plain ``flapcli`` command in this process; ``flapcli ... | rest``
    likewise, its output piped into the rest of the line, run by bash (the status is the last
    command's, as bash's without pipefail); anything else by bash."""
    words = _flapcli_words(line)
    if words is not None:
        return _shared_run(words, cwd, env)
    first, bar, rest = line.partition("|")
    words = _flapcli_words(first)
    if words is None or not bar or rest.startswith("|"):
        return _bash(line, cwd, env)
    head = _shared_run(words, cwd, env)
    tail = subprocess.run(
        ["bash", "-ec", rest],
        cwd=cwd,
        env=env,
        input=head.stdout,
        capture_output=True,
        text=True,
        timeout=600,
    )
    return subprocess.CompletedProcess(line, tail.returncode, tail.stdout, head.stderr + tail.stderr)


def _run(script: str, cwd: Path, env: dict) -> subprocess.CompletedProcess:
    """A block's commands as ``bash -e`` runs them, in order, stopping at the first that fails.

    A block whose lines are independent commands (none of them changes the shell's state or
    spans lines) is run line by line (:func:`_line`: its ``flapcli`` command in this process,
    :func:`_in_process`, when that is all bash would do with it); any other block by bash whole."""
    lines = [ln for ln in script.splitlines() if ln.strip() and not ln.lstrip().startswith("#")]
    if any(SHELL_STATE.search(ln) for ln in lines):
        return _bash(script, cwd, env)
    code, stdout, stderr = 0, "", ""
    for ln in lines:
        step = _line(ln, cwd, env)
        code, stdout, stderr = step.returncode, stdout + step.stdout, stderr + step.stderr
        if code != 0:
            break
    return subprocess.CompletedProcess(script, code, stdout, stderr)


def test_exemptions_are_still_there():
    """An exemption whose block was fixed or removed goes from EXEMPT."""
    found = {(str(b.page.relative_to(ROOT)), b.text.splitlines()[0]) for b in ALL if b.text.strip()}
    assert set(EXEMPT) <= found, set(EXEMPT) - found


def test_every_block_is_of_a_kind_the_tests_check():
    assert ALL, "no docs pages found"
    bad = [f"{b.name} ({b.lang or 'no language'})" for b in ALL if b.lang not in KINDS]
    assert not bad, f"a code block must say what it is, one of {sorted(KINDS)}: {bad}"


def test_text_blocks_hold_nothing_to_run():
    for b in ALL:
        if b.lang == "text" and not _exempt(b):
            assert not re.search(r"^\s*(\$ |>>> |flapcli )", b.text, re.M), b.name


@pytest.mark.parametrize("b", [b for b in ALL if b.lang == "yaml"], ids=lambda b: b.name)
def test_yaml_blocks_validate(b, tmp_path):
    if _exempt(b):
        import yaml

        assert yaml.safe_load(b.text) is not None, b.name  # a fragment: YAML at least
        return
    work = _scratch(tmp_path)
    path = work / "configs" / "docs_block.yaml"
    path.write_text(b.text)
    from typer.testing import CliRunner

    from flapcli.cli import app

    out = CliRunner().invoke(app, ["validate", str(path)])  # what `flapcli validate` says of it
    assert out.exit_code == 0, f"{b.name}: {out.output}"
    shipped = re.search(r"`(configs/[\w.]+\.yaml)`:$", b.before)
    if shipped:  # shown as a shipped file: it is (part of) that file
        assert b.text in (ROOT / shipped.group(1)).read_text(), f"{b.name} is not {shipped.group(1)}"


def _command_pages():
    return [
        p
        for p in pages()
        if p.exists()
        and any(b.lang in ("bash", "console") and not _front_door(b) and not _dask(b) for b in blocks(p))  # noqa: E501
    ]


@pytest.mark.slow
@pytest.mark.parametrize("page", _command_pages(), ids=lambda p: str(p.relative_to(ROOT)))
def test_the_commands_of_each_page_run(page, tmp_path):
    """A page's bash and console blocks, in order, in one scratch folder (a later block may use
    what an earlier one wrote, as a reader following the page would)."""
    work, env = _scratch(tmp_path), _env(tmp_path)
    for b in blocks(page):
        saved = re.search(r"\(`([\w.-]+\.yaml)`\):$", b.before)
        if b.lang == "yaml" and saved:  # "... (`NAME.yaml`):" a file the page's commands use
            (work / saved.group(1)).write_text(b.text)
        elif b.lang == "bash" and not _front_door(b) and not _dask(b):
            out = _run(b.text, work, env)
            assert out.returncode == 0, f"{b.name}: exit {out.returncode}\n{out.stdout}\n{out.stderr}"
        elif b.lang == "console":
            for command, quoted in console_steps(b.text):
                out = _run(command, work, env)
                assert out.returncode == 0, f"{b.name}: {command}: exit {out.returncode}\n{out.stderr}"
                missing = missing_lines(quoted, out.stdout + "\n" + out.stderr)
                assert not missing, (
                    f"{b.name}: {command} no longer prints\n"
                    + "\n".join(missing)
                    + (f"\n--- it prints:\n{out.stdout}\n{out.stderr}")
                )


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.slow
@pytest.mark.parametrize("b", [b for b in ALL if _dask(b)], ids=lambda b: b.name)
def test_the_dask_cluster_recipe_runs(b, tmp_path):
    """The cluster recipe on this machine: SCHEDULER is 127.0.0.1 and the port a free one (the
    documented 8786 may be taken by another run)."""
    port = _free_port()
    script = b.text.replace("SCHEDULER:8786", f"127.0.0.1:{port}").replace("--port 8786", f"--port {port}")
    script = "trap 'kill $(jobs -p) 2>/dev/null' EXIT\n" + script.replace(
        "dask scheduler", "dask scheduler --no-dashboard"
    )
    out = _bash(script, _scratch(tmp_path), _env(tmp_path), timeout=300)
    assert out.returncode == 0, f"{b.name}: exit {out.returncode}\n{out.stdout}\n{out.stderr}"


def test_the_front_door_is_what_ci_runs():
    """README's two commands: the install is .ci/run's (which adds only -q and `python -m`), and
    the test command is .ci/run's exactly; so is every install the other pages show."""
    readme = [b for b in blocks(ROOT / "README.md") if b.lang == "bash"]
    assert any("pip install" in b.text for b in readme) and any("python -m pytest" in b.text for b in readme)
    for b in ALL:
        if b.lang == "bash" and "pip install" in b.text:
            pip = re.search(r"pip install (.*?)(?: &&|$)", b.text, re.M).group(1)
            assert f"python -m pip install -q {pip}" in CI, f"{b.name}: {pip}"
    test = next(b.text for b in readme if "python -m pytest" in b.text)
    command = re.search(r"python -m pytest.*", test).group(0).strip()
    assert re.search(rf"^{re.escape(command)}$", CI, re.M), command


def test_the_gates_are_what_ci_runs():
    """CONTRIBUTING's list of gates is .ci/run's, in its order."""
    (gates,) = [b for b in blocks(ROOT / "CONTRIBUTING.md") if b.lang == "bash" and "mypy" in b.text]
    ci_lines = [ln.strip() for ln in CI.splitlines()]
    positions = [ci_lines.index(c) for c in _commands(gates)]
    assert positions == sorted(positions), "CONTRIBUTING lists the gates in another order than .ci/run"
    ran = [ln for ln in ci_lines if ln.split(" ")[0] in ("ruff", "mypy", "lint-imports", "mkdocs", "python")]
    ran = [ln for ln in ran if not ln.startswith("python3 -m venv") and "pip install" not in ln]
    assert ran == _commands(gates), "a gate of .ci/run is missing from CONTRIBUTING (or the reverse)"


@pytest.mark.slow
@pytest.mark.parametrize(
    "page",
    [p for p in pages() if p.exists() and any(b.lang == "pycon" for b in blocks(p))],
    ids=lambda p: str(p.relative_to(ROOT)),
)
def test_python_examples_of_each_page_run(page, monkeypatch, tmp_path):
    """A page's pycon blocks as one doctest, from the repository root (they read configs/)."""
    monkeypatch.chdir(ROOT)
    monkeypatch.setenv("FLAPCLI_REPORTS", str(tmp_path / "reports"))
    text = "\n".join(b.text for b in blocks(page) if b.lang == "pycon")
    rel = str(page.relative_to(ROOT))
    test = doctest.DocTestParser().get_doctest(text, {}, rel, rel, 0)
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    runner.run(test)
    assert runner.failures == 0 and runner.tries > 0


def test_json_blocks_are_compared_by_a_named_test():
    for b in ALL:
        if b.lang != "json":
            continue
        key = (str(b.page.relative_to(ROOT)), b.before)
        assert key in CHECKED_ELSEWHERE, f"{b.name}: which test compares this output? ({b.before!r})"
        path, name = CHECKED_ELSEWHERE[key].split("::")
        source = (ROOT / path).read_text()
        assert f"def {name}(" in source and key[0] in source and key[1] in source, CHECKED_ELSEWHERE[key]


def test_quoted_output_is_compared_number_by_number():
    """The comparison can fail: a changed digit beyond the tolerance, a changed word, a count."""
    from .blocks import line_matches

    assert line_matches("rms 0.027 mm, largest 0.0846 mm", "rms 0.027 mm, largest 0.0847 mm")  # 1 unit
    assert not line_matches("rms 0.027 mm, largest 0.0846 mm", "rms 0.027 mm, largest 0.0848 mm")
    assert not line_matches("rms 0.027 mm", "rms 0.027 m")
    assert not line_matches("rank 4/6", "rank 5/6")  # whole numbers exactly
    assert line_matches("simulated in ... s (...x real time)", "simulated in 6.73 s (2.1x real time)")
    assert line_matches("cond 9.11e+04", "cond 9.12e+04")
    assert not line_matches("cond 9.11e+04", "cond 9.13e+04")
    assert missing_lines(["a 1", "c 3"], "a 1\nb 2\nc 3") == []
    assert missing_lines(["c 3", "a 1"], "a 1\nb 2\nc 3") == ["a 1"]  # in order


@pytest.mark.parametrize(
    "args", [["validate", "configs/paper_vehicle.yaml"], ["validate", "configs/nothing.yaml"]]
)
def test_a_flapcli_line_run_here_is_what_bash_runs(args, tmp_path):
    """A page's plain ``flapcli`` line run in this process (:func:`_run`) exits and prints as the
    console script does, a failing one included, alone and piped into another command; and a
    block stops at its first failing line, as ``bash -e`` does."""
    work, env = _scratch(tmp_path), _env(tmp_path)
    line = " ".join(["flapcli", *args])
    assert _flapcli_words(line) == args
    for script in (f"{line} | tr a-z A-Z", line):
        here, real = _run(script, work, env), _bash(script, work, env)
        assert (here.returncode, here.stdout, here.stderr) == (real.returncode, real.stdout, real.stderr)
        assert (real.stdout + real.stderr).strip()
    assert (real.returncode == 0) == ("paper_vehicle" in line), real.stderr
    stopped = _run(f"{line}\ntouch after", work, env)
    assert stopped.returncode == real.returncode and (work / "after").exists() == (real.returncode == 0)
