"""Reliability (issue 22): children that import only flapcli's own code, --force that removes
only what flapcli wrote, workers that die with a killed parent.

The commands run as the ``flapcli`` console script a user runs, in a working folder holding
planted ``json.py``, ``numpy.py`` and ``matplotlib.py``: each writes a marker file when it is
imported, so any process that imports one (the command, a figure child, a pool worker) leaves
a marker. Fault tests synchronise on events (workers appearing, a file), never on sleeps.
"""

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from ..conftest import CONFIGS, wait_for

FLAPCLI = str(Path(sys.executable).parent / "flapcli")
PLANTED = ("json", "numpy", "matplotlib")


#: Standard-library modules multiprocessing's bootstrap imports (before it sets the parent's
#: sys.path): on Python 3.10, which has no safe-path mode, a spawned worker imported them from
#: the working folder until the children started isolated (-I)
BOOTSTRAP = ("pickle", "socket", "selectors")


def _plant(folder: Path, names: tuple = PLANTED) -> Path:
    """Planted modules in ``folder``: importing one writes ``folder/MARK_<name>`` and fails."""
    for name in names:
        (folder / f"{name}.py").write_text(
            f"open({str(folder / ('MARK_' + name))!r}, 'w').write('imported')\n"
            f"raise SystemExit('the planted {name}.py ran')\n"
        )
    (folder / "veh.yaml").write_text((CONFIGS / "paper_vehicle.yaml").read_text())
    return folder


def _marks(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.glob("MARK_*"))


def _env(**extra) -> dict:
    env = {k: v for k, v in os.environ.items() if k != "PYTHONSAFEPATH"}
    env.pop("FLAPCLI_FIGURE_PROCESSES", None)  # the figure children start
    env.update(extra)
    return env


def _run(cwd: Path, *args, **env) -> subprocess.CompletedProcess:
    return subprocess.run(
        [FLAPCLI, *args], cwd=cwd, capture_output=True, text=True, env=_env(**env), timeout=600
    )


@pytest.mark.slow
def test_fly_with_planted_modules_runs_none_of_them(tmp_path):
    """The figure children (two, each drawing its share) import nothing from the folder."""
    _plant(tmp_path)
    (tmp_path / "m.yaml").write_text(
        "vehicle: veh.yaml\nduration: 0.2 s\nwaypoints:\n  - {time: 0 s, position: [0, 0, 0]}\n"
        "simulation: {model: truth, blade_elements: 6, steps_per_cycle: 24}\n"
    )
    res = _run(tmp_path, "fly", "m.yaml", "--out", "o", FLAPCLI_FIGURE_PROCESSES="2")
    assert res.returncode == 0, res.stderr
    assert (tmp_path / "o" / "trajectory.png").exists()
    assert _marks(tmp_path) == []


@pytest.mark.slow
def test_sweep_pool_with_planted_modules_runs_none_of_them(tmp_path):
    """Flown metrics run in spawned workers (a fresh interpreter each), which import nothing
    from the folder, not even in multiprocessing's bootstrap, on every supported Python."""
    _plant(tmp_path, PLANTED + BOOTSTRAP)
    (tmp_path / "hover.yaml").write_text(
        "vehicle: veh.yaml\nduration: 0.05 s\nwaypoints:\n  - {time: 0 s, position: [0, 0, 0]}\n"
        "simulation: {model: averaged}\n"
    )
    (tmp_path / "s.yaml").write_text(
        "vehicle: veh.yaml\ndesign: grid\nparameters:\n  mass: {values: [85 mg, 90 mg, 95 mg, 99 mg]}\n"
        "metrics: [{fly: hover.yaml}]\n"
    )
    res = _run(tmp_path, "sweep", "s.yaml", "--out", "o", "--workers", "2")
    assert res.returncode == 0, res.stderr
    assert _marks(tmp_path) == []


