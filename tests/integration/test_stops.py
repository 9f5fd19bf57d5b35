"""Every stage honours a stop request (issue 22 item 8): the compiled flight loop comes back to
Python within a bounded number of steps (bit for bit as if it had not), the flights a controller
design makes for itself poll the run's stop request, and reading a results file for --resume
does too. Fault tests synchronise on events (the manifest's stage), never on sleeps."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from flapcli import sim
from flapcli.control.open_loop import OpenLoop
from flapcli.errors import StopFlag, stop_requested, stop_requests
from flapcli.sim import InitialConditions, SimulationSettings, simulate
from flapcli.vehicle import paper_vehicle

from ..conftest import CONFIGS, wait_for

FLAPCLI = str(Path(sys.executable).parent / "flapcli")


def _flight(monkeypatch, budget: int, should_stop=None, model="truth", duration=0.012, on_orbit=True):
    """A short open-loop flight whose compiled loop pauses every ``budget`` step-elements."""
    monkeypatch.setattr(sim, "PAUSE_STEP_ELEMENTS", budget)
    v = paper_vehicle()
    st = SimulationSettings(model=model, blade_elements=6, steps_per_cycle=40)
    # a kick, so that every state component moves (a symmetric hover hides slips in y, roll, yaw)
    ini = InitialConditions(velocity=(0.01, -0.02, 0.005), rates=(0.3, -0.2, 0.4), on_orbit=on_orbit)
    w0 = paper_vehicle_omega()
    ctl = OpenLoop((w0,), (1.01 * w0,), delta_R=(0.02 * w0,), eta_L=(0.05,))
    return simulate(v, ctl, duration, ini, st, should_stop=should_stop)


def _signal_once(proc, ready, what, sig):
    """Once ``ready()`` holds (polled, see wait_for), send ``sig`` to ``proc`` and wait for it:
    its stderr and the seconds from the signal to its exit. ``proc`` is killed if anything
    fails on the way."""
    try:
        wait_for(ready, 300, what)
        sent = time.monotonic()
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=120)
        return err, time.monotonic() - sent
    finally:
        if proc.poll() is None:
            proc.kill()


@pytest.mark.parametrize("model", ["truth", "quasi_steady", "averaged"])
def test_a_paused_loop_flies_bit_for_bit_as_one_that_never_pauses(monkeypatch, model):
    """Pauses every 7 x 6 step-elements (7 steps: mid-segment, with a row waiting for its wrench)
    against none within a wingbeat: the same rows, the same cycles, to the last bit."""
    whole = _flight(monkeypatch, 10**9, model=model)
    paused = _flight(monkeypatch, 7 * 6, model=model)
    assert whole.status == paused.status == "ok"
    for a, b in zip(whole.history_columns().values(), paused.history_columns().values(), strict=True):
        assert np.array_equal(a, b, equal_nan=True)
    assert [c.mean_state.tolist() for c in whole.cycles if c.mean_state is not None] == [
        c.mean_state.tolist() for c in paused.cycles if c.mean_state is not None
    ]


def test_a_stop_request_ends_a_fine_flight_at_the_next_pause_not_the_next_wingbeat(monkeypatch):
    """Polled at every pause: with a pause every 5 steps the flight stops 5 steps in, long
    before the first wingbeat ends (40 steps), where the loop used to come back first."""
    polls = []

    def stop() -> bool:
        polls.append(True)
        return True

    res = _flight(monkeypatch, 5 * 6, should_stop=stop, on_orbit=False)  # no trial wingbeat first
    assert res.status == "interrupted" and polls
    wingbeat = 2 * np.pi / paper_vehicle_omega()
    assert 0 < res.simulated_time < wingbeat / 4


def test_a_flight_stopped_on_its_way_to_the_orbit_has_its_state_recorded(monkeypatch):
    """Stopped in the trial wingbeat that finds the periodic orbit (before the first row), the
    flight still has a history (its state then): the tracking summary of a stopped fine flight
    took the maximum of no rows (exit 70)."""
    res = _flight(monkeypatch, 5 * 6, should_stop=lambda: True)
    assert res.status == "interrupted" and res.t.size == 1 and res.states.shape == (1, 13)


def paper_vehicle_omega() -> float:
    from flapcli.averaging import hover_frequency

    return hover_frequency(paper_vehicle())


def test_flights_not_handed_a_stop_request_poll_the_open_one(monkeypatch):
    """The identification flights of a controller design are made without a should_stop: they
    poll the one the run opened (stop_requests)."""
    flag = StopFlag()
    assert not stop_requested()
    with stop_requests(flag):
        assert not stop_requested()
        flag.set(signal.SIGTERM)
        assert stop_requested()
        res = _flight(monkeypatch, 5 * 6)
    assert res.status == "interrupted"
    assert not stop_requested()  # closed with the run


def test_reading_a_results_file_for_resume_stops_on_request(tmp_path):
    from flapcli.report.sweep import ResultsCSV

    cols = ["design_index", "design_id", "mass", "status", "reason"]
    f = tmp_path / "results.csv"
    rows = [f"{i},id{i},9e-05,ok," for i in range(20_000)]
    f.write_text(",".join(cols) + "\n" + "\n".join(rows) + "\n")
    before = f.read_bytes()
    expected = {i: f"id{i}" for i in range(20_000)}
    assert len(ResultsCSV.done_designs(f, cols, expected)) == 20_000
    with pytest.raises(KeyboardInterrupt):
        ResultsCSV.done_designs(f, cols, expected, should_stop=lambda: True)
    assert f.read_bytes() == before


def _stage(out: Path) -> str | None:
    try:
        return json.loads((out / "manifest.json").read_text()).get("stage")
    except (OSError, ValueError):
        return None


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_a_signal_while_the_controller_is_designed_stops_the_run(tmp_path, sig):
    """4000 steps x 400 blade elements: the design's identification flights took minutes and
    the signal waited for them. Now the run stops at the loop's next pause: exit 130, the
    manifest says interrupted, nothing else written. The bound below is generous (a loaded
    machine, the compiled kernels loading): the run used to take 263 s here."""
    (tmp_path / "veh.yaml").write_text((CONFIGS / "paper_vehicle.yaml").read_text())
    (tmp_path / "fine.yaml").write_text(
        "vehicle: veh.yaml\nduration: 2 s\nwaypoints:\n  - {time: 0 s, position: [0, 0, 0]}\n"
        "controller: {type: wingbeat, allocation: hover}\n"
        "simulation: {model: truth, blade_elements: 400, steps_per_cycle: 4000}\n"
    )
    subprocess.run(  # compile (or load) the kernels first: a signal does not cut a compilation
        [sys.executable, "-c", "from flapcli.sim import warm_up; warm_up()"], check=True, timeout=600
    )
    out = tmp_path / "o"
    env = {k: v for k, v in os.environ.items() if k != "FLAPCLI_FIGURE_PROCESSES"}
    proc = subprocess.Popen(
        [FLAPCLI, "fly", "fine.yaml", "--out", "o", "--max-hours", "3"],
        cwd=tmp_path,
        env=env,
        stderr=subprocess.PIPE,
        text=True,
    )
    err, took = _signal_once(proc, lambda: _stage(out) == "designing the controller", "the design", sig)
    assert proc.returncode == 130, err
    assert "Traceback" not in err and err.strip().splitlines() == [
        "interrupted before the flight began; nothing flown (o)"
    ]
    assert took < 30, took
    man = json.loads((out / "manifest.json").read_text())
    assert man["status"] == "interrupted" and man["partial"] is True
    assert sorted(p.name for p in out.iterdir() if p.name != ".flapcli.lock") == [
        "columns.json",
        "manifest.json",
    ]


def test_sigterm_before_a_command_s_own_handler_is_a_ctrl_c():
    """While a command loads its files (before its stop handler), SIGTERM stops it as Ctrl-C
    does (exit 130, one line), instead of killing it by the signal."""
    code = (
        "import os, signal, sys\n"
        "from flapcli import cli\n"
        "sys.argv = ['flapcli', 'validate', 'x.yaml']\n"
        "import flapcli.config\n"
        "def load(*a, **k):\n"  # the file being read: the process signals itself meanwhile
        "    os.kill(os.getpid(), signal.SIGTERM)\n"
        "    raise AssertionError('not stopped')\n"
        "flapcli.config.validate_file = load\n"
        "cli.run()\n"
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert res.returncode == 130, res.stderr
    assert res.stderr.strip().splitlines()[-1] == "interrupted" and "Traceback" not in res.stderr


@pytest.mark.slow
def test_sigterm_while_a_sweep_designs_its_nominal_controller_stops_it(tmp_path):
    """fly_design: nominal designs once, before any design is flown: the signal stops that
    design (it waited for it), the manifest says interrupted and results.csv holds no row."""
    (tmp_path / "veh.yaml").write_text((CONFIGS / "paper_vehicle.yaml").read_text())
    (tmp_path / "fine.yaml").write_text(
        "vehicle: veh.yaml\nduration: 2 s\nwaypoints:\n  - {time: 0 s, position: [0, 0, 0]}\n"
        "controller: {type: wingbeat, allocation: hover}\n"
        "simulation: {model: truth, blade_elements: 400, steps_per_cycle: 4000}\n"
    )
    (tmp_path / "s.yaml").write_text(
        "vehicle: veh.yaml\ndesign: grid\nfly_design: nominal\nparameters:\n"
        "  mass: {values: [89 mg, 90 mg]}\nmetrics: [{fly: fine.yaml}]\n"
    )
    out = tmp_path / "o"
    proc = subprocess.Popen(
        [FLAPCLI, "sweep", "s.yaml", "--out", "o", "--workers", "1", "--max-hours", "100"],
        cwd=tmp_path,
        stderr=subprocess.PIPE,
        text=True,
    )

    def running() -> bool:
        try:
            return json.loads((out / "manifest.json").read_text()).get("status") == "running"
        except (OSError, ValueError):
            return False

    err, took = _signal_once(proc, running, "the sweep to start", signal.SIGTERM)
    assert proc.returncode == 130, err
    assert "Traceback" not in err and "0 of 2 designs" in err
    assert took < 30, took  # the design alone took minutes
    man = json.loads((out / "manifest.json").read_text())
    assert man["status"] == "interrupted" and man["partial"] is True
    assert len((out / "results.csv").read_text().splitlines()) == 1  # the header
