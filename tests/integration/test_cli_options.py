"""Bad command-line options and output folders: each exits 2 with one clear line naming the
option (or folder) and writes nothing."""

import os
import time
from pathlib import Path

import pytest
from typer.testing import CliRunner

from flapcli.cli import app

CORPUS = Path(__file__).resolve().parents[1] / "corpus"
runner = CliRunner()


@pytest.fixture
def files(tmp_path):
    """A vehicle, a short mission and a small sweep in one folder."""
    (tmp_path / "v.yaml").write_text((CORPUS / "vehicle_ok.yaml").read_text())
    (tmp_path / "m.yaml").write_text("vehicle: v.yaml\nduration: 0.05 s\n")
    (tmp_path / "s.yaml").write_text(
        "vehicle: v.yaml\nparameters: {mass: {values: [80 mg, 90 mg]}}\nmetrics: [derivatives]\n"
    )
    (tmp_path / "o.yaml").write_text(
        "vehicle: v.yaml\nvariables: {wing.length: {low: 10 mm, high: 20 mm}}\n"
        "objective: {minimize: hover_power_W}\n"
    )
    return tmp_path


def _snapshot(folder: Path) -> dict:
    return {
        str(p.relative_to(folder)): (p.stat().st_size, p.stat().st_mtime_ns)
        for p in folder.rglob("*")
        if not p.is_symlink()
    }


def _one_line(res, *subs: str) -> str:
    assert res.exit_code == 2, res.output
    assert "Traceback" not in res.output
    assert res.stdout == ""
    lines = res.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), res.stderr
    for sub in subs:
        assert sub in lines[0], (sub, lines[0])
    return lines[0]


@pytest.mark.parametrize("command", ["sweep", "optimize"])
@pytest.mark.parametrize("workers", ["0", "-1", "99999999999999999999", "10000"])
def test_workers_out_of_range_are_refused_at_once(files, command, workers):
    before = _snapshot(files)
    t0 = time.time()
    f = files / ("s.yaml" if command == "sweep" else "o.yaml")
    res = runner.invoke(app, [command, str(f), "--workers", workers, "--out", str(files / "o")])
    _one_line(res, "--workers", "must lie between 1 and")
    assert time.time() - t0 < 10  # refused before any process is started
    assert _snapshot(files) == before


def test_dask_address_that_is_not_a_url(files):
    res = runner.invoke(
        app, ["sweep", str(files / "s.yaml"), "--dask", "not a url", "--out", str(files / "o")]
    )
    _one_line(res, "--dask", "not a scheduler address")
    assert not (files / "o").exists()


def _short_connect_bound(monkeypatch) -> None:
    """The connect bound at 1 s instead of 8: these tests are about the one line and the folder
    never made, which are the same whatever the bound; at 8 s each sat idle for 8-11 s."""
    from flapcli.study import executors

    monkeypatch.setattr(executors, "DASK_CONNECT_TIMEOUT_S", 1.0)


def test_dask_scheduler_that_is_not_there_fails_fast_and_writes_nothing(files, monkeypatch):
    """A closed port: one line within the connect bound, and no run folder (the scheduler was
    once connected after the folder had been made)."""
    _short_connect_bound(monkeypatch)
    t0 = time.time()
    res = runner.invoke(
        app, ["sweep", str(files / "s.yaml"), "--dask", "tcp://127.0.0.1:9", "--out", str(files / "o")]
    )
    elapsed = time.time() - t0
    _one_line(res, "--dask", "cannot reach a scheduler at tcp://127.0.0.1:9")
    assert not (files / "o").exists()
    print(f"closed port refused in {elapsed:.1f} s")  # measured; the outcome is what is asserted


@pytest.mark.parametrize(
    "args, subs",
    [
        (["derivatives", "--timing", "nope"], ("--timing", "'nope'")),
        (["rank", "--timing", "nope"], ("--timing", "'nope'")),
        (["rank", "--scheme", "nope"], ("--scheme", "'nope'")),
        (["rank", "--rtol", "2"], ("--rtol", "(0, 1)")),
        (["rank", "--rtol", "0"], ("--rtol", "(0, 1)")),
        (["rank", "--rtol", "nan"], ("--rtol", "(0, 1)")),
        (["validate", "--kind", "nope", "x.yaml"], ("--kind", "'nope'")),
    ],
)
def test_bad_option_values(files, args, subs):
    res = runner.invoke(app, [*args, "--out", str(files / "o")] if args[0] != "validate" else args)
    _one_line(res, *subs)
    assert not (files / "o").exists()


