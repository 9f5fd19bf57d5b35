"""Acceptance (issue 19 items 1, 6, 7; issue 23 item 1): a controller designed for one vehicle
flies another; a sweep designs its flown controller once (fly_design: nominal) and gives the
same rows on one worker, two workers and Dask; a flight that settles with its wings out of phase
is reported degraded.

Every hover here starts with a small asymmetric kick (:data:`KICK`: a tilt and a body rate), so
that a mirror-symmetric simulation cannot hide a loop that does not hold.
"""

import json
import math
import shutil

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from flapcli.cli import app
from flapcli.config import load_mission

from ..conftest import CONFIGS, KICK_YAML

runner = CliRunner()


def _vehicle(tmp_path, name="veh.yaml", mass_mg=None):
    text = (CONFIGS / "paper_vehicle.yaml").read_text()
    if mass_mg is not None:
        text = text.replace("mass: 90 mg", f"mass: {mass_mg!r} mg")
        assert f"mass: {mass_mg!r} mg" in text
    (tmp_path / name).write_text(text)
    return tmp_path / name


def _hover(tmp_path, name="hover.yaml", duration="0.5 s", controller="{type: wingbeat}", vehicle="veh.yaml"):
    f = tmp_path / name
    f.write_text(
        f"vehicle: {vehicle}\nduration: {duration}\nwaypoints:\n  - {{time: 0 s, position: [0, 0, 0]}}\n"
        f"controller: {controller}\n{KICK_YAML}"
    )
    return f


def _fly_cli(tmp_path, path, out="out"):
    res = runner.invoke(app, ["fly", str(path), "--json", "--out", str(tmp_path / out), "--format", "none"])
    assert res.exit_code == 0, res.output
    return json.loads(res.stdout), res.stderr


def _mission_designed_for_paper(tmp_path, feedback="", tail=""):
    """The paper mission flying ``flown.yaml`` with the controller designed for ``paper.yaml``
    (both written by the caller), its controller given ``feedback`` and ``tail`` appended."""
    text = (CONFIGS / "paper_mission.yaml").read_text()
    text = text.replace("vehicle: paper_vehicle.yaml", "vehicle: flown.yaml")
    extra = f", feedback: {feedback}" if feedback else ""
    text = text.replace(
        "controller: {type: wingbeat, allocation: hover}",
        "controller: {type: wingbeat, allocation: hover, design_vehicle: paper.yaml" + extra + "}",
    )
    f = tmp_path / "mission.yaml"
    f.write_text(text + tail)
    return f


def test_design_vehicle_equal_to_the_flown_one_changes_nothing(tmp_path):
    """design_vehicle naming the flown vehicle (as a file, and inline) designs the same
    controller: the flight is bit-identical to the one without it."""
    from flapcli.config import mission_to_dict
    from flapcli.fly_mission import fly

    _vehicle(tmp_path)
    plain = load_mission(_hover(tmp_path, "a.yaml"))
    named = load_mission(_hover(tmp_path, "b.yaml", controller="{type: wingbeat, design_vehicle: veh.yaml}"))
    assert named.controller.design_vehicle == plain.vehicle
    # the resolved mission carries the design vehicle inline (a manifest reads back to it)
    assert mission_to_dict(named)["controller"]["design_vehicle"]["mass"] == pytest.approx(90e-6)
    a, b = fly(plain), fly(named)
    assert a.status == b.status == "ok"
    assert np.array_equal(a.states, b.states) and np.array_equal(a.t, b.t)
    sa, sb = a.to_dict(), b.to_dict()
    for k in ("max_position_error_m", "max_attitude_error_deg", "trim_frequency_hz", "max_rocking_deg"):
        assert sa[k] == sb[k], k


def test_design_vehicle_is_checked_like_a_vehicle(tmp_path):
    """A design vehicle that does not exist, or is not a vehicle, is one clear line naming the
    mission file and the key, exit status 2."""
    _vehicle(tmp_path)
    f = _hover(tmp_path, controller="{type: wingbeat, design_vehicle: missing.yaml}")
    res = runner.invoke(app, ["validate", str(f)])
    assert res.exit_code == 2
    assert "controller.design_vehicle" in res.output and "missing.yaml" in res.output
    assert "Traceback" not in res.output
    f = _hover(tmp_path, controller="{type: wingbeat, design_vehicle: {mass: -1 mg}}")
    res = runner.invoke(app, ["validate", str(f)])
    assert res.exit_code == 2 and "controller.design_vehicle.mass" in res.output


