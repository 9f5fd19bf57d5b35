"""One source of truth for every input (issue 11): each spec field is documented, accepted by
`flapcli validate`, and round-trips through the exporters; the drifts the issue found stay fixed."""

import math
from dataclasses import replace
from pathlib import Path

import pytest
import yaml

from flapcli.config import (
    ConfigError,
    load_mission,
    load_optimize,
    load_sweep,
    make_mission,
    make_vehicle,
    mission_to_dict,
    optimize_to_dict,
    spec_keys,
    validate_file,
    vehicle_to_dict,
)
from flapcli.config.docs import markdown
from flapcli.control.specs import CONTROLLER_SPECS, WingbeatSpec
from flapcli.mission import Mission
from flapcli.study.optimize import OptimizeSpec, Pareto, VariableRange
from flapcli.study.specs import ParameterRange, SweepSpec
from flapcli.study.sweep import auto_batch_size
from flapcli.vehicle import Limits, Scaling, Vehicle, paper_vehicle

from ..conftest import CONFIGS, ROOT

DOCS = ROOT / "docs" / "reference" / "configuration.md"


def test_configuration_doc_is_generated_from_the_specs():
    """A key documented but not accepted (or the reverse) cannot happen: the tables are the specs."""
    assert DOCS.read_text() == markdown(), (
        "run: python -m flapcli.config.docs > docs/reference/configuration.md"
    )


@pytest.mark.parametrize(
    "cls",
    [Vehicle, Mission, SweepSpec, ParameterRange, OptimizeSpec, VariableRange, *CONTROLLER_SPECS.values()],
)
def test_every_spec_key_is_documented(cls):
    text = DOCS.read_text()
    prefix = "controller." if cls in CONTROLLER_SPECS.values() else ""
    prefix = "parameters.PATH." if cls is ParameterRange else prefix
    prefix = "variables.PATH." if cls is VariableRange else prefix
    for key in spec_keys(cls):
        assert f"`{prefix}{key}`" in text, key


def _full_vehicle() -> Vehicle:
    """Every optional vehicle field set away from its default."""
    v = paper_vehicle()
    return replace(
        v,
        air_density=1.1,
        gravity=9.7,
        inertia=(1.6e-9, 1.5e-9, 2.0e-9),
        limits=Limits(
            delta_max_fraction=0.2, omega_min=600.0, omega_max=900.0, omega_range_fraction=0.25, eta_max=0.15
        ),
        scaling=Scaling(force=1e-3, moment=2e-5, bobweight_travel=1e-3),
        air_viscosity=1.7e-5,
        description="every field",
    )


def test_vehicle_round_trips_and_validates(tmp_path):
    v = _full_vehicle()
    d = vehicle_to_dict(v)
    assert make_vehicle(d) == v
    f = tmp_path / "v.yaml"
    f.write_text(yaml.safe_dump(d))
    assert validate_file(f) == ("vehicle", [])


def _full_mission(tmp_path: Path) -> dict:
    (tmp_path / "veh.yaml").write_text((CONFIGS / "paper_vehicle.yaml").read_text())
    return {
        "name": "every-key",
        "description": "all of them",
        "vehicle": "veh.yaml",
        "duration": "2 s",
        "initial": {
            "position": ["1 mm", "2 mm", "3 mm"],
            "attitude_deg": [1, 2, 3],
            "velocity": ["1 mm/s", "0 m/s", "0 m/s"],
            "rates": ["1 deg/s", "0 rad/s", "0 rad/s"],
            "on_orbit": False,
        },
        "waypoints": [
            {"time": "0 s", "position": [0, 0, 0]},
            {"time": "1 s", "position": ["0 mm", "10 mm", "0 mm"], "heading": "-90 deg"},
        ],
        "controller": {
            "type": "wingbeat",
            "allocation": "scheduled",
            "weights": {
                "position": "2 mm",
                "velocity": "20 mm/s",
                "heading": "4 deg",
                "tilt": "5 deg",
                "rate": "2 rad/s",
                "integral": 0.003,
                "phase": "0.2 rad",
                "Fx": "0.2 mN",
                "Fz": "40 uN",
                "Mx": "40 nN*m",
                "My": "20 nN*m",
                "nu": "3 rad/s",
            },
            "feedback": {"integral": False},
            "phase_yaw": 8e-7,
        },
        "simulation": {
            "model": "quasi_steady",
            "blade_elements": 8,
            "steps_per_cycle": 40,
            "max_tilt_deg": 60,
            "ground_altitude": "-0.2 m",
            "max_speed": "5 m/s",
            "record_every": 2,
        },
    }


