"""What a run will cost, estimated from its input before any work starts (one cost model).

Every command that can run long (``sweep``, ``optimize``, ``fly``) asks :func:`estimate_sweep`,
:func:`estimate_optimize` or :func:`estimate_flight` for an :class:`Estimate` (wall time on
its workers, and peak memory) and refuses, before it writes anything, when the estimate is
past the budget (``--max-hours``, ``--max-memory``): :func:`over_budget` says so in one line
with the estimate and the option that runs it anyway.

The unit costs are measured on a loaded two-core machine and rounded up (they are meant to
over-estimate, so that the budget never refuses a run that fits in it):

* a closed-form design of a sweep (derivatives, rank, power, in batches): 0.8 ms measured;
* a closed-form design inside an optimisation (small batches, finite differences): 1.3 ms;
* one RK4 step of one blade element (both wings) of the flight loop: 2.9-4.6 us;
* the wingbeat controller's design (identification flights on the periodic orbit and a
  closed-loop trim): 1.5 s at 48 steps x 12 elements, 8.5 s at 192 x 48, i.e. about 1 s
  plus 280 wingbeats of the flight loop.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..control.specs import CONTROLLER_SPECS

#: s per closed-form design of a sweep (measured 0.8 ms)
SWEEP_DESIGN_S = 2e-3
#: s per closed-form design inside an optimisation (measured 1.3 ms)
OPTIMIZE_DESIGN_S = 3e-3
#: s per RK4 step per blade element of a flight (measured 2.9-4.6 us)
STEP_ELEMENT_S = 6e-6
#: wingbeats of the flight loop the wingbeat controller's design costs (measured about 280)
DESIGN_WINGBEATS = 400
#: s of start-up per flight (compiled kernels loaded, controller set up; measured about 1 s)
FLIGHT_SETUP_S = 2.0
#: bytes per design a sweep holds in memory when its designs are a list of dicts (Sobol') and
#: its results table is read whole (up to flapcli.report.sweep.LARGE_RESULTS_ROWS designs),
#: before the bytes of its columns
SWEEP_DESIGN_BYTES = 600
#: rows a streamed sweep holds at once, whatever its designs: the batches in flight and the
#: chunks (50,000 rows) and subsample (20,000) its summary reads after the run
STREAM_ROWS = 150_000
#: designs past which a sweep's summary is read in chunks (flapcli.report.sweep.LARGE_RESULTS_ROWS)
STREAM_DESIGNS = 100_000
#: bytes per design a streamed sweep holds for the whole run: a sample's parameter values
#: (8 bytes each, for a grid none), a resumed run's set of done designs (about 70 bytes)
STREAM_DESIGN_BYTES = 8
#: bytes per cell of a results or history table held in memory (float, parse and sort overhead)
CELL_BYTES = 24
#: bytes of the interpreter, numpy, numba and pandas before any design
BASE_BYTES = 250e6
#: bytes per recorded time-history row of a flight (about 60 columns, kept and then written)
FLIGHT_ROW_BYTES = 1000
#: closed-form metric columns of a sweep row (derivatives, rank, power: about 60)
METRIC_COLUMNS = 80

#: the default budgets (the options' defaults)
DEFAULT_MAX_HOURS = 1.0
DEFAULT_MAX_MEMORY_GB = 2.0


@dataclass(frozen=True)
class Estimate:
    """The estimated cost of a run: wall seconds on ``workers`` and peak bytes of memory."""

    seconds: float
    memory_bytes: float
    workers: int
    what: str  # "of flight", "of closed-form designs", ...
    detail: str  # how it is made up, for the message


def _plural(n: float, unit: str) -> str:
    return f"{n:,.0f} {unit}" + ("" if round(n) == 1 else "s")


def duration_text(seconds: float) -> str:
    """``42 s``, ``12 min``, ``3.2 h``, ``41 days``."""
    if seconds < 90:
        return f"{seconds:.0f} s"
    if seconds < 5400:
        return f"{seconds / 60:.0f} min"
    if seconds < 4 * 86400:
        return f"{seconds / 3600:.1f} h"
    return f"{seconds / 86400:,.0f} days"


def _hours_option(seconds: float) -> str:
    h = seconds / 3600 * 1.2
    return f"{math.ceil(h)}" if h >= 1 else f"{math.ceil(h * 10) / 10:g}"


def flight_cost(vehicle, duration: float, settings, controller: str = "wingbeat") -> tuple[float, float]:
    """(seconds, bytes) of one flight of ``duration`` s: the controller's design (for a
    controller designed by flying, such as ``wingbeat``) and the flight loop, steps x blade
    elements per wingbeat, plus the time history it records."""
    from ..aero.quasi_steady import hover_frequency

    try:
        f_hz = hover_frequency(vehicle) / (2 * math.pi)
    except Exception:  # noqa: BLE001 - an unusable vehicle is refused elsewhere, by name
        f_hz = 200.0
    if not math.isfinite(f_hz) or f_hz <= 0:
        f_hz = 200.0
    per_beat = settings.steps_per_cycle * settings.blade_elements * STEP_ELEMENT_S
    beats = max(duration, 0.0) * f_hz
    seconds = FLIGHT_SETUP_S + beats * per_beat
    if CONTROLLER_SPECS[controller].designed_by_flying:
        seconds += DESIGN_WINGBEATS * per_beat
    rows = beats * settings.steps_per_cycle / max(settings.record_every, 1)
    return seconds, rows * FLIGHT_ROW_BYTES


def _mission_cost(mission) -> tuple[float, float]:
    ctl = getattr(mission.controller, "type", "open_loop")
    return flight_cost(mission.vehicle, mission.duration, mission.settings, ctl)


def estimate_flight(mission) -> Estimate:
    """The cost of ``flapcli fly`` (one flight, in this process)."""
    s, b = _mission_cost(mission)
    st = mission.settings
    detail = (
        f"{mission.duration:g} s flown at {st.steps_per_cycle} steps per wingbeat x "
        f"{st.blade_elements} blade elements"
    )
    return Estimate(s, BASE_BYTES + b, 1, "of flight", detail)


def sweep_designs(spec) -> int:
    """The number of designs of a sweep, without generating them."""
    if spec.design == "grid":
        return math.prod(len(p.grid()) for p in spec.parameters)
    if spec.design == "sobol":
        return spec.samples * (len(spec.parameters) + 2)
    return spec.samples


def estimate_sweep(spec, workers: int) -> Estimate:
    """The cost of a sweep: designs x cost per design for its metrics, over ``workers``."""
    n = sweep_designs(spec)
    per = SWEEP_DESIGN_S
    cols = 5 + len(spec.parameters) + METRIC_COLUMNS
    row_bytes = SWEEP_DESIGN_BYTES + cols * CELL_BYTES
    if spec.design == "sobol" or n <= STREAM_DESIGNS:
        mem = BASE_BYTES + n * row_bytes
    else:  # designs made as they run, the results read back in chunks
        held = 0 if spec.design == "grid" else STREAM_DESIGN_BYTES * len(spec.parameters)
        mem = BASE_BYTES + STREAM_ROWS * row_bytes + n * held
    flown = "fly" in spec.metrics and spec.mission is not None
    if flown:
        s, b = _mission_cost(spec.mission)
        per += s
        mem += workers * b
    w = max(1, workers)
    seconds = n * per / min(w, max(n, 1))
    what = "of flights" if flown else "of closed-form designs"
    detail = f"{n:,} designs x {per:.3g} s each"
    return Estimate(seconds, mem, w, what, detail)


def optimize_evaluations(problem, flown: bool) -> int:
    """A generous count of the designs an optimisation evaluates: per solve, the gradient
    method's starts x 15 iterations x (variables + 1) finite-difference points, or the global
    method's population (15 x variables) over its generations (at most 150 seen); a Pareto front
    solves once per point and per anchor; plus the landscape grid (41 x 41, none with flights)."""
    from .optimize import choose_method

    D = len(problem.variables)
    method = choose_method(problem)
    per_solve = problem.n_starts * 15 * (D + 1)
    if method == "differential_evolution":
        per_solve = 15 * D * min(problem.max_iterations, 150) + 15 * (D + 1)
    solves = 1 if problem.pareto is None else problem.pareto.points + 2
    return solves * per_solve + problem.n_starts + (0 if flown else 41 * 41)


def estimate_optimize(spec, workers: int) -> Estimate:
    """The cost of an optimisation file: a generous count of evaluations x cost per design (a
    flight with the mission for the ``fly_*`` metrics), its batches split over ``workers``."""
    flown = spec.mission is not None
    n = optimize_evaluations(spec.problem, flown)
    per = OPTIMIZE_DESIGN_S
    mem = BASE_BYTES + n * (SWEEP_DESIGN_BYTES + (METRIC_COLUMNS + 10) * CELL_BYTES)
    w = max(1, workers)
    if flown:
        s, b = _mission_cost(spec.mission)
        per += s
        mem += w * b
    seconds = n * per / (w if flown else 1)  # closed forms are not split (not worth it)
    what = "of flights" if flown else "of closed-form designs"
    pts = f", {spec.pareto.points} Pareto points" if spec.pareto is not None else ""
    detail = f"about {n:,} designs evaluated ({spec.problem.n_starts} starts{pts}) x {per:.3g} s each"
    return Estimate(seconds, mem, w, what, detail)


def over_budget(est: Estimate, max_hours: float, max_memory_gb: float) -> str | None:
    """One line saying why ``est`` is past the budget and how to run it anyway, or None."""
    on = f" on {_plural(est.workers, 'worker')}" if est.workers > 1 else ""
    past, options = [], []
    if est.seconds > max_hours * 3600:
        past.append(f"about {duration_text(est.seconds)} {est.what}{on}")
        options.append(f"--max-hours {_hours_option(est.seconds)}")
    if est.memory_bytes > max_memory_gb * 1e9:
        gb = est.memory_bytes / 1e9
        past.append(f"about {gb:,.1f} GB of memory")
        options.append(f"--max-memory {math.ceil(gb * 1.2)}")
    if not past:
        return None
    budget = f"{max_hours:g} h, {max_memory_gb:g} GB"
    return (
        f"{' and '.join(past)} ({est.detail}), past the budget ({budget}); pass {' '.join(options)} to run it"
    )
