"""The executors sweeps and optimisations share: the same results wherever the tasks run, shared
objects sent once, and a stop (or an aborted optimisation) that terminates running workers.
Synchronised on files the tasks write, never on sleeps."""

import os
import time
from pathlib import Path

import pytest

from flapcli.errors import StopFlag
from flapcli.study.executors import FORK_FLIGHT_WORKERS, InProcess, LocalPool, executor, shared
from flapcli.study.optimize import Objective, OptimizeProblem, Variable
from flapcli.study.optimize.engine import _Engine


def _scaled(k, factor):
    return k * shared(factor)


def _pid(_k):
    return os.getpid()


def _block(folder: str, k: int):
    """Say this worker runs, then wait for ever (only terminating it ends the task)."""
    Path(folder, f"running-{k}-{os.getpid()}").write_text("")
    while True:
        time.sleep(0.05)


def _wait_for(predicate, what: str, timeout: float = 60.0):
    end = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > end:
            raise AssertionError(f"timed out waiting for {what}")
        time.sleep(0.02)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    try:  # a zombie is dead: its parent has not reaped it yet
        return Path(f"/proc/{pid}/stat").read_text().split()[2] != "Z"
    except OSError:
        return False


@pytest.mark.parametrize("make", [InProcess, lambda: LocalPool(2, spawn=False)], ids=["in-process", "pool"])
def test_map_and_run_give_every_result_with_the_shared_object(make):
    with make() as ex:
        factor = ex.share(3)
        assert ex.map(_scaled, [(k, factor) for k in range(7)]) == [3 * k for k in range(7)]
        seen = []
        assert ex.run(_scaled, [(k, factor) for k in range(7)], seen.append) is True
        assert sorted(seen) == [3 * k for k in range(7)]  # any order: as they finish


def test_a_stop_flag_falsy_until_set_stops_the_run():
    # the CLI's StopFlag is False until Ctrl-C or SIGTERM sets it: read by calling, not by truth
    flag = StopFlag()
    seen = []

    def on_result(r):
        seen.append(r)
        if len(seen) == 2:
            flag.set(2)

    assert InProcess().run(_scaled, [(k, 1) for k in range(5)], on_result, flag) is False
    assert seen == [0, 1]


def test_the_pool_runs_in_other_processes():
    with LocalPool(2, spawn=False) as ex:
        pids = set(ex.map(_pid, [(k,) for k in range(8)]))
    assert os.getpid() not in pids and 1 <= len(pids) <= 2


_KERNEL_LOADS = """
import json, os
from flapcli.sim import warm_up
from flapcli.study.executors import executor

def load_s(_k):
    return os.getpid(), warm_up()  # 0.0 once the process has the kernels loaded

if __name__ == "__main__":
    with executor(2, flies=True) as ex:
        print(json.dumps([os.getpid(), ex.map(load_s, [(k,) for k in range(6)])]))
"""


@pytest.mark.skipif(not FORK_FLIGHT_WORKERS, reason="flying workers are spawned off Linux")
def test_flying_workers_start_with_the_kernels_loaded_here(tmp_path):
    """Workers that fly are forked after this process loaded numba's kernels: none of them
    loads them again, not even for its first task (a spawned worker took seconds for it), and
    they keep them from task to task. In a process of its own: a test runner's threads (an
    xdist worker's) would have the workers spawned."""
    import json
    import subprocess
    import sys

    script = tmp_path / "loads.py"
    script.write_text(_KERNEL_LOADS)
    out = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    parent, got = json.loads(out.stdout.strip().splitlines()[-1])
    assert all(pid != parent for pid, _ in got)
    assert [s for _, s in got] == [0.0] * 6


def test_flying_workers_start_afresh_when_another_thread_runs():
    """A fork while another thread runs may deadlock the child: the workers are spawned."""
    import threading

    release = threading.Event()
    t = threading.Thread(target=release.wait, daemon=True)
    t.start()
    try:
        with executor(2, flies=True) as ex:
            assert sorted(ex.map(_scaled, [(k, 2) for k in range(3)])) == [0, 2, 4]
            assert ex.spawn
    finally:
        release.set()
        t.join()


