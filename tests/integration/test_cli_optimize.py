"""`flapcli optimize` end to end: the --json contract, the files, optimum.yaml taken by the
other commands, an infeasible problem (exit 1, least-violating design), a Pareto front, bad
input (exit 2, nothing written)."""

import json

import pandas as pd
import pytest
from typer.testing import CliRunner

from flapcli.cli import app
from flapcli.config import load_vehicle, validate_file

from ..conftest import CONFIGS

runner = CliRunner()

CONTRACT = ("status", "objective", "variables", "constraints", "active_bounds", "evaluations")
VARIABLES = "variables:\n  wing.length: {low: 10 mm, high: 20 mm}\n  wing.chord: {low: 3 mm, high: 6 mm}\n"


def _write(tmp_path, body: str, name="o.yaml"):
    (tmp_path / "veh.yaml").write_text((CONFIGS / "paper_vehicle.yaml").read_text())
    f = tmp_path / name
    f.write_text("vehicle: veh.yaml\n" + body)
    return f


def _optimize(f, out, *extra):
    return runner.invoke(app, ["optimize", str(f), "--out", str(out), *extra])


@pytest.fixture(scope="module")
def min_power(tmp_path_factory):
    out = tmp_path_factory.mktemp("opt") / "min-power"
    res = _optimize(CONFIGS / "min_power.yaml", out, "--json")
    return res, out


def test_json_contract(min_power):
    res, _out = min_power
    assert res.exit_code == 0, res.output
    data = json.loads(res.stdout)
    assert set(CONTRACT) <= set(data)
    assert data["status"] == "optimal"
    assert data["objective"] == {"metric": "hover_power_W", "value": pytest.approx(5.0848e-3, rel=1e-4)}
    assert set(data["variables"]) == {"wing.length", "wing.chord"}  # dotted path -> SI value
    assert data["variables"]["wing.length"] == pytest.approx(13.7907e-3, rel=1e-5)
    assert data["variables"]["wing.chord"] == pytest.approx(6e-3, rel=1e-9)
    c = data["constraints"]["hover_frequency_hz"]
    assert set(c) == {"value", "min", "max", "active"}
    assert c["value"] == pytest.approx(110.0, rel=1e-8) and c["min"] == 110.0 and c["max"] is None
    assert c["active"] is True
    assert data["active_bounds"] == {"wing.chord": "high"}
    assert isinstance(data["evaluations"], int) and data["evaluations"] > 0
    assert data["method"] == "slsqp" and data["name"] == "min-power"


def test_files_and_manifest(min_power):
    res, out = min_power
    data = json.loads(res.stdout)
    for name in ("optimum.yaml", "history.csv", "convergence.csv", "summary.json", "manifest.json"):
        assert (out / name).exists(), name
    for name in ("convergence.png", "landscape.png"):
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    history = pd.read_csv(out / "history.csv")
    assert len(history) == data["evaluations"]  # every evaluation, one row each
    assert {"wing.length", "wing.chord", "hover_power_W", "hover_frequency_hz", "feasible"} <= set(history)
    summary = json.loads((out / "summary.json").read_text())
    assert {k: summary[k] for k in CONTRACT} == {k: data[k] for k in CONTRACT}
    man = json.loads((out / "manifest.json").read_text())
    assert man["command"] == "optimize" and man["status"] == "complete" and not man["partial"]
    assert man["seeds"] == {"optimize": 1}
    cfg = man["config_si"]
    assert cfg["variables"]["wing.length"] == {"low": 0.01, "high": 0.02}
    assert cfg["objective"] == {"minimize": "hover_power_W"}
    assert cfg["vehicle"]["mass"] == pytest.approx(90e-6)
    assert man["optimize_status"] == "optimal" and "optimum.yaml" in man["files"]


