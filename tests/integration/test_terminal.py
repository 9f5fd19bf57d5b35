"""A terminal that reads: 80-column tables with every number in full, one condition-number
definition and one default timing for derivatives and rank, a human summary in mm, deg and Hz,
help texts that wrap cleanly with metavars, choices and an example, shell completion, and
figures in every format asked for."""

import json
import os
import subprocess
import sys

import pytest
from typer.testing import CliRunner

import flapcli
from flapcli.cli import app
from flapcli.report.fmt import eng_prefix

from ..conftest import CONFIGS

runner = CliRunner()
COMMANDS = ("derivatives", "rank", "fly", "sweep", "optimize", "validate")


def _at_80(args, **kw):
    res = runner.invoke(app, args, env={"COLUMNS": "80"}, **kw)
    assert res.exit_code == 0, res.output
    return res.stdout


def _fits(text: str) -> None:
    for line in text.splitlines():
        assert len(line) <= 80, line
    assert "…" not in text  # nothing cut short


def test_derivatives_at_80_columns_every_number_in_full(tmp_path):
    out = _at_80(["derivatives", "--stability", "--out", str(tmp_path / "d")])
    _fits(out)
    d = flapcli.control_derivatives(flapcli.load_vehicle(CONFIGS / "paper_vehicle.yaml"))
    for B in (d.B_A1["realizable"]["closed_form"], d.B_A2["realizable"]["closed_form"]):
        for v in B.ravel():
            assert eng_prefix(float(v)) in out, v
    assert "Fx [N]" in out and "Mz [N m]" in out and "per rad/s" in out and "per rad" in out
    flat = " ".join(out.split())
    assert "condition number 21.7 scaled" in flat and "9.11e+04 in SI units" in flat


def test_rank_at_80_columns_every_number_in_full(tmp_path):
    out = _at_80(["rank", "--scheme", "all", "--out", str(tmp_path / "r")])
    _fits(out)
    r = json.loads(_at_80(["rank", "--json", "--out", str(tmp_path / "r2")]))
    for name in ("sccpfm", "bobweight", "bias"):
        rep = r[name]
        row = next(line for line in out.splitlines() if line.startswith(name + " "))
        for v in (rep["condition_number_scaled"], rep["condition_number"], rep["gramian_min_eig"]):
            assert f"{v:.3g}" in row.split(), (name, v, row)
    assert "cond (scaled)" in out and "cond (SI)" in out
    assert "first input to saturate" in out and "Δω frequency change" in out  # the legend


def test_one_condition_number_and_one_default_timing(tmp_path):
    d = json.loads(_at_80(["derivatives", "--json", "--out", str(tmp_path / "d")]))
    r = json.loads(_at_80(["rank", "--json", "--out", str(tmp_path / "r")]))
    assert d["timing"] == r["timing"] == "realizable"
    assert d["condition_number_scaled"] == pytest.approx(r["bias"]["condition_number_scaled"], rel=1e-12)
    assert d["condition_number"] == pytest.approx(r["bias"]["condition_number"], rel=1e-12)
    assert "B_A1_paper" in d and "B_A1_realizable" in d  # both timings stay in the JSON
    assert d["kL_N_s2"] == d["kL"]


def test_one_rank_tolerance_printed_the_same_by_derivatives_and_rank(tmp_path):
    """Both commands count the rank with flapcli.averaging.RANK_RTOL and print it alike (one
    said 1e-09, the other 1e-08)."""
    import re

    from flapcli.averaging import RANK_RTOL

    d = _at_80(["derivatives", "--out", str(tmp_path / "d")])
    r = _at_80(["rank", "--out", str(tmp_path / "r")])
    said = {m for text in (d, r) for m in re.findall(r"above (\S+) x largest", " ".join(text.split()))}
    assert said == {f"{RANK_RTOL:g}"}
    dj = json.loads(_at_80(["derivatives", "--json", "--out", str(tmp_path / "dj")]))
    rj = json.loads(_at_80(["rank", "--json", "--out", str(tmp_path / "rj")]))
    assert dj["rank_rtol"] == rj["rank_rtol"] == RANK_RTOL


def test_every_file_written_is_listed(tmp_path, monkeypatch):
    # a short --out: a long temporary path (an xdist worker's) wraps inside a file name at 80
    monkeypatch.chdir(tmp_path)
    out = _at_80(["derivatives", "--stability", "--out", "d"])
    listed = " ".join(out.split()).split("wrote ", 1)[1]
    for f in (tmp_path / "d").iterdir():
        if f.name != "manifest.json" and not f.name.startswith("."):  # (the run lock)
            assert f.name in listed, f.name


def test_optimize_has_the_one_table_style_and_full_names(tmp_path):
    out = _at_80(["optimize", str(CONFIGS / "pareto_power_pitch.yaml"), "--out", str(tmp_path / "o")])
    _fits(out)
    assert not any(ch in out for ch in "│┃┏━┌─")  # no box: the borderless style of every command
    for name in ("hover_power_W", "hover_frequency_hz", "wing.length", "wing.chord"):
        assert name in out
    assert "designs evaluated" in out and "iterations" in out


