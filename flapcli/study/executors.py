"""Where a design study's tasks run: in this process, in local worker processes, or on a Dask
cluster. Sweeps (:func:`flapcli.study.sweep.execute_sweep`) and optimisations
(:func:`flapcli.study.optimize.optimize`) use the same three.

Every executor offers:

* ``share(obj)``: what the tasks get in place of an object every task needs (the base vehicle,
  an evaluator, a nominal controller), sent to each worker once; a task resolves it with
  :func:`shared`;
* ``run(fn, tasks, on_result, should_stop, max_in_flight=None)``: ``fn(*task)`` for every task,
  ``on_result`` called in this process with each result as it finishes. ``should_stop`` is
  polled between results; when it turns true the pending tasks are cancelled (local workers are
  terminated, running tasks and all) and ``run`` returns False. ``tasks`` may be a lazy
  iterable: with ``max_in_flight`` at most that many are submitted and not yet handed back at
  any time (a sweep of ten million designs holds a few batches, not all of them);
* ``map(fn, tasks)``: the results in task order;
* ``close(abort=False)``: wait for the workers to finish, or (``abort``: a run stopped or
  failing) terminate them without waiting. An executor is a context manager that closes
  itself, aborting when the block raised.

Local workers (:class:`LocalPool`) die with this process and leave Ctrl-C to it
(:func:`flapcli.procs.die_with_parent`). On Linux they start by fork, so they inherit what this
process has imported and loaded: workers that fly get numba's kernels warm from this process
(:func:`flapcli.sim.warm_up`, run here before the fork), paying neither the imports nor the
cache load each (about 2 s a worker), and fly exactly the machine code a flight in this
process flies. flapcli's kernels start no threads (none is ``parallel``), so a fork is safe;
when another thread runs in this process (a notebook's kernel), they start by spawn.
Elsewhere (macOS, Windows), workers that fly start by spawn, without the working folder on
their path.
"""

from __future__ import annotations

import itertools
import os
import sys
import threading
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any

from ..errors import stop_requests
from ..procs import die_with_parent, safe_path_children
from ..procs import other_threads as _other_threads

#: Seconds between two polls of ``should_stop`` while tasks run elsewhere.
POLL_S = 0.25

Task = Sequence[Any]


def _never() -> bool:
    return False


class InProcess:
    """Every task in this process, one after the other."""

    workers = 1

    def share(self, obj):
        return obj

    def run(
        self, fn: Callable, tasks: Iterable[Task], on_result: Callable, should_stop=None, max_in_flight=None
    ) -> bool:
        if should_stop is None:
            for task in tasks:  # one at a time: max_in_flight holds anyway
                on_result(fn(*task))
            return True
        for task in tasks:
            if should_stop():
                return False
            try:
                # a task computes and writes nothing: the flights and controller designs inside
                # it poll the run's stop (flapcli.errors.stop_requested), and a signal may end
                # it where it lands, so a stop is honoured within a fraction of a second, not
                # at the end of a design's flight
                with stop_requests(should_stop):
                    result = fn(*task)
            except KeyboardInterrupt:
                if should_stop():
                    return False
                raise
            if should_stop():
                return False  # finished while stopping (a flight may have ended "interrupted")
            on_result(result)
        return True

    def map(self, fn: Callable, tasks: Iterable[Task]) -> list:
        return [fn(*task) for task in tasks]

    def close(self, abort: bool = False) -> None:
        pass

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        self.close(abort=exc_type is not None)


def _take(tasks: Iterator[Task], n: int | None) -> Iterable[Task]:
    """The next ``n`` tasks (every one left when ``n`` is None)."""
    return tasks if n is None else itertools.islice(tasks, max(1, int(n)))


# --------------------------------------------------------------------------- local workers
_WORKER_STATE: dict[str, Any] = {}


@dataclass(frozen=True)
class Shared:
    """Stands, in a task's arguments, for an object a local worker was given when it started."""

    key: str


def shared(value):
    """In a task: the object ``value`` stands for (:meth:`LocalPool.share`), else ``value``."""
    return _WORKER_STATE[value.key] if isinstance(value, Shared) else value


def _start_worker(parent_pid: int, state: dict) -> None:
    """A local worker's initializer: die with the parent, keep the shared objects."""
    die_with_parent(parent_pid)
    _WORKER_STATE.update(state)