def test_resume_needs_out(files):
    res = runner.invoke(app, ["sweep", str(files / "s.yaml"), "--resume"])
    _one_line(res, "--resume", "needs --out")
    assert not (files / "reports").exists()


@pytest.mark.parametrize(
    "command, given, wanted, takes",
    [
        ("fly", "v.yaml", "mission", "derivatives / rank"),
        ("sweep", "v.yaml", "sweep", "derivatives / rank"),
        ("derivatives", "m.yaml", "vehicle", "fly"),
        ("rank", "s.yaml", "vehicle", "sweep"),
        ("sweep", "m.yaml", "sweep", "fly"),
        ("fly", "s.yaml", "mission", "sweep"),
        ("optimize", "v.yaml", "optimisation", "derivatives / rank"),
        ("optimize", "m.yaml", "optimisation", "fly"),
        ("derivatives", "o.yaml", "vehicle", "optimize"),
        ("fly", "o.yaml", "mission", "optimize"),
    ],
)
def test_a_file_of_another_kind_says_which_command_takes_it(files, command, given, wanted, takes):
    res = runner.invoke(app, [command, str(files / given), "--out", str(files / "o")])
    article = "an" if wanted[0] in "aeiou" else "a"
    line = _one_line(res, given, f"needs {article} {wanted} file", f"flapcli {takes} takes this one")
    assert "this is a" in line
    assert not (files / "o").exists()


# --------------------------------------------------------------------------- --out
def _refused_out(files, out, *subs, command=("fly", "m.yaml"), extra=()):
    before = _snapshot(files)
    res = runner.invoke(app, [command[0], str(files / command[1]), "--out", str(out), *extra])
    _one_line(res, *subs)
    assert _snapshot(files) == before


def test_out_is_a_file(files):
    (files / "taken").write_text("mine\n")
    _refused_out(files, files / "taken", "exists and is not a folder")
    assert (files / "taken").read_text() == "mine\n"


def test_out_under_a_file(files):
    (files / "taken").write_text("mine\n")
    _refused_out(files, files / "taken" / "sub", "cannot create the folder")


@pytest.mark.skipif(not Path("/proc/self").is_dir(), reason="needs /proc")
@pytest.mark.parametrize("out", ["/proc/self/flapcli-out", "/proc/self"])
def test_out_in_proc(files, out):
    _refused_out(files, Path(out), out)


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into a read-only folder")
def test_out_in_a_read_only_folder(files):
    ro = files / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    try:
        _refused_out(files, ro / "out", "cannot create the folder", "not writable")
        assert list(ro.iterdir()) == []
    finally:
        ro.chmod(0o755)


@pytest.mark.parametrize("resume", [False, True])
def test_out_holding_a_users_results_csv(files, resume):
    own = files / "mine"
    own.mkdir()
    (own / "results.csv").write_text("my,own\n1,2\n")
    extra = ("--resume",) if resume else ()
    _refused_out(files, own, "not a flapcli run", command=("sweep", "s.yaml"), extra=extra)
    assert [p.name for p in own.iterdir()] == ["results.csv"]
    assert (own / "results.csv").read_text() == "my,own\n1,2\n"


@pytest.mark.parametrize("target", ["folder", "nowhere"])
def test_out_is_a_symlink(files, target):
    if target == "folder":
        (files / "real").mkdir()
    os.symlink(files / ("real" if target == "folder" else "nowhere"), files / "link")
    _refused_out(files, files / "link", "is a symlink")
    assert not (files / "nowhere").exists()


def test_out_holding_another_commands_run(files):
    run = files / "flight"
    res = runner.invoke(app, ["fly", str(files / "m.yaml"), "--out", str(run), "--format", "none"])
    assert res.exit_code == 0, res.output
    for command, extra in (
        (("sweep", "s.yaml"), ("--resume",)),
        (("sweep", "s.yaml"), ("--force",)),
        (("optimize", "o.yaml"), ("--force",)),
    ):
        _refused_out(files, run, "holds a 'flapcli fly' run", command=command, extra=extra)
    res = runner.invoke(app, ["derivatives", str(files / "v.yaml"), "--out", str(run), "--force"])
    _one_line(res, "holds a 'flapcli fly' run")
    before = _snapshot(files)
    res = runner.invoke(app, ["fly", str(files / "m.yaml"), "--out", str(run)])
    _one_line(res, "use --force")
    assert _snapshot(files) == before