@pytest.mark.slow
@pytest.mark.parametrize("mass_mg", [99.0, 81.0])
def test_paper_controller_flies_a_vehicle_10_percent_heavier_or_lighter(tmp_path, mass_mg):
    """Issue 19's done-when: the controller designed for the paper vehicle (90 mg) flies the
    paper mission on a vehicle of 99 mg and of 81 mg: ok, position within 10 mm, attitude within
    5 deg. The trim the controller flies is the paper vehicle's (its frequency is not the flown
    vehicle's hover frequency: the integrators make up the 10 % of weight)."""
    _vehicle(tmp_path, "paper.yaml")
    _vehicle(tmp_path, "flown.yaml", mass_mg)
    d, _ = _fly_cli(tmp_path, _mission_designed_for_paper(tmp_path, tail=KICK_YAML))
    assert d["status"] == "ok", d["warnings"]
    assert d["max_position_error_m"] <= 10e-3
    assert d["max_attitude_error_deg"] <= 5.0
    # designed for 90 mg: the trim is the paper vehicle's 120 Hz, not the flown one's
    # (hover frequency scales as sqrt(mass): 125.9 Hz at 99 mg, 113.8 Hz at 81 mg)
    assert d["trim_frequency_hz"] == pytest.approx(120.0, abs=0.5)
    assert abs(d["mean_frequency_hz"] - 120.0 * math.sqrt(mass_mg / 90.0)) < 1.0


ISSUE_19_LOADS = {
    # the left wing's chord 3 % short (3.88 mm against 4 mm): a moment of -1.6e-7 N m about
    # body z from the first wingbeat, which only the wing phase cancels (0.19 rad of it)
    "left_chord_3_percent_short": ("wing_left: {chord: 3.88 mm}\n", ""),
    # a steady 0.3 m/s along +Y the controller is not told (feedback.wind_trim false)
    "unknown_wind": ("", "environment: {wind: [0 m/s, 0.3 m/s, 0 m/s]}\n"),
}


@pytest.mark.slow
@pytest.mark.parametrize("case", sorted(ISSUE_19_LOADS))
def test_paper_controller_flies_loads_it_does_not_know(tmp_path, case):
    """Issue 19's done-when: the controller designed for the paper vehicle flies the paper
    mission ok (position within 10 mm, attitude within 5 deg, wings in phase) on a vehicle whose
    left wing is 3 % short in chord, and in a steady wind it is not told about. The default
    controller estimates both loads (the disturbance observer) and cancels them; without it
    both flights were degraded (7.75 and 5.05 deg)."""
    _vehicle(tmp_path, "paper.yaml")
    wing, environment = ISSUE_19_LOADS[case]
    (tmp_path / "flown.yaml").write_text((CONFIGS / "paper_vehicle.yaml").read_text() + wing)
    f = _mission_designed_for_paper(tmp_path, feedback="{wind_trim: false}", tail=environment)
    d, _ = _fly_cli(tmp_path, f)
    assert d["status"] == "ok", d["warnings"]
    assert d["max_position_error_m"] <= 10e-3
    assert d["max_attitude_error_deg"] <= 5.0
    assert d["max_phase_difference_rad"] < math.pi / 2


@pytest.mark.slow
def test_a_flight_that_settles_in_antiphase_is_degraded(tmp_path):
    """A hover designed with the wing-phase yaw moment of the wrong sign (phase_yaw -8.7e-7 N m/rad
    against the identified +8.7e-7) pushes the phase away from zero: the wings settle half a
    wingbeat apart, where the body rocks at the wingbeat. Reported degraded, with the warning
    'wings flapping out of phase' and the rocking beyond 5 deg peak to peak."""
    _vehicle(tmp_path)
    f = _hover(tmp_path, duration="1.5 s", controller='{type: wingbeat, phase_yaw: "-8.7e-7 N*m/rad"}')
    d, err = _fly_cli(tmp_path, f)
    assert d["status"] == "degraded"
    assert any(w.startswith("wings flapping out of phase") for w in d["warnings"])
    assert "warning: wings flapping out of phase" in err
    assert d["max_phase_difference_rad"] > 0.9 * math.pi  # half a wingbeat apart
    # the same vehicle designed right: in phase and rocking well within the tolerance
    g, _ = _fly_cli(tmp_path, _hover(tmp_path, "good.yaml", duration="1.5 s"), out="good")
    assert g["status"] == "ok" and g["max_phase_difference_rad"] < 0.1 and g["max_rocking_deg"] < 2.0