class LocalPool(InProcess):
    """``workers`` local processes that die with this one (started at the first task).

    ``warm``, when given, runs in this process just before forked workers start (once): what
    it loads (numba's kernels) the workers inherit instead of loading it each."""

    def __init__(self, workers: int, spawn: bool, warm: Callable[[], object] | None = None):
        self.workers = int(workers)
        self.spawn = bool(spawn)
        self.warm = warm
        self._state: dict[str, Any] = {}
        self._pool = None

    def share(self, obj):
        """Sent to each worker once, when it starts: share before the first task."""
        if self._pool is not None:
            raise RuntimeError("LocalPool.share: the workers have started")
        key = f"shared-{len(self._state)}"
        self._state[key] = obj
        return Shared(key)

    def _submit_all(self, fn: Callable, tasks: Iterable[Task]) -> list:
        import multiprocessing as mp
        from concurrent.futures import ProcessPoolExecutor

        if self._pool is None and self.warm is not None and not self.spawn:
            if _other_threads():
                # a fork while another thread runs (a notebook's kernel, a caller's own) may
                # leave a child holding a lock nobody releases: start them afresh instead
                self.spawn = True
            else:
                self.warm()  # inherited by every forked worker
        with safe_path_children():  # the workers start (at submit) without the working folder
            if self._pool is None:
                self._pool = ProcessPoolExecutor(
                    max_workers=self.workers,
                    mp_context=mp.get_context("spawn" if self.spawn else "fork"),
                    initializer=_start_worker,
                    initargs=(os.getpid(), dict(self._state)),
                )
            try:
                return [self._pool.submit(fn, *task) for task in tasks]
            except BaseException:
                self.close(abort=True)
                raise

    def run(
        self, fn: Callable, tasks: Iterable[Task], on_result: Callable, should_stop=None, max_in_flight=None
    ) -> bool:
        from concurrent.futures import FIRST_COMPLETED, wait

        stop = should_stop if should_stop is not None else _never  # a StopFlag is falsy until set
        todo = iter(tasks)
        pending = set(self._submit_all(fn, _take(todo, max_in_flight)))
        while pending:
            if stop():
                self.close(abort=True)
                return False
            done, pending = wait(pending, timeout=POLL_S, return_when=FIRST_COMPLETED)
            for fut in done:
                on_result(fut.result())
            if max_in_flight is not None and done:
                pending |= set(self._submit_all(fn, _take(todo, len(done))))
        return True

    def map(self, fn: Callable, tasks: Iterable[Task]) -> list:
        return [fut.result() for fut in self._submit_all(fn, tasks)]

    def close(self, abort: bool = False) -> None:
        """Wait for the workers, or (``abort``) cancel what has not started and terminate them."""
        pool, self._pool = self._pool, None
        if pool is None:
            return
        if not abort:
            pool.shutdown(wait=True)
            return
        procs = list((getattr(pool, "_processes", None) or {}).values())
        pool.shutdown(wait=False, cancel_futures=True)
        for p in procs:
            if p.is_alive():
                p.terminate()


# --------------------------------------------------------------------------- Dask
class DaskCluster(InProcess):
    """The workers of the Dask scheduler at ``address`` (connected at the first use, failing
    within seconds: :func:`connect_dask`), or of an existing ``client`` (left open)."""

    def __init__(self, address: str | None = None, client=None):
        if address is None and client is None:
            raise ValueError("DaskCluster: an address or a client")
        self.address = address
        self._client = client
        self._owned = client is None
        self.workers = 0  # the cluster's

    @property
    def client(self):
        if self._client is None:
            self._client = connect_dask(self.address)
        return self._client

    def share(self, obj):
        return self.client.scatter(obj, broadcast=True)

    def run(
        self, fn: Callable, tasks: Iterable[Task], on_result: Callable, should_stop=None, max_in_flight=None
    ) -> bool:
        from dask.distributed import wait

        stop = should_stop if should_stop is not None else _never  # a StopFlag is falsy until set
        client = self.client
        todo = iter(tasks)
        remaining = {client.submit(fn, *task, pure=False) for task in _take(todo, max_in_flight)}
        while remaining:
            if stop():
                client.cancel(list(remaining))
                return False
            try:
                done, _ = wait(list(remaining), timeout=POLL_S, return_when="FIRST_COMPLETED")
            except Exception as exc:  # dask's wait raises where concurrent.futures' returns
                if is_timeout(exc):
                    continue
                raise
            for fut in done:
                remaining.discard(fut)
                on_result(fut.result())
            if max_in_flight is not None and done:
                remaining |= {client.submit(fn, *task, pure=False) for task in _take(todo, len(done))}
        return True

    def map(self, fn: Callable, tasks: Iterable[Task]) -> list:
        client = self.client
        return client.gather([client.submit(fn, *task, pure=False) for task in tasks])

    def close(self, abort: bool = False) -> None:
        if self._owned and self._client is not None:
            self._client.close()
            self._client = None


