"""Benchmark: real-time factor of the flight loop at the default fidelity, one core.

Prints the one-time compilation (or cache load) separately, the cost of one right-hand side
(both wings, truth model) in microseconds, and simulated seconds per wall second of a 2 s
open-loop hover and of the paper mission's closed loop (14 s), the compiled kernel's share of
that loop (its kernel limit), then ``flapcli fly configs/paper_mission.yaml`` end to end in fresh
processes (figures on) against its 14 s of flight, its loop against that kernel limit, and the
CPU of its process tree against its wall time (the floor the CPUs set).
Run: ``python benchmarks/bench_fly.py``.
"""

import math
import os
import time
from pathlib import Path

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from flapcli.averaging import hover_frequency  # noqa: E402
from flapcli.control.open_loop import OpenLoop  # noqa: E402
from flapcli.dynamics import initial_state, kernel_args, rk4_interval  # noqa: E402
from flapcli.sim import SimulationSettings, simulate, warm_up  # noqa: E402
from flapcli.vehicle import paper_vehicle  # noqa: E402


def main() -> None:
    t0 = time.perf_counter()
    warm_up()
    compile_s = time.perf_counter() - t0
    v = paper_vehicle()
    s = SimulationSettings()
    w0 = hover_frequency(v)
    # right-hand side cost: one RK4 step = 4 RHS
    k = kernel_args(v, s.model, s.blade_elements)
    y = initial_state((0, 0, 0), (0.01, 0.02, 0.0), (1, 0, 0, 0), (0.1, 0.2, 0.3))
    wings = np.array([[1.0, w0, 0.0, 0.0, 0.0, -1.0]] * 2)
    n = 20000
    states = np.empty((n, 13))
    t1 = time.perf_counter()
    rk4_interval(0.0, y, 1e-6, n, wings, k, np.zeros(6), states, np.zeros(19))
    rhs_us = (time.perf_counter() - t1) / (4 * n) * 1e6
    best = math.inf
    for _ in range(3):
        res = simulate(v, OpenLoop((w0,), (w0,)), 2.0, settings=s)
        best = min(best, res.wall_time)
    print(f"model: truth, blade_elements={s.blade_elements}, steps_per_cycle={s.steps_per_cycle}")
    print(f"one-time compilation / cache load: {compile_s:.2f} s")
    print(f"right-hand side (both wings): {rhs_us:.2f} us")
    print(
        f"2 s open-loop hover: wall {best:.3f} s -> real-time factor {2.0 / best:.1f}x "
        f"(simulated seconds per wall second), status {res.status}"
    )
    print(f"load average (1 min) at the start: {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs")
    limit = paper_mission()
    end_to_end(limit)


def paper_mission() -> float:
    """The paper mission's flight loop, closed loop (the controller called every wingbeat),
    best of 3 in this process (the controller designed once, outside the timing)."""
    import flapcli.sim as sim
    from flapcli.config import load_mission
    from flapcli.fly_mission import build_controller, fly

    m = load_mission(Path(__file__).resolve().parents[1] / "configs" / "paper_mission.yaml")
    kernel, loop = sim.fly_events, sim.Flight._loop
    spent = [0.0, 0.0]  # CPU seconds in the kernel, in the loop

    # the compiled event loop's own time and the loop's, measured inside the same flights in
    # CPU time (this thread's: what other processes on a loaded machine take is not counted)
    def timed(*args):
        t0 = time.thread_time()
        out = kernel(*args)
        spent[0] += time.thread_time() - t0
        return out

    def timed_loop(self):
        t0 = time.thread_time()
        out = loop(self)
        spent[1] += time.thread_time() - t0
        return out

    sim.fly_events, sim.Flight._loop = timed, timed_loop
    best, best_share, res = math.inf, 0.0, None
    try:
        for _ in range(3):
            spent[:] = [0.0, 0.0]
            res = fly(m, controller=build_controller(m))
            best = min(best, res.wall_time)
            best_share = max(best_share, spent[0] / spent[1])
        # one more flight, not among the best of 3 (its timers cost): what the loop's Python does
        # between the kernel's returns, the per-wingbeat control law (the controller's command,
        # its compiled law included) apart from the rest (the flight loop's bookkeeping)
        split = _python_split(m, spent)
    finally:
        sim.fly_events, sim.Flight._loop = kernel, loop
    err = res.controller_summary["max_position_error_m"] * 1e3
    print(
        f"paper mission ({m.duration:.0f} s, closed loop): loop {best:.3f} s -> "
        f"{m.duration / best:.1f}x real time (target >= 20x); max position error {err:.4f} mm"
    )
    print(
        f"  the compiled kernel's share of the loop (CPU time inside the same flights, best of 3): "
        f"{best_share:.0%}, i.e. the loop runs at {best_share:.0%} of its kernel limit "
        f"({m.duration / best / best_share:.1f}x real time); target >= 80 %"
    )
    law, rest, returns = split
    print(
        f"  the loop's Python between kernel returns ({returns} returns, CPU, a fourth flight): "
        f"control law {law:.3f} s, loop bookkeeping {rest:.3f} s "
        f"({law / returns * 1e6:.1f} and {rest / returns * 1e6:.1f} us a return)"
    )
    return m.duration / best / best_share