def test_mission_every_key_is_accepted_read_and_round_trips(tmp_path):
    data = _full_mission(tmp_path)
    f = tmp_path / "m.yaml"
    f.write_text(yaml.safe_dump(data))
    assert validate_file(f) == ("mission", [])
    m = load_mission(f)
    c = m.controller
    assert c.weights.position == pytest.approx(2e-3) and c.weights.Mx == pytest.approx(4e-8)
    assert c.weights.heading == pytest.approx(math.radians(4)) and not c.feedback.integral
    assert m.initial.rates[0] == pytest.approx(math.radians(1)) and m.settings.ground_altitude == -0.2
    assert m.waypoints[1].heading == pytest.approx(-math.pi / 2)
    again = make_mission(mission_to_dict(m) | {"vehicle": mission_to_dict(m)["vehicle"]})
    assert replace(again, vehicle_source="", vehicle_path_escapes=False) == replace(
        m, vehicle_source="", vehicle_path_escapes=False
    )


def test_open_loop_keys_round_trip(tmp_path):
    data = _full_mission(tmp_path)
    data["controller"] = {
        "type": "open_loop",
        "omega": ["120 Hz", "121 Hz"],
        "delta_R": "10 rad/s",
        "eta_L": ["1 deg", "2 deg"],
    }
    data.pop("waypoints")
    m = make_mission(data, base=tmp_path)
    assert m.controller.per_wing("omega", "L") == pytest.approx((2 * math.pi * 120, 2 * math.pi * 121))
    assert m.controller.per_wing("delta", "L") is None and m.controller.delta_R == (10.0,)
    assert make_mission(mission_to_dict(m), base=tmp_path).controller == m.controller


# --------------------------------------------------------------------------- the bugs
def _write_mission(tmp_path, controller: str) -> Path:
    (tmp_path / "veh.yaml").write_text((CONFIGS / "paper_vehicle.yaml").read_text())
    f = tmp_path / "m.yaml"
    f.write_text(
        "vehicle: veh.yaml\nduration: 1 s\nwaypoints:\n  - {time: 0 s, position: [0, 0, 0]}\n"
        f"controller: {controller}\n"
    )
    return f


def test_readme_scaling_key_is_accepted(tmp_path):
    f = tmp_path / "v.yaml"
    f.write_text(
        (CONFIGS / "paper_vehicle.yaml").read_text()
        + "scaling: {force: 1 mN, moment: 10 uN*m, bobweight_travel: 1 mm}\n"
    )
    assert validate_file(f) == ("vehicle", [])


@pytest.mark.parametrize(
    "controller, message",
    [
        ("{type: wingbeat, weights: {position: 3 deg}}", "not a length"),
        ("{type: wingbeat, weights: {position: banana}}", "cannot read"),
        ("{type: wingbeat, weights: 5}", "expected a mapping"),
        ("{type: wingbeat, weights: {position: 0}}", "must be positive"),
        ("{type: wingbeat, feedback: nope}", "expected a mapping"),
        ("{type: wingbeat, feedback: {integral: 3}}", "true or false"),
        ("{type: wingbeat, lqr: {q: 1}}", "unknown key"),
        ("{type: wingbeat, position_bandwidth: 3}", "unknown key"),
        ("{type: wingbeat, integral: true}", "unknown key"),
        ("{type: wingbeat, weights: {positon: 1 mm}}", "did you mean 'position'"),
        ("{type: wingbeat, allocation: greedy}", "hover, scheduled"),
    ],
)
def test_controller_options_are_checked_at_load(tmp_path, controller, message):
    f = _write_mission(tmp_path, controller)
    kind, problems = validate_file(f)
    assert kind == "mission" and problems
    assert any(message in str(p) for p in problems), problems
    with pytest.raises(ConfigError):
        load_mission(f)


def test_weights_with_units_reach_the_controller(tmp_path):
    """`position: 1 mm` was a traceback in the controller; now a length, read as 1e-3 m."""
    m = load_mission(_write_mission(tmp_path, "{type: wingbeat, weights: {position: 1 mm}, phase_yaw: 8e-7}"))
    assert isinstance(m.controller, WingbeatSpec)
    assert m.controller.weights.position == pytest.approx(1e-3) and m.controller.phase_yaw == 8e-7