def test_force_after_a_killed_sweep_starts_results_csv_anew(files):
    """A sweep killed midway leaves a manifest listing no files; --force once kept its
    results.csv and appended the new rows to it (every design twice), or with a stale header
    crashed (exit 70)."""
    import json

    out = files / "sweep"
    assert (
        runner.invoke(app, ["sweep", str(files / "s.yaml"), "--out", str(out), "--workers", "1"]).exit_code
        == 0
    )
    man = json.loads((out / "manifest.json").read_text())
    man.update(files=[], status="running", partial=True)  # as a SIGKILL leaves it
    (out / "manifest.json").write_text(json.dumps(man))
    for stale in ("", "garbage\n"):
        if stale:
            (out / "results.csv").write_text(stale)
        res = runner.invoke(
            app, ["sweep", str(files / "s.yaml"), "--out", str(out), "--workers", "1", "--force"]
        )
        assert res.exit_code == 0, res.output
        rows = (out / "results.csv").read_text().splitlines()
        assert len(rows) == 3 and rows[0].startswith("design_index,"), rows


def test_dask_address_of_a_server_that_is_not_dask_fails_in_seconds(files, monkeypatch):
    """An HTTP server accepts the connection and answers something else: Client() once waited
    for the handshake forever (a hang); now one line within the connect bound, nothing written."""
    import http.server
    import threading

    _short_connect_bound(monkeypatch)

    class Quiet(http.server.BaseHTTPRequestHandler):
        def log_message(self, *args):
            pass

    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), Quiet)
    server.daemon_threads = True  # a handler stuck on Dask's bytes must not block shutdown
    threading.Thread(target=server.serve_forever, daemon=True).start()
    try:
        t0 = time.time()
        address = f"tcp://127.0.0.1:{server.server_address[1]}"
        res = runner.invoke(
            app, ["sweep", str(files / "s.yaml"), "--dask", address, "--out", str(files / "o")]
        )
        elapsed = time.time() - t0
    finally:
        server.shutdown()
        server.server_close()
    _one_line(res, "--dask", address)
    assert not (files / "o").exists()
    assert elapsed < 60, elapsed  # the bound is 1 + 3 s here; a hang fails here instead of blocking CI


def _coerced(param, runtime, ctx, value):
    """What ``runtime`` makes of ``value`` for ``param``: ("value", it) or ("error", message)."""
    from typer._click.exceptions import ClickException

    try:
        return "value", runtime._coerce_value(value, param=param, ctx=ctx)
    except ClickException as exc:
        return "error", exc.format_message()
    except Exception as exc:  # noqa: BLE001 - (a parser given what the command line never gives)
        return "raised", type(exc).__name__


def test_quick_coercion_gives_what_typers_adapters_give(tmp_path):
    """flapcli's commands coerce their values without pydantic where no conversion is needed
    (:func:`flapcli.cli_support.coercion_without_pydantic`): for every parameter of every
    command and values of every kind (the default, empty, numbers in and out of bounds, text,
    a path that exists and one that does not), the value or the error is the adapter's."""
    import typer
    from typer import _click, _coercion

    group = typer.main.get_command(app)
    (tmp_path / "here.yaml").write_text("x: 1\n")
    values = ["", " ", "0", "3", "-1", "2.5", "1e3", "nan", "abc", "here.yaml", "-"]
    values.append(str(tmp_path / "nope.yaml"))
    values += [-1.0, 0.0, 2.5, 3, -2, True, tmp_path / "here.yaml"]  # (values of other types, as a default)
    checked = 0
    old = os.getcwd()
    os.chdir(tmp_path)
    try:
        for name, command in [("", group), *group.commands.items()]:
            ctx = _click.Context(command, info_name=name or "flapcli")
            for param in command.params:
                descriptor = getattr(param, "type_descriptor", None)
                if descriptor is None:
                    continue
                quick = typer.core.build_runtime_param(descriptor)
                full = _coercion.build_runtime_param(descriptor)
                assert quick is not full and type(quick) is not type(full)  # the quick route is on
                for value in [param.default, *values]:
                    if value is None:
                        continue
                    got, want = (repr(_coerced(param, r, ctx, value)) for r in (quick, full))
                    assert got == want, (  # (repr: nan is nan)
                        name,
                        param.name,
                        value,
                    )
                    checked += 1
    finally:
        os.chdir(old)
    assert checked > 100
