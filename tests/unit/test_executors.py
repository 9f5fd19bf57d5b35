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


def _kernel_load_s(_k):
    from flapcli.sim import warm_up

    return os.getpid(), warm_up()  # 0.0 once this process has the kernels loaded


@pytest.mark.skipif(not FORK_FLIGHT_WORKERS, reason="flying workers are spawned off Linux")
def test_flying_workers_start_with_the_kernels_loaded_here():
    """Workers that fly are forked after this process loaded numba's kernels: none of them
    loads them again, not even for its first task (a spawned worker took seconds for it), and
    they keep them from task to task."""
    with executor(2, flies=True) as ex:
        got = ex.map(_kernel_load_s, [(k,) for k in range(6)])
    assert all(pid != os.getpid() for pid, _ in got)
    assert [s for _, s in got] == [0.0] * 6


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
