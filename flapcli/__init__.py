"""flapcli: design studies of flapping-wing MAVs with biased split-cycle wingbeats.

The Python API (everything a notebook needs; SI units inside, any other unit spelled in the
name, such as ``attitude_deg``). Run from the repository root:

>>> import flapcli
>>> v = flapcli.load_vehicle("configs/paper_vehicle.yaml")   # or flapcli.make_vehicle(...)
>>> d = flapcli.control_derivatives(v)                       # B_A1, B_A2, closed form + numerical
>>> round(d.hover_frequency_hz, 1)
120.0
>>> r = flapcli.rank_analysis(v)                             # ranks, controllability
>>> r.schemes["bias"].rank
6
>>> ss = flapcli.hover_state_space(v)                        # (A, B, C, D, names) for scipy
>>> ss.A.shape
(12, 12)

A flight (:func:`fly`), a sweep (:func:`run_sweep`), Sobol' indices (:func:`sobol_indices`) and
an optimisation (:func:`optimize`) take the specs their files load into::

    flight = flapcli.fly(flapcli.load_mission("configs/hover.yaml"))       # FlightResult
    sweep = flapcli.run_sweep(flapcli.load_sweep("configs/sweep_wing.yaml"))  # SweepResult
    best = flapcli.optimize(flapcli.load_optimize("configs/min_power.yaml"))  # OptimizeResult

Every result answers the same calls (:class:`Result`): ``to_dict()`` (JSON data, SI),
``to_pandas()``, ``summary()`` (text) and a short ``repr``; :mod:`flapcli.plot` draws its
figures, the ones the commands write:

>>> print(d.summary().splitlines()[1])
B_A1 (realizable timing): rank 6 of 6, condition number 9.107e+04 (SI)

Names are imported on first use, so ``import flapcli`` stays cheap. Floors import only downward
(the import-linter contracts in pyproject.toml, checked by ``lint-imports``)::

    spec, vehicle, geometry, kinematics, aero/,  (specs, planform, forcing, aerodynamic models,
    averaging, dynamics, linalg, errors, procs,   cycle averages, 6-DOF kernels, the result
    result                                        protocol)
    control/, analysis, stability, schemes, power (controllers, rank, derivatives, power)
    mission, sim, fly_mission, identify, flightdata (flight inputs, flight loop, flying a mission)
    study/                                        (specs, parameters, designs, metrics, sweeps,
                                                   sensitivity, optimisation)
    config/                                       (files)
    report/                                       (outputs, jobs)
    cli, plot                                     (commands; a notebook's figures)
"""

from __future__ import annotations

import importlib

#: The package version (pyproject.toml reads it from here: one place to change it).
__version__ = "0.1.0"

#: public name -> module that defines it
_API = {
    # inputs
    "Vehicle": "vehicle",
    "Wing": "vehicle",
    "Body": "vehicle",
    "Limits": "vehicle",
    "Scaling": "vehicle",
    "paper_vehicle": "vehicle",
    "Mission": "mission",
    "Waypoint": "mission",
    "InitialConditions": "mission",
    "SimulationSettings": "mission",
    "SweepSpec": "study.specs",
    "ParameterSpec": "study.specs",
    "ParameterRange": "study.specs",
    "load_vehicle": "config",
    "load_mission": "config",
    "load_sweep": "config",
    "load_optimize": "config",
    "load_file": "config",
    "make_vehicle": "config",
    "make_mission": "config",
    "ConfigError": "config",
    # analyses and their results
    "hover_frequency": "aero.quasi_steady",
    "control_derivatives": "averaging",
    "DerivativesResult": "averaging",
    "OperatingPoint": "averaging",
    "stability_derivatives": "stability",
    "StabilityDerivatives": "stability",
    "rank_analysis": "analysis",
    "RankResult": "analysis",
    "hover_state_space": "analysis",
    "StateSpace": "analysis",
    # flights
    "fly": "fly_mission",
    "build_controller": "fly_mission",
    "simulate": "sim",
    "Controller": "control.base",
    "FlightResult": "sim",
    "CycleRecord": "sim",
    # design studies
    "run_sweep": "study.sweep",
    "SweepResult": "study.sweep",
    "sobol_indices": "study.sensitivity",
    "SobolResult": "study.sensitivity",
    "optimize": "study.optimize",
    "OptimizeSpec": "study.optimize",
    "OptimizeResult": "study.optimize",
    "Variable": "study.optimize",
    "Objective": "study.optimize",
    "Constraint": "study.optimize",
    # what every result answers (to_dict, to_pandas, summary)
    "Result": "result",
}
#: public submodules, imported on first use like the names (``flapcli.plot.flight(result)``)
_MODULES = ("plot",)

__all__ = ["__version__", *_API, *_MODULES]


def __getattr__(name: str):
    if name in _MODULES:
        module = importlib.import_module(f".{name}", __name__)
        globals()[name] = module
        return module
    if name in _API:
        value = getattr(importlib.import_module(f".{_API[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'flapcli' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