def test_sweep_on_dask_and_optimize_with_planted_modules_run_none_of_them(tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    _plant(tmp_path)
    (tmp_path / "s.yaml").write_text(
        "vehicle: veh.yaml\ndesign: grid\nparameters:\n  mass: {values: [85 mg, 90 mg]}\n"
    )
    opt = (CONFIGS / "min_power.yaml").read_text().replace("paper_vehicle", "veh")
    (tmp_path / "opt.yaml").write_text(opt)
    with distributed.LocalCluster(  # threads in this process, reached over TCP
        n_workers=1, threads_per_worker=1, processes=False, protocol="tcp", dashboard_address=":0"
    ) as cluster:
        res = _run(tmp_path, "sweep", "s.yaml", "--out", "d", "--dask", cluster.scheduler_address)
    assert res.returncode == 0, res.stderr
    res = _run(tmp_path, "optimize", "opt.yaml", "--out", "opt", "--workers", "2")
    assert res.returncode == 0, res.stderr
    assert _marks(tmp_path) == []


def test_python_m_flapcli_in_a_planted_folder_runs_none_of_them(tmp_path):
    _plant(tmp_path)
    res = subprocess.run(
        [sys.executable, "-m", "flapcli", "derivatives", "--out", "d"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        env=_env(),
        timeout=600,
    )
    assert res.returncode == 0, res.stderr
    assert _marks(tmp_path) == []


def test_the_figure_worker_run_by_hand_refuses_in_one_line(tmp_path):
    for argv in ([], ["x"], ["1", "a", "b"]):
        res = subprocess.run(
            [sys.executable, "-m", "flapcli.report.figure_worker", *argv],
            capture_output=True,
            text=True,
            cwd=tmp_path,
            input="",
        )
        assert res.returncode == 2, res.stderr
        assert len(res.stderr.splitlines()) == 1 and "internal to flapcli" in res.stderr


# --------------------------------------------------------------------------- --force
@pytest.fixture(scope="module")
def derivatives_run(tmp_path_factory) -> Path:
    """``flapcli derivatives --out run`` run once for the module: a finished folder that no
    test changes (each works on its own copy, :func:`_derivatives_run`)."""
    from typer.testing import CliRunner

    from flapcli.cli import app

    out = tmp_path_factory.mktemp("derivatives") / "run"
    assert CliRunner().invoke(app, ["derivatives", "--out", str(out)]).exit_code == 0
    return out


def _derivatives_run(tmp_path, done: Path) -> Path:
    """This test's own copy of the finished derivatives run, as if it had run it there."""
    out = tmp_path / "run"
    shutil.copytree(done, out)
    return out


def _forge(out: Path, *names) -> None:
    man = json.loads((out / "manifest.json").read_text())
    man["files"] = [*man["files"], *names]
    (out / "manifest.json").write_text(json.dumps(man))


def _force(out: Path):
    from typer.testing import CliRunner

    from flapcli.cli import app

    return CliRunner().invoke(app, ["derivatives", "--out", str(out), "--force"])


@pytest.mark.parametrize("kind", ["foreign", "parent", "absolute", "nested", "symlink", "folder"])
def test_force_never_removes_what_flapcli_did_not_write(tmp_path, derivatives_run, kind):
    out = _derivatives_run(tmp_path, derivatives_run)
    victim = tmp_path / "thesis.tex"
    victim.write_text("three years of work")
    before = sorted(p.name for p in out.iterdir())
    if kind == "foreign":
        (out / "thesis.tex").write_text("chapter 1")
        victim = out / "thesis.tex"
        _forge(out, "thesis.tex")
    elif kind == "parent":
        _forge(out, "../thesis.tex")
    elif kind == "absolute":
        _forge(out, str(victim))
    elif kind == "nested":
        (out / "sub").mkdir()
        (out / "sub" / "summary.json").write_text("{}")
        victim = out / "sub" / "summary.json"
        _forge(out, "sub/summary.json")
    elif kind == "symlink":  # a name flapcli writes, but a link to the user's file
        (out / "stability.csv").symlink_to(victim)
        _forge(out, "stability.csv")
    else:
        (out / "stability.csv").mkdir()
        (out / "stability.csv" / "keep").write_text("x")
        victim = out / "stability.csv" / "keep"
        _forge(out, "stability.csv")
    now = sorted(p.name for p in out.iterdir())
    res = _force(out)
    assert res.exit_code == 2, res.output
    assert len(res.stderr.strip().splitlines()) == 1 and "refusing --force" in res.stderr
    assert victim.exists()
    assert sorted(p.name for p in out.iterdir()) == now  # nothing removed
    assert set(before) <= set(now)


def test_force_removes_the_run_s_own_files_and_its_temporaries(tmp_path, derivatives_run):
    out = _derivatives_run(tmp_path, derivatives_run)
    (out / ".summary.json.abc123_x.tmp").write_text("killed mid-rename")
    (out / "notes.txt.tmp").write_text("the user's")  # looks temporary, but not flapcli's
    (out / "B_A1.png").unlink()  # listed, gone: fine
    res = _force(out)
    assert res.exit_code == 0, res.output
    names = {p.name for p in out.iterdir()}
    assert ".summary.json.abc123_x.tmp" not in names and "notes.txt.tmp" in names
    assert {"derivatives.csv", "summary.json", "B_A1.png", "manifest.json"} <= names


def test_every_file_a_command_writes_is_one_force_may_remove():
    """The output registry knows each documented file (a new output must be added there)."""
    from flapcli.report.columns import COMMAND_FILES, written_by

    for cmd, files in COMMAND_FILES.items():
        for f in files:
            assert written_by("derivatives" if cmd == "*" else cmd, f), (cmd, f)
    assert not written_by("derivatives", "thesis.tex") and not written_by("rank", "derivatives.csv")


# --------------------------------------------------------------------------- one line, exit 2
def _base_value(v, path: str) -> float:
    """The vehicle's value at a sweep path (a left side the vehicle mirrors: the right's; a
    centre of mass at the origin: 0)."""
    head, _, tail = path.partition(".")
    mirror = {"wing_left": "wing", "wing_root_left": "wing_root"}
    obj = getattr(v, head)
    if obj is None and head in mirror:
        obj = getattr(v, mirror[head])
    if obj is None:
        return 0.0
    if tail in ("x", "y", "z"):
        return float(obj["xyz".index(tail)])
    return float(getattr(obj, tail) if tail else obj)


def test_every_sweepable_path_works_in_a_sweep():
    """Each path the sweep registry offers evaluates (body.height and scaling.moment raised
    AttributeError: their specs have no cross-field checks): the paper's value and a 2 %
    change, each an ok or invalid row, never an exception."""
    import math

    from flapcli.study.parameters import sweepable_parameters
    from flapcli.study.specs import ParameterSpec, SweepSpec
    from flapcli.study.sweep import run_sweep
    from flapcli.vehicle import paper_vehicle

    base = paper_vehicle()
    for path in sweepable_parameters():
        v0 = _base_value(base, path)
        values = (v0, v0 * 1.02) if math.isfinite(v0) and v0 != 0 else (0.0, 1e-4)
        spec = SweepSpec("t", base, (ParameterSpec(path, values=values),), design="grid")
        df = run_sweep(spec).table
        assert len(df) == 2 and set(df["status"]) <= {"ok", "invalid"}, path


def _invoke(args, **env):
    from typer.testing import CliRunner

    from flapcli.cli import app

    return CliRunner().invoke(app, args, env=env or None)


def _one_line(res, code: int, *words) -> None:
    assert res.exit_code == code, res.output
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in res.output, res.stderr
    for w in words:
        assert w in lines[0], lines[0]


def _sweep_file(tmp_path) -> Path:
    (tmp_path / "veh.yaml").write_text((CONFIGS / "paper_vehicle.yaml").read_text())
    f = tmp_path / "s.yaml"
    f.write_text("vehicle: veh.yaml\ndesign: grid\nparameters:\n  mass: {values: [85 mg, 90 mg]}\n")
    return f


@pytest.mark.parametrize(
    "address, words",
    [
        ("tls://127.0.0.1:8786", ("--dask", "tls://", "certificates")),
        ("ucx://127.0.0.1:8786", ("--dask", "'ucx'", "not supported")),
        ("inproc://127.0.0.1/1/1", ("--dask", "inproc://", "same process")),
        ("tcp:/oops", ("--dask", "not a scheduler address")),
    ],
)
def test_dask_schemes_work_or_are_refused_by_name(tmp_path, address, words):
    res = _invoke(["sweep", str(_sweep_file(tmp_path)), "--out", str(tmp_path / "o"), "--dask", address])
    _one_line(res, 2, *words)
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("value", ["²", "٣", "-1", "6", "2.0", "1e1", "x"])
def test_figure_processes_variable_is_input(tmp_path, value):
    res = _invoke(
        ["fly", str(CONFIGS / "hover_short.yaml"), "--out", str(tmp_path / "o")],
        FLAPCLI_FIGURE_PROCESSES=value,
    )
    _one_line(res, 2, "FLAPCLI_FIGURE_PROCESSES")


@pytest.mark.parametrize(
    "args, words",
    [
        (["--resume", "--force"], ("--resume", "--force")),
        (["--workers", "2", "--dask", "tcp://127.0.0.1:1"], ("--workers", "--dask")),
    ],
)
def test_contradictory_sweep_options_are_refused_naming_both(tmp_path, args, words):
    res = _invoke(["sweep", str(_sweep_file(tmp_path)), "--out", str(tmp_path / "o"), *args])
    _one_line(res, 2, *words)


def test_an_empty_out_is_refused_naming_out(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    res = _invoke(["derivatives", "--out", ""])
    assert res.exit_code == 2 and "--out" in res.output and "empty" in res.output
    assert list(tmp_path.iterdir()) == []


def test_an_invalid_mplbackend_does_not_stop_the_figures(tmp_path):
    res = _run(tmp_path, "derivatives", "--out", "d", MPLBACKEND="no-such-backend")
    assert res.returncode == 0, res.stderr
    assert (tmp_path / "d" / "B_A1.png").exists()


def test_a_library_that_fails_to_import_is_named_in_one_line(tmp_path):
    """A broken pyarrow (pandas imports it, expecting only ImportError) is the installation's
    fault: one line naming it, exit 2, not an internal error."""
    broken = tmp_path / "site" / "pyarrow"
    broken.mkdir(parents=True)
    (broken / "__init__.py").write_text("raise RuntimeError('undefined symbol: arrow_foo')\n")
    f = _sweep_file(tmp_path)
    res = _run(tmp_path, "sweep", str(f), "--out", "o", "--workers", "1", PYTHONPATH=str(broken.parent))
    assert res.returncode == 2, res.stderr
    lines = res.stderr.strip().splitlines()
    assert "'pyarrow' fails to import" in lines[-1] and "internal error" not in res.stderr


# --------------------------------------------------------------------------- crash-only workers
def _children(pid: int) -> list[int]:
    try:
        text = Path(f"/proc/{pid}/task/{pid}/children").read_text()
    except OSError:
        return []
    return [int(p) for p in text.split()]


def _alive(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().split(")")[1].split()[0] not in ("Z", "X")
    except OSError:
        return False


def _kill_when_workers_run(args, cwd: Path) -> list[int]:
    """Start ``flapcli args``, SIGKILL it once two workers run; return the workers' ids, which
    must all be gone within 5 s of the kill (every child, the resource tracker included)."""
    if not Path("/proc/self/task").exists():
        pytest.skip("needs /proc to see the workers")
    proc = subprocess.Popen([FLAPCLI, *args], cwd=cwd, env=_env(), stderr=subprocess.PIPE)
    try:
        wait_for(lambda: len(_children(proc.pid)) >= 2, 300, "two workers")
        workers = _children(proc.pid)
        proc.send_signal(signal.SIGKILL)
        proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    killed = time.monotonic()
    wait_for(lambda: not any(_alive(p) for p in workers), 5.0, "the workers to die with their parent")
    assert time.monotonic() - killed < 5.0
    return workers


@pytest.mark.slow
@pytest.mark.parametrize("metrics", ["flown", "closed-form"])
def test_sigkill_of_a_sweep_with_two_workers_leaves_none_and_resume_runs(tmp_path, metrics):
    """Flown metrics run in spawned workers, closed forms in forked ones (which inherit the
    parent's SIGTERM handler: the parent-death signal only set a stop flag there)."""
    _plant(tmp_path)
    (tmp_path / "hover.yaml").write_text(
        "vehicle: veh.yaml\nduration: 1 s\nwaypoints:\n  - {time: 0 s, position: [0, 0, 0]}\n"
        "simulation: {model: averaged}\n"
    )
    if metrics == "flown":
        body, n = "  mass: {start: 85 mg, stop: 95 mg, num: 6}\nmetrics: [{fly: hover.yaml}]\n", 6
    else:
        body = (
            "  mass: {start: 85 mg, stop: 95 mg, num: 100}\n"
            "  wing.length: {start: 14 mm, stop: 16 mm, num: 20}\n"
            "batch_size: 50\nmetrics: [derivatives, rank]\n"
        )
        n = 2000
    (tmp_path / "s.yaml").write_text("vehicle: veh.yaml\ndesign: grid\nparameters:\n" + body)
    _kill_when_workers_run(["sweep", "s.yaml", "--out", "o", "--workers", "2"], tmp_path)
    res = _run(tmp_path, "sweep", "s.yaml", "--out", "o", "--workers", "2", "--resume")
    assert res.returncode == 0, res.stderr  # the folder's lock went with the workers
    lines = (tmp_path / "o" / "results.csv").read_text().splitlines()
    assert len(lines) == 1 + n
    assert json.loads((tmp_path / "o" / "manifest.json").read_text())["status"] == "complete"


@pytest.mark.slow
def test_sigkill_of_an_optimisation_with_two_workers_leaves_none_and_force_runs(tmp_path):
    _plant(tmp_path)
    opt = (CONFIGS / "min_power.yaml").read_text().replace("paper_vehicle", "veh")
    (tmp_path / "de.yaml").write_text(opt.replace("method: auto", "method: differential_evolution"))
    _kill_when_workers_run(["optimize", "de.yaml", "--out", "o", "--workers", "2"], tmp_path)
    res = _run(tmp_path, "optimize", "de.yaml", "--out", "o", "--workers", "2", "--force")
    assert res.returncode == 0, res.stderr
    assert json.loads((tmp_path / "o" / "manifest.json").read_text())["status"] == "complete"


@pytest.mark.slow
@pytest.mark.parametrize("signals", [2, 3])
def test_a_second_signal_while_stopping_exits_130_quietly(tmp_path, signals):
    (tmp_path / "veh.yaml").write_text((CONFIGS / "paper_vehicle.yaml").read_text())
    (tmp_path / "long.yaml").write_text(
        "vehicle: veh.yaml\nduration: 600 s\ncontroller: {type: open_loop}\nsimulation: {model: averaged}\n"
    )
    out = tmp_path / "o"
    proc = subprocess.Popen(
        [FLAPCLI, "fly", "long.yaml", "--out", str(out)],
        cwd=tmp_path,
        env=_env(),
        stderr=subprocess.PIPE,
        text=True,
    )

    def flying():
        try:
            return json.loads((out / "manifest.json").read_text()).get("stage") == "flying"
        except (OSError, ValueError):
            return False

    try:
        wait_for(flying, 300, "the flight")
        for _ in range(signals):  # back to back: the later ones land while the run stops
            proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, err
    assert "Traceback" not in err and "KeyboardInterrupt" not in err


# --------------------------------------------------------------------------- full disk
@pytest.mark.parametrize("full_from", ["summary.json", "convergence.png", "columns.json"])
def test_a_full_disk_while_an_optimisation_is_written_leaves_no_output_unmarked(
    tmp_path, monkeypatch, full_from
):
    """From the write of ``full_from`` on, every write fails with ENOSPC, the manifest's too:
    the outputs already written are removed (they freed their space), so that none of them
    is left beside a manifest that does not say the run failed."""
    import errno

    import flapcli.report.io as io

    real = io.atomic_write_bytes
    full = []

    def disk(path, data):
        if Path(path).name == full_from:
            full.append(True)
        if full:
            raise io.OutputError(f"{path}: cannot write ({os.strerror(errno.ENOSPC)})")
        return real(path, data)

    monkeypatch.setattr(io, "atomic_write_bytes", disk)
    (tmp_path / "veh.yaml").write_text((CONFIGS / "paper_vehicle.yaml").read_text())
    f = tmp_path / "opt.yaml"
    f.write_text((CONFIGS / "min_power.yaml").read_text().replace("paper_vehicle", "veh"))
    out = tmp_path / "o"
    res = _invoke(["optimize", str(f), "--out", str(out)])
    _one_line(res, 2, "No space left")
    assert full
    man = json.loads((out / "manifest.json").read_text())
    left = sorted(p.name for p in out.iterdir() if not p.name.startswith(".") and p.name != "manifest.json")
    assert man["partial"] is True and man["status"] != "complete"
    assert left == [], left  # nothing that looks like a finished result


# --------------------------------------------------------------------------- --resume reads safely
@pytest.fixture(scope="module")
def finished_sweep(tmp_path_factory):
    """:func:`_sweep_file`'s sweep run once to the end: its file and its finished folder, which
    no test changes (each copies it)."""
    tmp = tmp_path_factory.mktemp("sweep")
    f = _sweep_file(tmp)
    assert _invoke(["sweep", str(f), "--out", str(tmp / "done"), "--workers", "1"]).exit_code == 0
    return f, tmp / "done"


@pytest.mark.parametrize("damage", ["fifo", "sparse-3GB", "nul-line", "nul-no-newline", "symlink"])
def test_resume_refuses_a_results_file_it_cannot_trust_without_reading_it_whole(
    tmp_path, finished_sweep, damage
):
    """A FIFO hung the resume, 3 GB of NUL bytes were read whole and then truncated to nothing:
    each is refused in one line naming the file, and left as it was."""
    f, done = finished_sweep
    out = tmp_path / "o"
    shutil.copytree(done, out)  # this test's own finished run
    results = out / "results.csv"
    good = results.read_bytes()
    results.unlink()
    if damage == "fifo":
        os.mkfifo(results)
    elif damage == "sparse-3GB":
        with open(results, "wb") as fh:
            fh.truncate(3 * 10**9)  # a sparse file: no disk space used
    elif damage == "nul-line":
        results.write_bytes(good + b"\x00" * 100 + b"\n")
    elif damage == "nul-no-newline":
        results.write_bytes(b"\x00" * 100_000)
    else:
        (tmp_path / "elsewhere.csv").write_bytes(good)
        results.symlink_to(tmp_path / "elsewhere.csv")
    before = os.lstat(results)
    res = _invoke(["sweep", str(f), "--out", str(out), "--workers", "1", "--resume"])
    _one_line(res, 2, "results.csv", "refusing to resume")
    after = os.lstat(results)
    assert (after.st_size, after.st_mtime_ns, after.st_mode) == (
        before.st_size,
        before.st_mtime_ns,
        before.st_mode,
    )