def _python_split(m, spent) -> tuple[float, float, int]:
    """CPU seconds of the controller's command (the control law) and of the rest of the loop's
    Python, and the kernel's returns, in one flight of ``m`` (its controller designed first,
    outside the timing; the kernel and loop timers of :func:`paper_mission` in place)."""
    import flapcli.sim as sim
    from flapcli.control.wingbeat import WingbeatController
    from flapcli.fly_mission import build_controller, fly

    command, kernel = WingbeatController.command, sim.fly_events
    law, returns = [0.0], [0]

    def timed_command(self, ctx):
        t0 = time.thread_time()
        out = command(self, ctx)
        law[0] += time.thread_time() - t0
        return out

    def counted(*args):
        returns[0] += 1
        return kernel(*args)

    ctl = build_controller(m)
    WingbeatController.command, sim.fly_events = timed_command, counted
    spent[:] = [0.0, 0.0]
    try:
        fly(m, controller=ctl)
    finally:
        WingbeatController.command, sim.fly_events = command, kernel
    return law[0], spent[1] - spent[0] - law[0], returns[0]


def end_to_end(limit: float, runs: int = 3) -> None:
    """``flapcli fly configs/paper_mission.yaml`` (figures on) in fresh processes after one
    unmeasured run, its whole wall time against the 14 s flown, its split from the manifest,
    and its flight loop against the kernel limit measured above in this run."""
    import tempfile

    from bench_cli import _fly_runs

    with tempfile.TemporaryDirectory() as d:
        _fly_runs(Path(d), [], n=1)  # the first run of a new tree writes bytecode and caches
        load0 = os.getloadavg()[0]
        (wall, t, _), walls = _fly_runs(Path(d), [], n=runs)
        load1 = os.getloadavg()[0]
    loop = t["flight_loop"]
    after = t.get("writing", 0.0) + t.get("figures", 0.0)
    print(
        f"flapcli fly configs/paper_mission.yaml, fresh process, figures on (best of {runs} after one "
        f"unmeasured run): {wall:.2f} s wall -> {14.0 / wall:.1f}x real time end to end (target >= 7x); "
        f"the runs: {', '.join(f'{w:.2f}' for w in walls)} s"
    )
    print(
        f"  split: start-up and exit {wall - t['total']:.2f} s, controller design "
        f"{t['controller_design']:.2f} s, flight loop {loop:.2f} s ({14.0 / loop / limit:.0%} of the "
        f"kernel limit above), tables and figures after the flight {after:.2f} s (the slowest figure "
        f"child drew for {t.get('figures_drawing', 0.0):.2f} s)"
    )
    profile(wall, t)
    cpu, cores = t["tree_cpu_s"], os.cpu_count() or 1
    print(
        f"  CPU of that run's process tree (flapcli, its figure children, its table writer): {cpu:.2f} s, "
        f"so at least {cpu / cores:.2f} s on {cores} CPUs: its wall time is {wall / (cpu / cores):.2f}x "
        f"that floor (load average {load0:.1f} before the runs, {load1:.1f} after)"
    )


def profile(wall: float, t: dict) -> None:
    """What each process of the best end-to-end run spent its time on (its manifest's timings;
    the start-up from the launch to the manifest's start)."""
    g = t.get
    start = g("startup_s", 0.0) + g("manifest_setup", 0.0)
    exit_ = wall - start - (g("total", 0.0) - g("manifest_setup", 0.0))
    writing, figure_data = g("writing", 0.0), g("figure_data", 0.0)
    inside = g("controller_design", 0.0) + g("flight_loop", 0.0) + writing + g("figures", 0.0)
    other = g("total", 0.0) - g("manifest_setup", 0.0) - inside
    print(
        f"  profile, main process: start-up {start:.2f} s (interpreter, imports, options, the mission; "
        f"numba's set-up {g('numba_setup', 0.0):.2f} s, manifest {g('manifest_setup', 0.0):.2f} s), "
        f"controller design {g('controller_design', 0.0):.2f} s (numba's cache loaded in "
        f"{g('kernels_load', 0.0):.2f} s of it), flight loop {g('flight_loop', 0.0):.2f} s, "
        f"figure data {figure_data:.2f} s, tables and summary {writing - figure_data:.2f} s, waiting "
        f"for the figures {g('figures', 0.0):.2f} s, the rest {other:.2f} s, exit {exit_:.2f} s"
    )
    if "figures_import" in t:
        print(
            f"  profile, figure processes: imports {t['figures_import']:.2f} s, empty panels "
            f"{t['figures_prepare']:.2f} s (the slowest process), ready "
            f"{t['figures_ready_before_data']:.2f} s before the flight's data came"
        )
    each = [
        f"{k[7:-5]} {t[k]:.2f} + {t[k[:-5] + '_save']:.2f} s"
        for k in t
        if k.startswith("figure_") and k.endswith("_make")
    ]
    if each:
        print(f"  profile, each figure (make + save): {', '.join(each)}")


if __name__ == "__main__":
    main()