#: Whether local workers that fly may start by fork (from a process whose kernels are warm):
#: on Linux. macOS's system libraries are not fork-safe once loaded; Windows has no fork.
FORK_FLIGHT_WORKERS = sys.platform.startswith("linux")


def _warm_flights() -> None:
    from ..sim import warm_up

    warm_up()


def executor(
    workers: int = 1,
    dask_address: str | None = None,
    dask_client=None,
    spawn: bool = False,
    flies: bool = False,
):
    """The executor of a study: the Dask cluster at ``dask_address`` (or of ``dask_client``),
    else ``workers`` local processes, else this process. Local workers start by spawn when
    ``spawn``; when the tasks fly (``flies``) they are forked from this process with numba's
    kernels warmed here first (:data:`FORK_FLIGHT_WORKERS`; spawned elsewhere)."""
    if dask_address or dask_client is not None:
        return DaskCluster(dask_address, dask_client)
    if workers > 1:
        if flies and not FORK_FLIGHT_WORKERS:
            return LocalPool(workers, True)
        return LocalPool(workers, spawn, warm=_warm_flights if flies else None)
    return InProcess()


# --------------------------------------------------------------------------- connecting
def is_timeout(exc: BaseException) -> bool:
    """Whether ``exc`` is a timeout of a Dask wait or connect (asyncio's TimeoutError is the
    builtin one only from Python 3.11)."""
    import asyncio

    return isinstance(exc, (TimeoutError, asyncio.TimeoutError))


DASK_CONNECT_TIMEOUT_S = 8.0  # a closed port fails within this (the issue asks for under 10 s)


#: The Dask address schemes flapcli connects to (and inproc:// to a scheduler in this process;
#: ucx:// needs hardware and libraries flapcli does not set up).
DASK_SCHEMES = ("tcp", "tls")


def dask_address_problem(address: object) -> str | None:
    """Why ``address`` cannot be a ``--dask`` scheduler address (None when it can be tried)."""
    if not isinstance(address, str) or "://" not in address or len(address) > 300:
        return f"{str(address)[:80]!r} is not a scheduler address (tcp://host:port)"
    scheme, _, rest = address.partition("://")
    if scheme == "inproc":  # inproc://host/pid/n: a scheduler in this process (a test's cluster)
        parts = rest.split("/")
        if len(parts) >= 2 and parts[1] == str(os.getpid()):
            return None
        return "inproc:// reaches a scheduler inside the same process only; use tcp://host:port"
    if scheme not in DASK_SCHEMES:
        return f"{scheme[:20]!r}:// schedulers are not supported; use tcp://host:port (or tls://)"
    if scheme == "tls":
        try:
            import dask

            tls = dask.config.get("distributed.comm.tls", default={}) or {}
        except ImportError:
            return None  # said below: dask.distributed is not installed
        client = tls.get("client") or {}
        if not (tls.get("ca-file") and client.get("cert")):
            return (
                "tls:// needs Dask's TLS certificates (distributed.comm.tls.ca-file and "
                ".client.cert in Dask's configuration), and none are set"
            )
    return None


def connect_dask(address: str):
    """A Dask client for ``address`` (``tcp://host:port``), failing within a few seconds.

    Raises
    ------
    OutputError
        When the address is malformed or nothing answers there in time.
    """
    from ..errors import OutputError

    problem = dask_address_problem(address)
    if problem:
        raise OutputError(f"--dask: {problem}")
    try:
        from dask.distributed import Client
    except ImportError:
        raise OutputError("--dask: dask.distributed is not installed (pip install flapcli[dask])") from None
    # Client's timeout bounds the TCP connect, not the handshake: a server that accepts and then
    # answers something else (an HTTP server) kept Client() waiting forever. Bound it all.
    made: dict = {}

    def make() -> None:
        try:
            made["client"] = Client(address, timeout=f"{DASK_CONNECT_TIMEOUT_S}s")
        except BaseException as exc:  # noqa: BLE001 - handed to the caller's thread below
            made["error"] = exc

    t = threading.Thread(target=make, daemon=True, name="flapcli-dask-connect")
    t.start()
    t.join(DASK_CONNECT_TIMEOUT_S + 3.0)
    if t.is_alive():
        raise OutputError(
            f"--dask: no Dask scheduler answered at {address} within {DASK_CONNECT_TIMEOUT_S + 3.0:g} s"
        )
    exc = made.get("error")
    if isinstance(exc, (OSError, ValueError, TypeError)) or (
        exc is not None and is_timeout(exc)
    ):  # ssl.SSLError is an OSError
        raise OutputError(f"--dask: cannot reach a scheduler at {address} ({type(exc).__name__})") from None
    if exc is not None:
        raise exc
    return made["client"]