def test_optimum_yaml_is_a_vehicle_the_other_commands_take(min_power, tmp_path):
    _res, out = min_power
    f = out / "optimum.yaml"
    assert validate_file(f) == ("vehicle", [])
    d = runner.invoke(app, ["derivatives", str(f), "--json", "--out", str(tmp_path / "d")])
    assert d.exit_code == 0, d.output
    dj = json.loads(d.stdout)
    assert dj["hover_frequency_hz"] == pytest.approx(110.0, rel=1e-8)
    assert dj["hover_power_W"] == pytest.approx(json.loads(_res.stdout)["objective"]["value"], rel=1e-9)
    r = runner.invoke(app, ["rank", str(f), "--json", "--out", str(tmp_path / "r")])
    assert r.exit_code == 0, r.output
    v = load_vehicle(f)
    assert v.name == "min-power-optimum" and v.wing.chord == pytest.approx(6e-3)


def test_human_output(tmp_path):
    res = _optimize(CONFIGS / "min_power.yaml", tmp_path / "o")
    assert res.exit_code == 0, res.output
    text = res.stdout
    assert "min-power: optimal (slsqp" in text
    assert "5.08479 mW" in text and "13.7907 mm" in text and "at its high bound" in text
    assert ">= 110 Hz" in text and "active" in text
    assert "optimum.yaml" in text and "landscape.png" in text
    starts = text[text.index("starts:") :].splitlines()[1:]
    # each start of configs/min_power.yaml (4) on its own line, then the verdict
    assert [ln.split(":")[0] for ln in starts[:4]] == [f"  start {k}" for k in range(1, 5)]
    assert all("converged, feasible, 5.08479 mW, optimum 1" in ln for ln in starts[:4])
    assert starts[4] == "  every feasible start reached the same optimum"
    assert max(len(ln) for ln in starts[:5]) <= 80
    assert "no effect" not in res.stderr


def test_a_variable_without_effect_is_warned_and_marked(tmp_path):
    """The attainable pitch moment does not depend on the root's x (issue 21's example): the
    check finds it along x's whole range, and only it."""
    f = _write(
        tmp_path,
        "variables:\n  wing_root.x: {low: -2 mm, high: 2 mm}\n  wing.length: {low: 14 mm, high: 18 mm}\n"
        "objective: {maximize: attainable_My_Nm}\nmethod: slsqp\nstarts: 2\n",
    )
    out = tmp_path / "o"
    res = _optimize(f, out)
    assert res.exit_code == 0, res.output
    assert "warning: o: wing_root.x has no effect; its value is arbitrary" in res.stderr
    assert "wing.length has no effect" not in res.stderr
    assert json.loads((out / "summary.json").read_text())["no_effect"] == ["wing_root.x"]


def test_infeasible_problem_exits_1_with_the_least_violating_design(tmp_path):
    # the smallest wing (10 mm x 3 mm) beats at about 240 Hz: 400 Hz is out of reach
    f = _write(
        tmp_path,
        VARIABLES + "objective: {minimize: hover_power_W}\n"
        "constraints:\n  - {metric: hover_frequency_hz, min: 400}\n",
    )
    out = tmp_path / "o"
    res = _optimize(f, out, "--json")
    assert res.exit_code == 1, res.output
    data = json.loads(res.stdout)
    assert data["status"] == "infeasible"
    assert data["variables"]["wing.length"] == pytest.approx(10e-3, rel=1e-6)
    assert data["variables"]["wing.chord"] == pytest.approx(3e-3, rel=1e-6)
    assert data["active_bounds"] == {"wing.length": "low", "wing.chord": "low"}
    assert data["constraints"]["hover_frequency_hz"]["value"] < 400
    err = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert len(err) == 1 and err[0].startswith("error: o: infeasible") and "least-violating" in err[0]
    text = (out / "optimum.yaml").read_text()
    assert "INFEASIBLE" in text and validate_file(out / "optimum.yaml") == ("vehicle", [])
    man = json.loads((out / "manifest.json").read_text())
    assert man["status"] == "infeasible" and man["optimize_status"] == "infeasible"


