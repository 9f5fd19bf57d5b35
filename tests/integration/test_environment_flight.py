"""Flights in air that moves and behind sensors: neutral settings change nothing, a steady wind
is Galilean, turbulence is its seed, what the controller reads is the true state plus the noise
and delay asked for, and the report carries the environment."""

import json
import math
from dataclasses import replace

import numpy as np
import pytest
from typer.testing import CliRunner

from flapcli import load_mission
from flapcli.cli import app
from flapcli.control.base import RIGHT
from flapcli.control.sensors import MEASURED_COLUMNS, Sensors
from flapcli.control.wingbeat import attitude_error
from flapcli.environment import Environment, Gust, Turbulence
from flapcli.fly_mission import build_controller, fly
from flapcli.report.columns import describe

from ..conftest import CONFIGS

runner = CliRunner()


@pytest.fixture(scope="module")
def hover():
    """A short closed-loop hover (the controller and, with sensors, its readings in the loop)."""
    m = load_mission(CONFIGS / "hover_short.yaml")
    return replace(m, duration=0.3)


@pytest.fixture(scope="module")
def hover_still(hover):
    return fly(hover)


def _same_flight(a, b):
    np.testing.assert_array_equal(a.t, b.t)
    np.testing.assert_array_equal(a.states, b.states)
    np.testing.assert_array_equal(a.wrench, b.wrench)
    np.testing.assert_array_equal(a.wing_phi, b.wing_phi)
    assert [(c.side, c.omega, c.delta, c.eta) for c in a.cycles] == [
        (c.side, c.omega, c.delta, c.eta) for c in b.cycles
    ]
    for k, v in a.commanded.items():
        np.testing.assert_array_equal(v, b.commanded[k])


def test_zero_wind_changes_nothing(hover, hover_still):
    _same_flight(hover_still, fly(replace(hover, environment=Environment(wind=(0.0, 0.0, 0.0)))))


def test_sensors_without_noise_change_nothing(hover, hover_still):
    res = fly(replace(hover, sensors=Sensors(seed=11)))
    _same_flight(hover_still, res)
    assert set(MEASURED_COLUMNS) <= set(res.history_columns())
    assert res.to_dict()["sensors"]["readings"] > 10


def _fly_reading(mission):
    """The flight and what its controller read: (t, mean state) of the right wing's cycles."""
    controller = build_controller(mission)
    return fly(mission, controller=controller), list(controller.readings)


def test_readings_are_the_cycle_means_with_the_noise_and_delay_asked_for(hover):
    """Delay 2 without noise: the reading at the start of the right wing's cycle k is exactly
    the mean over its cycle k - 3 (the one that had just ended two cycles earlier). With noise
    and no delay: reading minus the mean of cycle k - 1 has the standard deviations asked for
    (about 35 readings x 3 components: a sample rms within 0.7 and 1.3 sigma is a chi-square
    bound beyond 1e-4 either side)."""
    res, readings = _fly_reading(replace(hover, sensors=Sensors(delay_cycles=2)))
    right = res.wing_cycles(RIGHT, complete=False)
    index = {c.t_start: c.index for c in right}
    by_index = {c.index: c for c in right}
    assert len(readings) > 20
    for t, y in readings:
        np.testing.assert_array_equal(y, by_index[index[t] - 3].mean_state)
    sigmas = (2e-4, 0.05, math.radians(0.5), math.radians(20))
    res, readings = _fly_reading(replace(hover, sensors=Sensors(*sigmas, seed=3, filter=False)))
    right = res.wing_cycles(RIGHT, complete=False)
    index = {c.t_start: c.index for c in right}
    by_index = {c.index: c for c in right}
    dev = np.array([y - by_index[index[t] - 1].mean_state for t, y in readings])
    for block, sigma in ((dev[:, 0:3], sigmas[0]), (dev[:, 3:6], sigmas[1]), (dev[:, 10:13], sigmas[3])):
        rms = np.sqrt(np.mean(block**2))
        assert 0.7 * sigma < rms < 1.3 * sigma, (rms, sigma)
    # the attitude: the rotation between the quaternion read and the true mean, about 3 axes
    ang = []
    for t, y in readings:
        q_true = by_index[index[t] - 1].mean_state[6:10]
        ang.append(
            np.linalg.norm(attitude_error(y[6:10] / np.linalg.norm(y[6:10]), q_true / np.linalg.norm(q_true)))
        )
    rms = np.sqrt(np.mean(np.square(ang)) / 3)
    assert 0.7 * sigmas[2] < rms < 1.3 * sigmas[2]
    # what the controller read is beside the true state in the history (held between readings)
    cols = res.history_columns()
    k = np.searchsorted(res.t, readings[5][0])
    assert cols["X_meas"][k] == readings[5][1][0]
    assert np.isnan(cols["X_meas"][0])