def test_singular_and_plural():
    from flapcli.cli import _count, _rate

    assert _count(1, "design") == "1 design" and _count(2, "design") == "2 designs"
    assert _count(0, "iteration") == "0 iterations"
    assert _rate(1.2) == "1 design/s" and _rate(256.4) == "256 designs/s"
    assert _rate(0.4) == "2.5 s per design"  # not "0 designs/s"


def test_derivatives_names_each_timing_once(tmp_path):
    out = _at_80(["derivatives", "--timing", "realizable", "--out", str(tmp_path / "d")])
    line = next(line for line in out.replace("\n", " ").split("closed form vs")[1:])
    assert line.count("(realizable timing)") == 1 and line.count("(paper timing)") == 1


def test_fly_human_summary_in_mm_deg_hz_json_in_si_with_out_dir(tmp_path):
    out = _at_80(["fly", str(CONFIGS / "hover_short.yaml"), "--out", str(tmp_path / "f")])
    _fits(out)
    for raw in ("_m =", "_hz =", "_deg =", "_m_", "rms_position"):
        assert raw not in out
    assert "tracking: position error rms" in out and " mm" in out and " deg" in out and " Hz" in out
    data = json.loads(
        runner.invoke(  # the JSON and the folder it names (the figures are the first run's)
            app,
            [
                "fly",
                str(CONFIGS / "hover_short.yaml"),
                "--out",
                str(tmp_path / "g"),
                "--json",
                "--format",
                "none",
            ],
        ).stdout
    )
    assert data["out_dir"] == str(tmp_path / "g")
    assert data["max_position_error_m"] < 1e-3 and data["cycles_left_wing"] == data["cycles_left"]


def test_a_vehicle_file_given_to_fly_is_one_line():
    res = runner.invoke(app, ["fly", str(CONFIGS / "paper_vehicle.yaml")])
    assert res.exit_code == 2
    (line,) = res.stderr.splitlines()
    assert "this is a vehicle file; flapcli fly needs a mission file" in line
    assert "flapcli derivatives / rank takes this one" in line


@pytest.mark.parametrize("command", ("", *COMMANDS))
def test_help_wraps_cleanly_with_metavars_and_an_example(command):
    args = [command, "--help"] if command else ["--help"]
    text = _at_80(args)
    _fits(text)
    for leak in ("<bool>", "<path>", "<str>", "<int>", "<float>", "<list", "list[Path]"):
        assert leak not in text
    assert "Examples:" in text
    tail = text.rstrip().splitlines()
    assert any(line.strip().startswith(f"flapcli {command}".strip()) for line in tail[-4:])
    if not command:  # every command's one-line summary on one line, not re-wrapped mid-sentence
        for c in COMMANDS:
            row = next(line for line in text.splitlines() if line.strip().startswith(c + " "))
            assert row.rstrip().endswith("."), row
    wanted = {
        "derivatives": ("VEHICLE.yaml", "--timing realizable|paper", "--format png,pdf,svg", "--out DIR"),
        "rank": ("--scheme bias|sccpfm|bobweight|all", "--rtol FRACTION"),
        "fly": ("MISSION.yaml", "--format csv|parquet,png,pdf,svg"),
        "sweep": ("SWEEP.yaml", "--workers N", "--dask tcp://HOST:PORT"),
        "optimize": ("OPTIMIZE.yaml", "--workers N"),
        "validate": ("FILE.yaml", "--kind vehicle|mission|sweep|optimize"),
    }.get(command, ("--install-completion", "--show-completion"))
    for w in wanted:
        assert w in text, w


def test_shell_completion_script_and_protocol(monkeypatch):
    import typer.completion

    # typer takes the shell from the process tree (shellingham), which a test run in the
    # background does not have: say it is bash
    monkeypatch.setattr(typer.completion, "_get_shell_name", lambda: "bash")
    res = runner.invoke(app, ["--show-completion", "bash"], prog_name="flapcli")
    assert res.exit_code == 0, (res.output, repr(res.exception))
    assert "complete -o default -F _flapcli_completion flapcli" in res.stdout
    env = {**os.environ, "_FLAPCLI_COMPLETE": "complete_bash", "COMP_WORDS": "flapcli fl", "COMP_CWORD": "1"}
    out = subprocess.run(
        [sys.executable, "-c", "from flapcli.cli import app; app(prog_name='flapcli')"],
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert out.stdout.split() == ["fly"]


def test_every_command_writes_its_figures_in_every_format_asked(tmp_path):
    for args, names in (
        (["derivatives"], ["B_A1"]),
        (["rank"], ["singular_values"]),
        (["fly", str(CONFIGS / "open_loop_hover.yaml")], ["trajectory", "controls", "wing_forces"]),
    ):
        out = tmp_path / args[0]
        res = runner.invoke(app, [*args, "--out", str(out), "--format", "png,pdf,svg"])
        assert res.exit_code == 0, res.output
        for n in names:
            assert (out / f"{n}.png").read_bytes()[:4] == b"\x89PNG"
            assert (out / f"{n}.pdf").read_bytes()[:4] == b"%PDF"
            assert b"<svg" in (out / f"{n}.svg").read_bytes()[:2000]
    res = runner.invoke(app, ["rank", "--format", "png,jpg", "--out", str(tmp_path / "bad")])
    assert res.exit_code == 2 and "--format" in res.stderr and "'jpg'" in res.stderr
    assert not (tmp_path / "bad").exists()