def test_pareto_front_writes_pareto_csv_and_figure(tmp_path):
    f = _write(
        tmp_path,
        VARIABLES + "constraints:\n  - {metric: hover_frequency_hz, min: 110}\n"
        "pareto: {objectives: [{minimize: hover_power_W}, {maximize: dMy_deta_persistent}], points: 3}\n",
        name="front.yaml",
    )
    out = tmp_path / "o"
    res = _optimize(f, out, "--json")
    assert res.exit_code == 0, res.output
    data = json.loads(res.stdout)
    assert data["objective"]["metric"] == "hover_power_W" and len(data["pareto"]) == 3
    front = pd.read_csv(out / "pareto.csv")
    assert len(front) == 3 and {"hover_power_W", "dMy_deta_persistent", "dominated"} <= set(front)
    assert (front["status"] == "optimal").all()
    # along the front, more pitch authority costs more power
    s = front.sort_values("dMy_deta_persistent")
    assert s["hover_power_W"].is_monotonic_increasing
    assert (out / "pareto.png").stat().st_size > 10_000
    human = _optimize(f, tmp_path / "h")
    assert "Pareto front" in human.stdout


def test_workers_give_the_same_answer(tmp_path, min_power):
    res = _optimize(CONFIGS / "min_power.yaml", tmp_path / "w", "--json", "--workers", "2")
    assert res.exit_code == 0, res.output
    a, b = json.loads(res.stdout), json.loads(min_power[0].stdout)
    assert {k: a[k] for k in CONTRACT} == {k: b[k] for k in CONTRACT}
    assert json.loads((tmp_path / "w" / "manifest.json").read_text())["inputs"]["workers"] == 2


@pytest.mark.parametrize(
    "args, message",
    [
        (["--workers", "0"], "--workers"),
        (["--workers", "2", "--dask", "tcp://127.0.0.1:1"], "--workers: contradicts --dask"),
        (["--dask", "ucx://127.0.0.1:1"], "--dask"),
        ([], "this is a mission file; flapcli optimize needs an optimisation file"),
    ],
)
def test_bad_input_exit_2_nothing_written(tmp_path, args, message):
    f = CONFIGS / ("min_power.yaml" if args else "paper_mission.yaml")
    out = tmp_path / "o"
    res = _optimize(f, out, *args)
    assert res.exit_code == 2, res.output
    assert message in res.stderr and "Traceback" not in res.output
    assert not out.exists()


def test_every_problem_of_a_bad_file_one_line_each(tmp_path):
    f = _write(
        tmp_path,
        "variables:\n  wing.lenght: {low: 10 mm, high: 20 mm}\n  wing.chord: {low: 6 mm, high: 3 mm}\n"
        "objective: {minimize: hover_power}\nconstraints:\n  - {metric: hover_frequency_hz}\n"
        "method: newton\n",
    )
    out = tmp_path / "o"
    res = _optimize(f, out)
    assert res.exit_code == 2
    lines = [ln for ln in res.stderr.splitlines() if ln.startswith("error: ")]
    keys = ["variables.wing.lenght", "variables.wing.chord", "objective.minimize", "constraints[0]", "method"]
    for k in keys:
        assert sum(f":{k}:" in ln.replace(" ", "") for ln in lines) == 1, (k, lines)
    assert all(ln.startswith(f"error: {f}:") for ln in lines)
    assert all(ln.split(":")[2].strip().isdigit() for ln in lines)  # file:line:key
    assert not out.exists()


def test_unreachable_chord_bound_is_refused_before_anything_runs(tmp_path):
    f = _write(
        tmp_path, "variables:\n  wing.chord: {low: -1 mm, high: 3 mm}\nobjective: {minimize: hover_power_W}\n"
    )
    res = _optimize(f, tmp_path / "o")
    assert res.exit_code == 2 and "variables.wing.chord.low" in res.stderr and "positive" in res.stderr