def _nominal_sweep(tmp_path, fly_design="nominal", samples=3):
    _vehicle(tmp_path)
    _hover(tmp_path, duration="0.4 s")
    f = tmp_path / f"s_{fly_design}.yaml"
    f.write_text(
        f"vehicle: veh.yaml\ndesign: monte_carlo\nsamples: {samples}\nseed: 3\nfly_design: {fly_design}\n"
        "parameters:\n  mass: {low: 81 mg, high: 99 mg}\n  wing.chord: {low: 3.88 mm, high: 4.12 mm}\n"
        "metrics: [{fly: hover.yaml}]\n"
    )
    return f


def _sweep(f, out, *extra):
    res = runner.invoke(app, ["sweep", str(f), "--out", str(out), *extra])
    assert res.exit_code == 0, res.output
    return pd.read_csv(out / "results.csv", keep_default_na=False, na_values=[""])


@pytest.mark.slow
def test_nominal_design_is_made_once_and_flown_by_every_design(tmp_path, monkeypatch):
    """fly_design: nominal designs the controller once (counted), every row flies it (its trim
    frequency is the base vehicle's, the same in every row), and the summary gives flights/s,
    seconds per flight, the share of each status and the tracking-error percentiles."""
    import flapcli.identify as identify

    calls = []
    real = identify.design_wingbeat

    def counted(spec, mission):
        calls.append(mission.vehicle.mass)
        return real(spec, mission)

    monkeypatch.setattr(identify, "design_wingbeat", counted)
    f = _nominal_sweep(tmp_path)
    df = _sweep(f, tmp_path / "one", "--workers", "1")
    assert calls == [pytest.approx(90e-6)]  # once, for the base vehicle
    assert len(df) == 3 and set(df["fly_status"]) == {"ok"}
    assert df["fly_trim_frequency_hz"].nunique() == 1  # one controller, the base's trim
    assert len(set(df["mass"])) == 3
    s = json.loads((tmp_path / "one" / "summary.json").read_text())
    assert s["fly_design"] == "nominal" and s["flights"] == 3
    assert s["flights_per_second"] == pytest.approx(1.0 / s["seconds_per_flight"], rel=1e-12)
    assert s["fly_status_fractions"] == {"ok": 1.0, "degraded": 0.0, "diverged": 0.0}
    p = s["tracking_percentiles"]["fly_max_position_error_m"]
    assert p["p5"] <= p["p50"] <= p["p95"] <= p["p99"] <= df["fly_max_position_error_m"].max()
    stats = pd.read_csv(tmp_path / "one" / "statistics.csv")
    frac = stats.set_index("quantity").loc["fly_fraction_ok"]
    assert frac["kind"] == "fraction" and frac["mean"] == 1.0 and frac["n"] == 3
    assert (tmp_path / "one" / "tracking_errors.png").exists()
    # per design (the default): a controller per row, each with its own vehicle's trim
    calls.clear()
    each = _sweep(_nominal_sweep(tmp_path, "each"), tmp_path / "each", "--workers", "1")
    assert len(calls) == 3 and each["fly_trim_frequency_hz"].nunique() == 3


def _small_tolerance_study(tmp_path, samples=4):
    """configs/tolerance_study.yaml with ``samples`` designs, each flying a short kicked hover
    instead of the paper mission."""
    shutil.copy(CONFIGS / "paper_vehicle.yaml", tmp_path / "paper_vehicle.yaml")
    f = _hover(
        tmp_path,
        "short.yaml",
        duration="0.4 s",
        vehicle="paper_vehicle.yaml",
        controller="{type: wingbeat, feedback: {wind_trim: false}}",
    )
    # the draught and the sensors of paper_mission_draught.yaml
    f.write_text(
        f.read_text() + "environment: {wind: [0, 0, 0.2 m/s]}\n"
        "sensors: {position_noise: 0.1 mm, attitude_noise: 0.2 deg, seed: 1}\n"
    )
    text = (CONFIGS / "tolerance_study.yaml").read_text()
    small = text.replace("samples: 64", f"samples: {samples}")
    small = small.replace("paper_mission_draught.yaml", "short.yaml")
    assert "short.yaml" in small and f"samples: {samples}" in small and "fly_design: nominal" in small
    f = tmp_path / "tolerance_study.yaml"
    f.write_text(small)
    return f


