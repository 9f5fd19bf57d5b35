"""flapcli: design studies of flapping-wing MAVs with biased split-cycle wingbeats.

The Python API (everything a notebook needs; SI units inside, any other unit spelled in the
name, such as ``attitude_deg``)::

    import flapcli
    v = flapcli.load_vehicle("configs/paper_vehicle.yaml")      # or flapcli.make_vehicle(...)
    d = flapcli.control_derivatives(v)                          # B_A1, B_A2, closed form + numerical
    r = flapcli.rank_analysis(v)                                # ranks, controllability
    ss = flapcli.hover_state_space(v)                           # (A, B, C, D, names) for scipy/control
    f = flapcli.missions(flapcli.load_mission("configs/hover.yaml")) # a 6-DOF flight: FlightResult
    df = flapcli.run_sweep(flapcli.load_sweep("configs/sweep_wing.yaml"))
    o = flapcli.load_optimize("configs/min_power.yaml")          # then flapcli.optimize.optimize(o)

Names are imported on first use, so ``import flapcli`` stays cheap. Floors import only
downward::

    spec, vehicle, geometry, kinematics      (input specs, parameters, planform, forcing functions)
    aero/                                     (coefficients, model registry, quasi-steady and truth kernels)
    averaging, schemes                        (cycle averages, control derivatives, actuation schemes)
    dynamics, stability, control/, analysis   (6-DOF kernels, stability derivatives, controllers, rank)
    mission, sim, identify, missions           (flight inputs, flight loop, identification, missions)
    study/                                    (sweep metrics, design studies, sensitivity, optimisation)
    config/, report/, cli                     (files, outputs, commands)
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
    "load_vehicle": "config",
    "load_mission": "config",
    "load_sweep": "config",
    "load_optimize": "config",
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
    "fly": "missions",
    "build_controller": "missions",
    "simulate": "sim",
    "FlightResult": "sim",
    "CycleRecord": "sim",
    # design studies
    "run_sweep": "study.sweep",
    "OptimizeSpec": "study.optimize",
}

__all__ = ["__version__", *_API]


def __getattr__(name: str):
    if name in _API:
        value = getattr(importlib.import_module(f".{_API[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'flapcli' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