def test_sweep_batch_size_defaults_to_automatic():
    """config.py used to default batch_size to 512, making a 16-flight sweep a single task."""
    s = load_sweep(CONFIGS / "monte_carlo.yaml")
    assert s.batch_size == 0
    assert auto_batch_size(s, 16, 2) == 1  # flights: one design per task, so 2 workers share them


def test_no_document_users_lack_is_cited():
    for p in [ROOT / "README.md", *(ROOT / "flapcli").rglob("*.py"), *(ROOT / "docs").rglob("*.md")]:
        assert "MODEL.md" not in p.read_text(), p


def test_ci_runs_the_lint_gates_before_the_tests():
    ci = (ROOT / ".ci" / "run").read_text()
    lines = [ln.strip() for ln in ci.splitlines()]
    i_check = next(i for i, ln in enumerate(lines) if ln.startswith("ruff check"))
    i_fmt = next(i for i, ln in enumerate(lines) if ln.startswith("ruff format --check"))
    i_mypy = next(i for i, ln in enumerate(lines) if ln.startswith("mypy"))
    i_test = next(i for i, ln in enumerate(lines) if ln.startswith("python -m pytest"))
    assert max(i_check, i_fmt, i_mypy) < i_test


# --------------------------------------------------------------------------- optimisation files
def _full_optimize(tmp_path: Path) -> Path:
    """An optimisation file with every key set away from its default."""
    (tmp_path / "veh.yaml").write_text((CONFIGS / "paper_vehicle.yaml").read_text())
    (tmp_path / "hover.yaml").write_text(
        "vehicle: veh.yaml\nduration: 0.05 s\nwaypoints:\n  - {time: 0 s, position: [0, 0, 0]}\n"
    )
    f = tmp_path / "o.yaml"
    f.write_text(
        "name: every-key\ndescription: all of them\nvehicle: veh.yaml\n"
        "variables:\n  wing.length: {low: 10 mm, high: 20 mm}\n  wing_root.z: {low: -0.5 mm, high: 0.5 mm}\n"
        "  wing.alpha: {low: 30 deg, high: 60 deg}\n"
        "constraints:\n  - {metric: hover_frequency_hz, min: 110, max: 140}\n"
        "  - {metric: fly_max_position_error_m, max: 0.002}\n"
        "method: differential_evolution\nseed: 7\nstarts: 3\nmax_iterations: 20\n"
        "pareto: {objectives: [{minimize: hover_power_W}, {maximize: attainable_My_Nm}], points: 4}\n"
        "fly: hover.yaml\n"
    )
    return f


def test_optimize_every_key_is_read_and_round_trips(tmp_path):
    f = _full_optimize(tmp_path)
    assert validate_file(f) == ("optimize", [])
    s = load_optimize(f)
    assert [(v.path, v.low, v.high) for v in s.variables] == [
        ("wing.length", 0.01, 0.02),
        ("wing_root.z", -0.0005, 0.0005),
        ("wing.alpha", pytest.approx(math.radians(30)), pytest.approx(math.radians(60))),
    ]
    assert s.constraints[0].min == 110 and s.constraints[0].max == 140 and s.constraints[1].min is None
    assert (s.method, s.seed, s.starts, s.max_iterations) == ("differential_evolution", 7, 3, 20)
    assert isinstance(s.pareto, Pareto) and s.pareto.points == 4
    assert s.objective is None and s.problem.objective == s.pareto.objectives[0]
    assert s.metric_groups[-1] == "fly" and s.mission.duration == 0.05
    assert s.description == "all of them" and s.base.wing.length == 0.015
    # SI data that reads back to the same spec (vehicle and mission inline)
    g = tmp_path / "again.yaml"
    g.write_text(yaml.safe_dump(optimize_to_dict(s), sort_keys=False))  # variables keep their order
    again = load_optimize(g)
    strip = {"vehicle_source": "", "vehicle_path_escapes": False}
    assert replace(again, mission=replace(again.mission, **strip)) == replace(
        s, mission=replace(s.mission, **strip)
    )


def test_optimize_defaults_are_the_problem_defaults(tmp_path):
    """The file spec takes its defaults from the library's problem, not a copy of them."""
    from flapcli.study.optimize import OptimizeProblem, Variable

    s = load_optimize(CONFIGS / "min_power.yaml")
    lib = OptimizeProblem(variables=(Variable("mass", 1e-5, 2e-5),), objective=s.objective)
    assert (s.starts, s.max_iterations) == (lib.starts, lib.max_iterations)
    assert s.problem.constraints == s.constraints and s.problem.name == "min-power"
