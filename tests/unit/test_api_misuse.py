"""The Python API checks its arguments: one row per misuse of a public function
(``flapcli.__all__``), with the exception it must raise and a fragment of the message that
names the argument. Nothing here may return a result computed from NaN, a negative duration or
a wrong shape, nor raise AttributeError, KeyError or ZeroDivisionError from inside."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import pytest

import flapcli
from flapcli.config import ConfigError
from flapcli.study.optimize import Objective, OptimizeProblem, Variable, optimize

ROOT = Path(__file__).resolve().parents[2]
CONFIGS = ROOT / "configs"
NAN = math.nan
INF = math.inf


@pytest.fixture(scope="module")
def ctx():
    v = flapcli.paper_vehicle()
    ol = flapcli.load_mission(CONFIGS / "open_loop_hover.yaml")
    return {
        "v": v,
        "mission": ol,
        "ctl": flapcli.build_controller(ol),  # open loop: no identification flights
        "sweep": flapcli.load_sweep(CONFIGS / "sweep_wing.yaml"),
        "opt": flapcli.load_optimize(CONFIGS / "min_power.yaml"),
        "S": flapcli.SimulationSettings,
        "IC": flapcli.InitialConditions,
    }


def rep(obj, **kw):
    return dataclasses.replace(obj, **kw)


def _problem(metric="hover_power_W", low=0.010, high=0.020, **kw):
    return OptimizeProblem(variables=(Variable("wing.length", low, high),), objective=Objective(metric), **kw)


def _sim(c, **kw):
    args = {"vehicle": c["v"], "controller": c["ctl"], "duration": 0.01}
    args.update(kw)
    return flapcli.simulate(**args)


# (id, call, exception, fragment naming the argument)
ROWS = [
    # ---------------------------------------------------------------- control_derivatives
    (
        "cd-path",
        lambda c: flapcli.control_derivatives("paper.yaml"),
        TypeError,
        "vehicle: expected a Vehicle",
    ),
    ("cd-none", lambda c: flapcli.control_derivatives(None), TypeError, "vehicle: expected a Vehicle"),
    ("cd-dict", lambda c: flapcli.control_derivatives({"mass": 9e-5}), TypeError, "vehicle: expected"),
    (
        "cd-neg-mass",
        lambda c: flapcli.control_derivatives(rep(c["v"], mass=-1e-6)),
        ValueError,
        "vehicle.mass",
    ),
    ("cd-nan-mass", lambda c: flapcli.control_derivatives(rep(c["v"], mass=NAN)), ValueError, "vehicle.mass"),
    ("cd-inf-mass", lambda c: flapcli.control_derivatives(rep(c["v"], mass=INF)), ValueError, "vehicle.mass"),
    (
        "cd-str-mass",
        lambda c: flapcli.control_derivatives(rep(c["v"], mass="90 mg")),
        TypeError,
        "vehicle.mass",
    ),
    (
        "cd-neg-chord",
        lambda c: flapcli.control_derivatives(rep(c["v"], wing=rep(c["v"].wing, chord=-3e-3))),
        ValueError,
        "vehicle.wing.chord",
    ),
    (
        "cd-nan-alpha",
        lambda c: flapcli.control_derivatives(rep(c["v"], wing=rep(c["v"].wing, alpha=NAN))),
        ValueError,
        "vehicle.wing.alpha",
    ),
    (
        "cd-zero-body",
        lambda c: flapcli.control_derivatives(rep(c["v"], body=rep(c["v"].body, height=0.0))),
        ValueError,
        "vehicle.body.height",
    ),
    (
        "cd-root-1",
        lambda c: flapcli.control_derivatives(rep(c["v"], wing_root=(2e-3,))),
        ValueError,
        "vehicle.wing_root",
    ),
    (
        "cd-root-nan",
        lambda c: flapcli.control_derivatives(rep(c["v"], wing_root=(2e-3, NAN, 0.0))),
        ValueError,
        "vehicle.wing_root",
    ),
    (
        "cd-gravity-0",
        lambda c: flapcli.control_derivatives(rep(c["v"], gravity=0.0)),
        ValueError,
        "vehicle.gravity",
    ),
    (
        "cd-density-neg",
        lambda c: flapcli.control_derivatives(rep(c["v"], air_density=-1.2)),
        ValueError,
        "vehicle.air_density",
    ),
    ("cd-op-type", lambda c: flapcli.control_derivatives(c["v"], op=(1.0, 1.0)), TypeError, "op: expected"),
    (
        "cd-op-nan",
        lambda c: flapcli.control_derivatives(c["v"], op=flapcli.OperatingPoint(NAN, 700.0)),
        ValueError,
        "op.omega_R",
    ),
    (
        "cd-op-neg",
        lambda c: flapcli.control_derivatives(c["v"], op=flapcli.OperatingPoint(-700.0, 700.0)),
        ValueError,
        "op.omega_R",
    ),
    ("cd-numerical", lambda c: flapcli.control_derivatives(c["v"], numerical="yes"), TypeError, "numerical"),
    ("cd-rtol-neg", lambda c: flapcli.control_derivatives(c["v"], rank_rtol=-1.0), ValueError, "rank_rtol"),
    ("cd-rtol-nan", lambda c: flapcli.control_derivatives(c["v"], rank_rtol=NAN), ValueError, "rank_rtol"),
    # ---------------------------------------------------------------- rank_analysis
    ("rank-schemes-str", lambda c: flapcli.rank_analysis(c["v"], schemes="bias"), TypeError, "schemes"),
    (
        "rank-schemes-bad",
        lambda c: flapcli.rank_analysis(c["v"], schemes=("bias", "warp")),
        ValueError,
        "schemes",
    ),
    ("rank-schemes-empty", lambda c: flapcli.rank_analysis(c["v"], schemes=()), ValueError, "schemes"),
    (
        "rank-schemes-twice",
        lambda c: flapcli.rank_analysis(c["v"], schemes=("bias", "bias")),
        ValueError,
        "schemes",
    ),
    ("rank-schemes-int", lambda c: flapcli.rank_analysis(c["v"], schemes=3), TypeError, "schemes"),
    ("rank-rtol-neg", lambda c: flapcli.rank_analysis(c["v"], rtol=-1), ValueError, "rtol"),
    ("rank-rtol-nan", lambda c: flapcli.rank_analysis(c["v"], rtol=NAN), ValueError, "rtol"),
    ("rank-rtol-one", lambda c: flapcli.rank_analysis(c["v"], rtol=1.0), ValueError, "rtol"),
    ("rank-rtol-str", lambda c: flapcli.rank_analysis(c["v"], rtol="1e-8"), TypeError, "rtol"),
    ("rank-timing", lambda c: flapcli.rank_analysis(c["v"], timing="late"), ValueError, "timing"),
    ("rank-vehicle", lambda c: flapcli.rank_analysis("paper.yaml"), TypeError, "vehicle"),
    ("rank-neg-mass", lambda c: flapcli.rank_analysis(rep(c["v"], mass=-1.0)), ValueError, "vehicle.mass"),
    (
        "rank-stability-type",
        lambda c: flapcli.rank_analysis(c["v"], stability=[[0.0]]),
        TypeError,
        "stability",
    ),
    (
        "rank-stability-shape",
        lambda c: flapcli.rank_analysis(
            c["v"], stability=flapcli.StabilityDerivatives(__import__("numpy").zeros((3, 3)))
        ),
        ValueError,
        "stability",
    ),
    (
        "rank-stability-nan",
        lambda c: flapcli.rank_analysis(
            c["v"], stability=flapcli.StabilityDerivatives(__import__("numpy").full((6, 6), NAN))
        ),
        ValueError,
        "stability",
    ),
    # ---------------------------------------------------------------- hover_state_space
    ("ss-scheme", lambda c: flapcli.hover_state_space(c["v"], scheme="warp"), ValueError, "scheme"),
    ("ss-scheme-list", lambda c: flapcli.hover_state_space(c["v"], scheme=["bias"]), TypeError, "scheme"),
    ("ss-timing", lambda c: flapcli.hover_state_space(c["v"], timing=None), TypeError, "timing"),
    ("ss-vehicle", lambda c: flapcli.hover_state_space(42), TypeError, "vehicle"),
    # ---------------------------------------------------------------- stability_derivatives
    ("stab-dv-0", lambda c: flapcli.stability_derivatives(c["v"], dv=0.0), ValueError, "dv"),
    ("stab-dw-nan", lambda c: flapcli.stability_derivatives(c["v"], dw=NAN), ValueError, "dw"),
    (
        "stab-elements-float",
        lambda c: flapcli.stability_derivatives(c["v"], n_elements=12.5),
        TypeError,
        "n_elements",
    ),
    (
        "stab-elements-1",
        lambda c: flapcli.stability_derivatives(c["v"], n_elements=1),
        ValueError,
        "n_elements",
    ),
    (
        "stab-nodes-0",
        lambda c: flapcli.stability_derivatives(c["v"], nodes_per_segment=0),
        ValueError,
        "nodes_per_segment",
    ),
    ("stab-model", lambda c: flapcli.stability_derivatives(c["v"], model="cfd"), ValueError, "model"),
    ("stab-vehicle", lambda c: flapcli.stability_derivatives(None), TypeError, "vehicle"),
    # ---------------------------------------------------------------- hover_frequency
    ("hf-path", lambda c: flapcli.hover_frequency("paper.yaml"), TypeError, "vehicle"),
    ("hf-neg-mass", lambda c: flapcli.hover_frequency(rep(c["v"], mass=-9e-5)), ValueError, "vehicle.mass"),
    ("hf-k", lambda c: flapcli.hover_frequency(c["v"], k=3.0), TypeError, "k:"),
    # ---------------------------------------------------------------- simulate
    ("sim-duration-nan", lambda c: _sim(c, duration=NAN), ValueError, "duration"),
    ("sim-duration-neg", lambda c: _sim(c, duration=-1.0), ValueError, "duration"),
    ("sim-duration-0", lambda c: _sim(c, duration=0.0), ValueError, "duration"),
    ("sim-duration-inf", lambda c: _sim(c, duration=INF), ValueError, "duration"),
    ("sim-duration-str", lambda c: _sim(c, duration="1 s"), TypeError, "duration"),
    ("sim-duration-long", lambda c: _sim(c, duration=1e6), ValueError, "duration"),
    ("sim-vehicle", lambda c: _sim(c, vehicle="paper.yaml"), TypeError, "vehicle"),
    ("sim-neg-mass", lambda c: _sim(c, vehicle=rep(c["v"], mass=-1.0)), ValueError, "vehicle.mass"),
    ("sim-controller-none", lambda c: _sim(c, controller=None), TypeError, "controller"),
    ("sim-controller-str", lambda c: _sim(c, controller="wingbeat"), TypeError, "controller"),
    ("sim-initial-type", lambda c: _sim(c, initial={"position": (0, 0, 0)}), TypeError, "initial"),
    ("sim-initial-1", lambda c: _sim(c, initial=c["IC"](position=(0.0,))), ValueError, "initial.position"),
    (
        "sim-initial-4",
        lambda c: _sim(c, initial=c["IC"](velocity=(0.0,) * 4)),
        ValueError,
        "initial.velocity",
    ),
    (
        "sim-initial-nan",
        lambda c: _sim(c, initial=c["IC"](rates=(NAN, 0.0, 0.0))),
        ValueError,
        "initial.rates",
    ),
    (
        "sim-initial-str",
        lambda c: _sim(c, initial=c["IC"](position="origin")),
        TypeError,
        "initial.position",
    ),
    ("sim-settings-type", lambda c: _sim(c, settings={"model": "truth"}), TypeError, "settings"),
    (
        "sim-steps-0",
        lambda c: _sim(c, settings=c["S"](steps_per_cycle=0)),
        ValueError,
        "settings.steps_per_cycle",
    ),
    (
        "sim-steps-float",
        lambda c: _sim(c, settings=c["S"](steps_per_cycle=48.0)),
        TypeError,
        "settings.steps_per_cycle",
    ),
    (
        "sim-elements-float",
        lambda c: _sim(c, settings=c["S"](blade_elements=12.5)),
        TypeError,
        "settings.blade_elements",
    ),
    (
        "sim-elements-big",
        lambda c: _sim(c, settings=c["S"](blade_elements=10_000)),
        ValueError,
        "settings.blade_elements",
    ),
    ("sim-model", lambda c: _sim(c, settings=c["S"](model="cfd")), ValueError, "settings.model"),
    (
        "sim-tilt-nan",
        lambda c: _sim(c, settings=c["S"](max_tilt_deg=NAN)),
        ValueError,
        "settings.max_tilt_deg",
    ),
    ("sim-record-0", lambda c: _sim(c, settings=c["S"](record_every=0)), ValueError, "settings.record_every"),
    ("sim-progress", lambda c: _sim(c, progress=5), TypeError, "progress"),
    ("sim-should-stop", lambda c: _sim(c, should_stop=True), TypeError, "should_stop"),
    ("sim-sink", lambda c: _sim(c, sink="file.csv"), TypeError, "sink"),
    ("sim-keep-every-0", lambda c: _sim(c, keep_every=0), ValueError, "keep_every"),
    ("sim-keep-every-float", lambda c: _sim(c, keep_every=1.5), TypeError, "keep_every"),
    # ---------------------------------------------------------------- fly, build_controller
    ("fly-path", lambda c: flapcli.fly("configs/hover.yaml"), TypeError, "mission: expected a Mission"),
    (
        "fly-duration-neg",
        lambda c: flapcli.fly(rep(c["mission"], duration=-1.0)),
        ValueError,
        "mission.duration",
    ),
    (
        "fly-duration-nan",
        lambda c: flapcli.fly(rep(c["mission"], duration=NAN)),
        ValueError,
        "mission.duration",
    ),
    (
        "fly-neg-mass",
        lambda c: flapcli.fly(rep(c["mission"], vehicle=rep(c["v"], mass=-1.0))),
        ValueError,
        "mission.vehicle.mass",
    ),
    (
        "fly-steps-0",
        lambda c: flapcli.fly(rep(c["mission"], settings=c["S"](steps_per_cycle=0))),
        ValueError,
        "mission.simulation.steps_per_cycle",
    ),
    (
        "fly-initial-1",
        lambda c: flapcli.fly(rep(c["mission"], initial=c["IC"](position=(0.0,)))),
        ValueError,
        "mission.initial.position",
    ),
    (
        "fly-keep-every",
        lambda c: flapcli.fly(c["mission"], controller=c["ctl"], keep_every=-2),
        ValueError,
        "keep_every",
    ),
    ("build-path", lambda c: flapcli.build_controller("configs/hover.yaml"), TypeError, "mission"),
    (
        "build-vehicle",
        lambda c: flapcli.build_controller(rep(c["mission"], vehicle="paper.yaml")),
        TypeError,
        "mission.vehicle",
    ),
    # ---------------------------------------------------------------- run_sweep
    (
        "sweep-path",
        lambda c: flapcli.run_sweep("configs/sweep_wing.yaml"),
        TypeError,
        "spec: expected a SweepSpec",
    ),
    ("sweep-workers-0", lambda c: flapcli.run_sweep(c["sweep"], workers=0), ValueError, "workers"),
    ("sweep-workers-float", lambda c: flapcli.run_sweep(c["sweep"], workers=2.0), TypeError, "workers"),
    ("sweep-samples-0", lambda c: flapcli.run_sweep(rep(c["sweep"], samples=0)), ValueError, "spec.samples"),
    ("sweep-seed-neg", lambda c: flapcli.run_sweep(rep(c["sweep"], seed=-1)), ValueError, "spec.seed"),
    ("sweep-design", lambda c: flapcli.run_sweep(rep(c["sweep"], design="star")), ValueError, "spec.design"),
    ("sweep-base", lambda c: flapcli.run_sweep(rep(c["sweep"], base="paper.yaml")), TypeError, "spec.base"),
    (
        "sweep-base-mass",
        lambda c: flapcli.run_sweep(rep(c["sweep"], base=rep(c["v"], mass=-1.0))),
        ValueError,
        "spec.base.mass",
    ),
    ("sweep-dask", lambda c: flapcli.run_sweep(c["sweep"], dask_address=8786), TypeError, "dask_address"),
    # ---------------------------------------------------------------- optimize
    (
        "opt-metric",
        lambda c: optimize(_problem("banana"), base_vehicle=c["v"]),
        ValueError,
        "unknown metric 'banana'",
    ),
    (
        "opt-constraint-metric",
        lambda c: optimize(
            rep(c["opt"], constraints=(rep(c["opt"].constraints[0], metric="hover_freq"),)),
        ),
        ValueError,
        "unknown metric 'hover_freq'",
    ),
    ("opt-type", lambda c: optimize("configs/min_power.yaml"), TypeError, "problem: expected"),
    ("opt-base", lambda c: optimize(_problem(), base_vehicle="paper.yaml"), TypeError, "base_vehicle"),
    (
        "opt-base-mass",
        lambda c: optimize(_problem(), base_vehicle=rep(c["v"], mass=-1.0)),
        ValueError,
        "base_vehicle.mass",
    ),
    (
        "opt-spec-base",
        lambda c: optimize(rep(c["opt"], base=rep(c["v"], mass=NAN))),
        ValueError,
        "problem.base.mass",
    ),
    ("opt-workers", lambda c: optimize(_problem(), base_vehicle=c["v"], workers=0), ValueError, "workers"),
    (
        "opt-bounds-nan",
        lambda c: optimize(_problem(low=NAN), base_vehicle=c["v"]),
        ValueError,
        "wing.length: need finite low < high",
    ),
    (
        "opt-bounds-order",
        lambda c: optimize(_problem(low=0.02, high=0.01), base_vehicle=c["v"]),
        ValueError,
        "wing.length: need finite low < high",
    ),
    (
        "opt-landscape",
        lambda c: optimize(_problem(), base_vehicle=c["v"], landscape_points=-1),
        ValueError,
        "landscape_points",
    ),
    (
        "opt-evaluate",
        lambda c: optimize(_problem(), base_vehicle=c["v"], evaluate="sweep"),
        TypeError,
        "evaluate",
    ),
    ("opt-progress", lambda c: optimize(_problem(), base_vehicle=c["v"], progress=1), TypeError, "progress"),
    (
        "opt-public-metric",
        lambda c: flapcli.optimize(_problem("hover_powr_W"), base_vehicle=c["v"]),
        ValueError,
        "unknown metric",
    ),
    ("opt-public-type", lambda c: flapcli.optimize(None), TypeError, "problem: expected"),
    # ---------------------------------------------------------------- sobol_indices
    (
        "sobol-params-str",
        lambda c: flapcli.sobol_indices("mass", {"m": [1.0] * 24}, 8),
        TypeError,
        "parameters",
    ),
    (
        "sobol-params-empty",
        lambda c: flapcli.sobol_indices((), {"m": [1.0] * 16}, 8),
        ValueError,
        "parameters",
    ),
    ("sobol-results", lambda c: flapcli.sobol_indices(("mass",), [1.0] * 24, 8), TypeError, "results"),
    (
        "sobol-samples-float",
        lambda c: flapcli.sobol_indices(("mass",), {"m": [1.0] * 24}, 8.0),
        TypeError,
        "samples",
    ),
    (
        "sobol-samples-0",
        lambda c: flapcli.sobol_indices(("mass",), {"m": [1.0] * 24}, 0),
        ValueError,
        "samples",
    ),
    (
        "sobol-seed-neg",
        lambda c: flapcli.sobol_indices(("mass",), {"m": [1.0] * 24}, 8, seed=-1),
        ValueError,
        "seed",
    ),
    (
        "sobol-conf-nan",
        lambda c: flapcli.sobol_indices(("mass",), {"m": [1.0] * 24}, 8, conf_level=NAN),
        ValueError,
        "conf_level",
    ),
    (
        "sobol-conf-1",
        lambda c: flapcli.sobol_indices(("mass",), {"m": [1.0] * 24}, 8, conf_level=1.0),
        ValueError,
        "conf_level",
    ),
    ("load-file-int", lambda c: flapcli.load_file(7, "vehicle"), TypeError, "path"),
    ("load-file-kind", lambda c: flapcli.load_file(CONFIGS / "hover.yaml", "banana"), ValueError, "kind"),
    # ---------------------------------------------------------------- files and Python data
    ("load-vehicle-int", lambda c: flapcli.load_vehicle(123), TypeError, "path: expected a file path"),
    ("load-vehicle-none", lambda c: flapcli.load_vehicle(None), TypeError, "path"),
    (
        "load-vehicle-missing",
        lambda c: flapcli.load_vehicle("/nonexistent/v.yaml"),
        ConfigError,
        "file not found",
    ),
    ("load-mission-int", lambda c: flapcli.load_mission(1.5), TypeError, "path"),
    ("load-sweep-none", lambda c: flapcli.load_sweep(None), TypeError, "path"),
    ("load-optimize-list", lambda c: flapcli.load_optimize(["a.yaml"]), TypeError, "path"),
    (
        "load-mission-as-vehicle",
        lambda c: flapcli.load_vehicle(CONFIGS / "hover.yaml"),
        ConfigError,
        "mission",
    ),
    ("make-vehicle-str", lambda c: flapcli.make_vehicle("paper.yaml"), TypeError, "data: expected a mapping"),
    ("make-vehicle-neg", lambda c: flapcli.make_vehicle(mass="-1 mg"), ConfigError, "mass"),
    ("make-mission-str", lambda c: flapcli.make_mission("hover.yaml"), TypeError, "data: expected a mapping"),
    ("make-mission-base", lambda c: flapcli.make_mission({"duration": "1 s"}, base=3), TypeError, "base"),
    (
        "make-mission-duration",
        lambda c: flapcli.make_mission({"vehicle": str(CONFIGS / "paper_vehicle.yaml"), "duration": "-1 s"}),
        ConfigError,
        "duration",
    ),
]


def test_the_corpus_covers_every_public_function():
    called = " ".join(__import__("inspect").getsource(row[1]) for row in ROWS)
    functions = [
        n
        for n in flapcli.__all__
        if n[0].islower() and callable(getattr(flapcli, n)) and n != "paper_vehicle"
    ]
    missing = [
        n for n in functions if f"flapcli.{n}(" not in called and not (n == "simulate" and "_sim(" in called)
    ]
    assert not missing, missing
    assert len(ROWS) >= 60 and len({r[0] for r in ROWS}) == len(ROWS)


@pytest.mark.parametrize("call, exc, fragment", [r[1:] for r in ROWS], ids=[r[0] for r in ROWS])
def test_misuse_is_refused_naming_the_argument(ctx, call, exc, fragment):
    with pytest.raises(exc) as info:
        call(ctx)
    assert fragment in str(info.value), str(info.value)


def test_valid_calls_still_work(ctx):
    """The checks refuse only misuse: the same functions with good arguments answer."""
    v = ctx["v"]
    assert flapcli.control_derivatives(v, numerical=False).omega0 > 0
    assert list(flapcli.rank_analysis(v, schemes=("bias",)).schemes) == ["bias"]
    res = _sim(ctx, duration=0.01, settings=ctx["S"](steps_per_cycle=16, blade_elements=4))
    assert res.t[-1] == pytest.approx(0.01)


# simulate() with each argument wrong in turn (the first rows written for it)
def _hover(v):
    from flapcli.control.open_loop import OpenLoop

    w0 = flapcli.hover_frequency(v)
    return OpenLoop((w0,), (w0,))


V = flapcli.paper_vehicle()


@pytest.mark.parametrize(
    "kwargs, error, words",
    [
        ({"duration": math.nan}, ValueError, "duration"),
        ({"duration": -1.0}, ValueError, "duration"),
        ({"duration": 0.0}, ValueError, "duration"),
        ({"duration": math.inf}, ValueError, "duration"),
        ({"duration": 1e6}, ValueError, "duration"),
        ({"duration": "1 s"}, TypeError, "duration"),
        ({"duration": True}, TypeError, "duration"),
        ({"initial": flapcli.InitialConditions(position=(1.0,))}, ValueError, "initial.position"),
        (
            {"initial": flapcli.InitialConditions(velocity=(0.0, math.nan, 0.0))},
            ValueError,
            "initial.velocity",
        ),
        (
            {"initial": flapcli.InitialConditions(rates=("a", "b", "c"))},
            (TypeError, ValueError),
            "initial.rates",
        ),
        ({"initial": (0.0, 0.0, 0.0)}, TypeError, "initial"),
        ({"settings": flapcli.SimulationSettings(blade_elements=12.0)}, TypeError, "blade_elements"),
        ({"settings": flapcli.SimulationSettings(blade_elements=1)}, ValueError, "blade_elements"),
        ({"settings": flapcli.SimulationSettings(steps_per_cycle=0)}, ValueError, "steps_per_cycle"),
        ({"settings": {"model": "truth"}}, TypeError, "settings"),
        ({"vehicle": dataclasses.replace(V, mass=-90e-6)}, ValueError, "vehicle.mass"),
        ({"vehicle": dataclasses.replace(V, mass=math.nan)}, ValueError, "vehicle.mass"),
        ({"vehicle": dataclasses.replace(V, gravity=0.0)}, ValueError, "vehicle.gravity"),
        ({"vehicle": "paper.yaml"}, TypeError, "vehicle"),
    ],
)
def test_simulate_refuses_bad_arguments_naming_them_keywords(kwargs, error, words):
    args = {"vehicle": V, "duration": 0.01, **kwargs}
    v = args.pop("vehicle")
    ctrl = _hover(V)
    with pytest.raises(error, match=words.replace(".", r"\.")):
        flapcli.simulate(v, ctrl, **args)