def test_a_progress_bar_does_not_keep_flying_workers_from_forking():
    """rich's progress bar redraws from its own thread on a terminal: that thread alone does
    not make the workers spawn (an interactive sweep gets the warm workers too)."""
    import threading

    from rich.console import Console
    from rich.progress import Progress

    from flapcli.study.executors import _other_threads

    # threads an earlier test of this process left running (dask's, under pytest-xdist) count,
    # and are not the bar's: the bar adds none
    before = set(_other_threads())
    with open(os.devnull, "w") as sink, Progress(console=Console(force_terminal=True, file=sink)):
        assert any(type(t).__name__ == "_RefreshThread" for t in threading.enumerate())
        assert set(_other_threads()) <= before


def test_executor_picks_by_arguments():
    assert isinstance(executor(1), InProcess) and not isinstance(executor(1), LocalPool)
    assert isinstance(executor(2), LocalPool) and executor(3, spawn=True).spawn


def test_a_stop_terminates_the_running_workers(tmp_path):
    ex = LocalPool(2, spawn=False)
    running = lambda: sorted(tmp_path.glob("running-*"))  # noqa: E731
    # the stop comes once both workers are inside a task that never ends by itself
    finished = ex.run(_block, [(str(tmp_path), k) for k in range(4)], print, lambda: len(running()) >= 2)
    assert finished is False
    pids = [int(p.name.rsplit("-", 1)[1]) for p in running()]
    _wait_for(lambda: not any(_alive(p) for p in pids), "the workers to be terminated", timeout=10.0)
    assert len(running()) == 2  # the two queued tasks never started


def test_an_aborted_optimisation_terminates_its_workers(tmp_path):
    def evaluator(designs):  # a local function pickles by reference; fork workers have it
        return [_block(str(tmp_path), 0)]

    problem = OptimizeProblem(variables=(Variable("x", 0.0, 1.0),), objective=Objective("f"))
    evaluator.metrics = ("fly",)  # a flown evaluator: one design per task, on the workers
    engine = _Engine(problem, evaluator, workers=2)

    import threading

    errors = []

    def evaluate():
        try:
            engine._call([{"x": 0.1}, {"x": 0.9}])
        except BaseException as exc:  # noqa: BLE001 - the broken pool's error, expected
            errors.append(exc)

    t = threading.Thread(target=evaluate, daemon=True)
    # forked workers (as a flown evaluator's are on Linux): they inherit this local function
    engine._executor = LocalPool(2, spawn=False)
    engine._remote = engine._executor.share(evaluator)
    t.start()
    _wait_for(lambda: len(list(tmp_path.glob("running-*"))) >= 2, "both designs to be evaluating")
    engine.close(abort=True)  # what optimize does when it is interrupted or fails
    pids = [int(p.name.rsplit("-", 1)[1]) for p in tmp_path.glob("running-*")]
    _wait_for(lambda: not any(_alive(p) for p in pids), "the workers to be terminated", timeout=10.0)
    t.join(30)
    assert not t.is_alive()


def test_a_stop_reaches_the_task_running_in_this_process_and_its_result_is_dropped():
    """In this process (``--workers 1``) a task used to run to its end before the stop was seen
    (a design's whole flight): now the flights and designs inside it see the run's stop
    (stop_requested), and what a task returns while stopping (an interrupted flight) is not a
    result; the tasks after it never start."""
    import signal

    from flapcli.errors import stop_requested

    flag = StopFlag()
    started = []

    def task(k):
        started.append(k)
        if k == 1:
            flag.set(signal.SIGTERM)  # the signal arrives while task 1 runs
        return k, stop_requested()

    results = []
    assert InProcess().run(task, [(0,), (1,), (2,)], results.append, should_stop=flag) is False
    assert results == [(0, False)] and started == [0, 1]
    assert not stop_requested()  # the request is closed with the run


def test_a_signal_raised_inside_a_task_in_this_process_is_a_stop():
    """The command's signal handler may raise KeyboardInterrupt where the signal lands inside
    a task (it writes nothing): with the stop set, run returns False instead of raising; without
    it (a KeyboardInterrupt of the user's own) it propagates."""
    import signal

    flag = StopFlag()

    def stopped(_k):
        flag.set(signal.SIGINT)
        raise KeyboardInterrupt

    assert InProcess().run(stopped, [(0,)], lambda r: None, should_stop=flag) is False

    def interrupted(_k):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        InProcess().run(interrupted, [(0,)], lambda r: None, should_stop=StopFlag())