@pytest.mark.slow
def test_tolerance_study_is_the_same_on_one_worker_two_workers_and_dask(tmp_path):
    """A small version of configs/tolerance_study.yaml: the nominal controller is sent to each
    worker once; the rows do not depend on where they ran (bit-identical results.csv), and
    every row flew the one controller (the base vehicle's trim in every row)."""
    distributed = pytest.importorskip("dask.distributed")
    f = _small_tolerance_study(tmp_path)
    # Every run is in this process (its kernels compiled here, or loaded from numba's cache),
    # the two workers forked from it, and Dask's workers processes of their own loading the cache:
    # a kernel compiled in a process and the same kernel loaded from the cache fly bit for bit
    # alike (tests/unit/test_kernel_cache.py; they once differed by 1e-15, and on a clean clone,
    # where this process compiles, every row here did), so the rows cannot depend on which.
    one = _sweep(f, tmp_path / "one", "--workers", "1")
    two = _sweep(f, tmp_path / "two", "--workers", "2")
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0"
    ) as cluster:
        dask = _sweep(f, tmp_path / "dask", "--dask", cluster.scheduler_address)
    text = (tmp_path / "one" / "results.csv").read_text()
    assert (tmp_path / "two" / "results.csv").read_text() == text
    assert (tmp_path / "dask" / "results.csv").read_text() == text
    assert len(one) == len(two) == len(dask) == 4
    assert one["fly_trim_frequency_hz"].nunique() == 1 and one["inertia_scale"].nunique() == 4
    # each flight in its own draught direction, with its own sensor noise
    assert one["fly.wind_heading"].nunique() == 4 and one["fly.seed"].nunique() == 4
    for name in ("one", "two", "dask"):
        s = json.loads((tmp_path / name / "summary.json").read_text())
        assert s["fly_design"] == "nominal" and s["nominal_design_s"] > 0 and s["flights"] == 4


def test_inertia_scale_scales_every_principal_moment(paper):
    """inertia_scale multiplies the inertia the flight and the design use, box or given."""
    from dataclasses import replace

    from flapcli.study.parameters import apply_parameters

    box = paper.inertia_diag
    assert np.array_equal(replace(paper, inertia_scale=1.2).inertia_diag, 1.2 * box)
    given = replace(paper, inertia=(1e-9, 2e-9, 2.5e-9), inertia_scale=0.8)
    assert given.inertia_diag == pytest.approx([0.8e-9, 1.6e-9, 2.0e-9], rel=1e-15)
    assert apply_parameters(paper, {"inertia_scale": 1.1}).inertia_diag == pytest.approx(1.1 * box, rel=1e-15)


def test_mission_parameters_turn_the_wind_and_seed_the_sensors():
    """fly.wind_heading turns the steady wind about the vertical (speed and vertical part kept;
    heading as the waypoints': 0 toward +Z, +90 deg toward -Y); fly.seed seeds the sensors."""
    from flapcli.study.metrics import apply_mission_parameters

    m = load_mission(CONFIGS / "paper_mission_draught.yaml")
    assert m.environment.wind == pytest.approx((0.0, 0.0, 0.2)) and m.sensors.seed == 1
    t = apply_mission_parameters(m, {"fly.wind_heading": math.radians(90.0), "fly.seed": 7.9, "mass": 1.0})
    assert t.environment.wind == pytest.approx((0.0, -0.2, 0.0), abs=1e-15)
    assert t.sensors.seed == 7 and t.sensors.position_noise == m.sensors.position_noise
    assert t.vehicle == m.vehicle  # vehicle paths are not the mission's
    back = apply_mission_parameters(m, {"fly.wind_heading": 0.0})
    assert back.environment.wind == pytest.approx(m.environment.wind, abs=1e-15)


def test_mission_parameters_need_a_mission_that_has_what_they_change(tmp_path):
    _vehicle(tmp_path)
    _hover(tmp_path)  # still air, no sensors
    f = tmp_path / "s.yaml"
    f.write_text(
        "vehicle: veh.yaml\ndesign: monte_carlo\nsamples: 2\n"
        "parameters: {fly.wind_heading: {low: 0 deg, high: 360 deg}, fly.seed: {low: 0, high: 9}}\n"
        "metrics: [{fly: hover.yaml}]\n"
    )
    res = runner.invoke(app, ["validate", str(f)])
    assert res.exit_code == 2 and "Traceback" not in res.output
    assert "parameters.fly.wind_heading" in res.output and "no horizontal steady wind" in res.output
    assert "parameters.fly.seed" in res.output