def test_the_design_guide_quotes_this_output(min_power):
    """docs/guides/design-studies.md quotes `flapcli optimize configs/min_power.yaml --json`."""
    import re

    from ..conftest import ROOT

    text = (ROOT / "docs/guides/design-studies.md").read_text()
    head = "`flapcli optimize configs/min_power.yaml --json` prints, for example:"
    block = re.search(r"```json\n(.*?)```", text[text.index(head) :], flags=re.S).group(1)
    quoted, data = json.loads(block), json.loads(min_power[0].stdout)
    # no_effect (issue 21) is new since README's quote, which this branch may not edit
    assert set(quoted) | {"no_effect"} == set(data)
    assert data["no_effect"] == []  # span and chord both move the power
    # What the problem decides, to the optimiser's accuracy: SLSQP stops at ftol 1e-15 of the
    # scaled objective, so an interior variable agrees to ~sqrt(1e-15) ~ 3e-8 (the chord sits
    # on its bound exactly); 1e-6 leaves room. The objective's value is not compared: it became
    # profile plus induced power (issue 21, 5.0848 mW) while README, which this branch may not
    # edit, still quotes the profile power alone (4.0535 mW); the docs update restores it.
    assert quoted["objective"]["metric"] == data["objective"]["metric"]
    assert quoted["variables"].keys() == data["variables"].keys()
    for path, value in data["variables"].items():
        assert quoted["variables"][path] == pytest.approx(value, rel=1e-6)
    for k in ("status", "active_bounds", "name", "method"):
        assert quoted[k] == data[k], k
    assert quoted["constraints"].keys() == data["constraints"].keys()
    for name, c in data["constraints"].items():
        assert quoted["constraints"][name]["active"] == c["active"], name
        assert quoted["constraints"][name]["value"] == pytest.approx(c["value"], rel=1e-6), name
    # Not compared: the evaluation count and the start the message names, which the machine
    # and the library versions decide (the guide says "for example"); only their form.
    assert isinstance(data["evaluations"], int) and data["evaluations"] > 0
    assert re.fullmatch(r"start \d+: .+", data["message"]), data["message"]
    # and the file the guide shows is the shipped one
    shipped = (CONFIGS / "min_power.yaml").read_text()
    yaml_block = re.search(r"`configs/min_power.yaml`:\n\n```yaml\n(.*?)```", text, flags=re.S).group(1)
    assert yaml_block in shipped


@pytest.mark.slow
def test_flight_metrics_with_a_mission_flown_per_design(tmp_path):
    (tmp_path / "hover.yaml").write_text(
        "vehicle: veh.yaml\nduration: 0.05 s\nwaypoints:\n  - {time: 0 s, position: [0 mm, 0 mm, 0 mm]}\n"
        "controller: {type: wingbeat, allocation: hover}\nsimulation: {model: quasi_steady}\n"
    )
    f = _write(
        tmp_path,
        "variables:\n  mass: {low: 85 mg, high: 95 mg}\nobjective: {minimize: hover_power_W}\n"
        "constraints:\n  - {metric: fly_max_position_error_m, max: 0.01}\n"
        "max_iterations: 1\nfly: hover.yaml\n",
    )
    out = tmp_path / "o"
    res = _optimize(f, out, "--json")
    assert res.exit_code == 0, res.output
    data = json.loads(res.stdout)
    assert data["method"] == "differential_evolution"  # auto: a flight metric is not smooth
    assert data["status"] in ("optimal", "not_converged")
    assert 0 < data["constraints"]["fly_max_position_error_m"]["value"] < 0.01
    assert data["variables"]["mass"] == pytest.approx(85e-6, rel=1e-6)  # the lightest hovers cheapest
    history = pd.read_csv(out / "history.csv")
    assert history["fly_max_position_error_m"].notna().all() and len(history) == data["evaluations"]
    assert not (out / "landscape.png").exists()  # no landscape of flights
    man = json.loads((out / "manifest.json").read_text())
    assert man["config_si"]["fly"]["duration"] == 0.05


def test_interrupted_optimisation_exits_130_and_marks_the_folder_partial(tmp_path, monkeypatch):
    import flapcli.study.optimize

    def interrupted(*args, **kwargs):
        kwargs["progress"](10)  # some designs evaluated, then Ctrl-C
        raise KeyboardInterrupt

    monkeypatch.setattr(flapcli.study.optimize, "optimize", interrupted)
    out = tmp_path / "o"
    res = _optimize(CONFIGS / "min_power.yaml", out)
    assert res.exit_code == 130 and "interrupted" in res.stderr
    man = json.loads((out / "manifest.json").read_text())
    assert man["status"] == "interrupted" and man["partial"] is True
    assert not (out / "optimum.yaml").exists()