@pytest.mark.parametrize("model", ["truth", "quasi_steady"])
def test_a_steady_wind_is_galilean(model):
    """Started with the wind's velocity, open loop (the vehicle is unstable open loop, so any
    difference would grow), it moves with the air: position - w t equals the still-air flight
    to 1e-6 m after 0.5 s (round-off, 1e-10 m measured, is what is left)."""
    m = load_mission(CONFIGS / "open_loop_hover.yaml")
    m = replace(m, duration=0.5, settings=replace(m.settings, model=model))
    w = np.array([0.05, 0.3, -0.2])
    still = fly(m)
    moving = fly(
        replace(m, environment=Environment(wind=tuple(w)), initial=replace(m.initial, velocity=tuple(w)))
    )
    assert still.status == moving.status == "ok"
    np.testing.assert_array_equal(still.t, moving.t)
    assert still.t[-1] == pytest.approx(0.5)
    d = moving.position - moving.t[:, None] * w - still.position
    assert np.abs(d).max() < 1e-6
    # and the air mattered: the same start in still air does not move with it
    if model == "truth":
        drift = fly(replace(m, initial=replace(m.initial, velocity=tuple(w))))
        n = min(len(drift.t), len(still.t))  # (the rows may differ: the stroke events move)
        z = drift.t[:n] < 0.4
        X = np.array([np.interp(drift.t[:n][z], still.t, still.position[:, i]) for i in range(3)]).T
        assert np.abs(drift.position[:n][z] - drift.t[:n][z, None] * w - X).max() > 1e-4


def test_turbulence_is_reproduced_by_its_seed():
    m = load_mission(CONFIGS / "open_loop_hover.yaml")
    m = replace(m, duration=0.1)

    def with_seed(seed):
        env = Environment(turbulence=Turbulence(intensity=0.2, length_scale=0.05, seed=seed))
        return fly(replace(m, environment=env))

    a, b, c = with_seed(1), with_seed(1), with_seed(2)
    np.testing.assert_array_equal(a.states, b.states)
    assert np.abs(a.states - c.states).max() > 1e-6
    assert a.to_dict()["environment"]["turbulence"]["seed"] == 1


def test_summary_manifest_and_columns_carry_the_environment(tmp_path):
    (tmp_path / "veh.yaml").write_text((CONFIGS / "paper_vehicle.yaml").read_text())
    (tmp_path / "m.yaml").write_text(
        "vehicle: veh.yaml\nduration: 0.05 s\n"
        "environment:\n  wind: [0 m/s, 0.3 m/s, 0 m/s]\n"
        "  gusts: [{start: 10 ms, duration: 20 ms, velocity: [0, 0, 0.5 m/s], shape: one_minus_cosine}]\n"
        "  turbulence: {intensity: 0.05 m/s, length_scale: 0.1 m, seed: 4}\n"
        "sensors: {position_noise: 0.1 mm, attitude_noise: 0.2 deg, rate_noise: 5 deg/s, seed: 9}\n"
    )
    out = tmp_path / "out"
    res = runner.invoke(
        app, ["fly", str(tmp_path / "m.yaml"), "--out", str(out), "--json", "--format", "csv"]
    )
    assert res.exit_code == 0, res.output
    summary = json.loads((out / "summary.json").read_text())
    env = summary["environment"]
    assert env["wind"] == [0.0, 0.3, 0.0]
    assert env["gusts"][0]["velocity"] == [0.0, 0.0, 0.5] and env["gusts"][0]["shape"] == "one_minus_cosine"
    assert env["turbulence"]["correlation_time_s"] == pytest.approx(0.1 / 0.3)
    assert summary["sensors"]["position_noise"] == pytest.approx(1e-4)
    man = json.loads((out / "manifest.json").read_text())
    assert man["config_si"]["environment"]["wind"] == [0.0, 0.3, 0.0]
    assert man["config_si"]["sensors"]["rate_noise"] == pytest.approx(math.radians(5))
    assert man["seeds"] == {"turbulence": 4, "sensors": 9}
    header = (out / "timeseries.csv").read_text().splitlines()[0].split(",")
    assert set(MEASURED_COLUMNS) <= set(header)
    side = json.loads((out / "columns.json").read_text())["files"]
    for c in MEASURED_COLUMNS:
        assert describe("fly", "timeseries.csv", c)
        assert side["timeseries.csv"][c]["unit"]
    for key in side["summary.json"]:
        assert describe("fly", "summary.json", key), key
    text = runner.invoke(
        app, ["fly", str(tmp_path / "m.yaml"), "--out", str(tmp_path / "o2"), "--format", "csv"]
    )
    assert "air: wind [0, 0.3, 0] m/s (inertial X, Y, Z), 1 gust(s), turbulence 0.05 m/s rms" in text.stdout
    assert "sensors: noise 0.1 mm, 0 m/s, 0.2 deg, 5 deg/s; delay 0 wingbeat(s); filter on" in text.stdout


def test_the_gust_and_wind_push_the_truth_model_only_while_they_blow():
    """A 1-cosine gust along +Z: before it the flight is the still-air flight exactly; during
    it the air-relative velocity, and so the loads, change."""
    m = load_mission(CONFIGS / "open_loop_hover.yaml")
    m = replace(m, duration=0.1)
    still = fly(m)
    gust = fly(replace(m, environment=Environment(gusts=(Gust(0.05, 0.02, (0.0, 0.0, 0.5)),))))
    before = still.t < 0.05
    np.testing.assert_array_equal(still.states[before], gust.states[before])
    assert np.abs(still.wrench[~before] - gust.wrench[~before]).max() > 1e-6
