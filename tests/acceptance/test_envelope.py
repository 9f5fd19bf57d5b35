"""Acceptance: the flight envelope of the wingbeat controller (issue 10's "done when").

Source of the targets: issue 10. Every vehicle of the design box (mass 50-150 mg, wing length
10-20 mm, chord 3-6 mm, taper_start up to half the length, alpha 30-60 deg, wing root x
0.5-3.5 mm and z within +-0.3 mm, body height 10-18 mm; hover frequencies 39-397 Hz) hovers for
3 s within 2 mm and flies a two-leg mission (legs of about 30 mm in 3 s) within 5 mm, attitude
error within 5 deg, limit_cycle_ratio at most 2e-3, status ok; the fast mission (legs of 0.5 m
at about 0.5 m/s) within 10 mm, final 1 mm, 5 deg, |bias| < 10 deg; a flight that limit-cycles
says degraded; the reported spectral radius predicts it.

The fleet spans the box with its extremes: the two ends of the frequency range (39 Hz: the
lightest vehicle with the largest wings; 397 Hz: the heaviest with the smallest, triangular
wings), the corner that rocks most within a wingbeat (41 Hz, 10 mm body, alpha 60 deg: +-8 deg
of pitch per wingbeat), the light small corner where fast attitude loops failed (229 Hz, 10 mm
body), the heavy large-winged corner, Table 2 and the vehicle of issue 10 that diverged at
80.6 Hz, plus two vehicles drawn uniformly in the box with a fixed seed.
"""

import json
import math
from dataclasses import replace

import numpy as np
import pytest
from typer.testing import CliRunner

from flapcli import linalg
from flapcli.cli import app
from flapcli.config import Waypoint, load_mission
from flapcli.control.health import assess
from flapcli.control.wingbeat import WingbeatController
from flapcli.fly_mission import build_controller
from flapcli.sim import simulate
from flapcli.vehicle import Body, Vehicle, Wing

from ..conftest import CONFIGS, KICK_YAML, kicked

runner = CliRunner()

BOX = {  # name: (low, high)
    "mass": (50e-6, 150e-6),
    "length": (10e-3, 20e-3),
    "chord": (3e-3, 6e-3),
    "taper_fraction": (0.0, 0.5),
    "alpha_deg": (30.0, 60.0),
    "root_x": (0.5e-3, 3.5e-3),
    "root_z": (-0.3e-3, 0.3e-3),
    "height": (10e-3, 18e-3),
}


def box_vehicle(name, mass, length, chord, taper_fraction, alpha_deg, root_x, root_z, height):
    """A vehicle of the design box (body width 8 mm and depth 3 mm as Table 2; roots at +-4 mm)."""
    return Vehicle(
        name=name,
        mass=mass,
        body=Body(height, 8e-3, 3e-3),
        wing=Wing(chord, taper_fraction * length, length, math.radians(alpha_deg)),
        wing_root=(root_x, 4e-3, root_z),
    )


FLEET = {
    "table2_120Hz": (90e-6, 15e-3, 4e-3, 0.2, 45.0, 2e-3, 0.0, 14e-3),
    "issue10_80Hz": (90e-6, 18e-3, 5e-3, 4 / 18, 45.0, 2e-3, 0.0, 14e-3),
    "lightest_largest_39Hz": (50e-6, 20e-3, 6e-3, 0.5, 45.0, 3.5e-3, 0.3e-3, 18e-3),
    "rocking_corner_41Hz": (50e-6, 20e-3, 6e-3, 0.5, 60.0, 0.5e-3, -0.3e-3, 10e-3),
    "heavy_large_72Hz": (150e-6, 20e-3, 6e-3, 0.5, 30.0, 3.5e-3, -0.3e-3, 10e-3),
    "light_small_229Hz": (50e-6, 10e-3, 3e-3, 0.0, 30.0, 0.5e-3, 0.3e-3, 10e-3),
    "heaviest_smallest_397Hz": (150e-6, 10e-3, 3e-3, 0.0, 30.0, 3.5e-3, 0.3e-3, 18e-3),
}
_rng = np.random.default_rng(10)
for _i in range(2):
    FLEET[f"random_{_i}"] = tuple(float(_rng.uniform(*BOX[k])) for k in BOX)

HOVER = (Waypoint(0.0, (0.0, 0.0, 0.0)),)
TWO_LEGS = (  # 30 mm along +Y (the heading turns to face it), then 30 mm along +Z climbing 10 mm
    Waypoint(0.0, (0.0, 0.0, 0.0)),
    Waypoint(3.0, (0.0, 0.03, 0.0)),
    Waypoint(6.0, (0.01, 0.03, 0.03)),
)


def _fly(ctl, m):
    res = simulate(m.vehicle, ctl, m.duration, m.initial, m.settings)
    s = ctl.summary(res)
    s.update(assess(res, s))
    return s


def _orbit_rocking_deg(vehicle, ctl, settings) -> float:
    """Peak-to-peak rocking (deg) within a wingbeat of the vehicle's open-loop periodic orbit at
    the controller's trim, over 12 wingbeats."""
    from flapcli.control.open_loop import OpenLoop
    from flapcli.sim import InitialConditions

    u, w0 = ctl.u_trim, ctl.omega0
    ol = OpenLoop((w0 + u[2],), (w0 + u[3],), (u[0],), (u[1],), (u[4],), (u[5],))
    res = simulate(vehicle, ol, 12 * ctl.T, InitialConditions(), settings)
    return math.degrees(res.rocking)


def _check(s, max_error):
    assert s["status"] == "ok", s["warnings"]
    assert s["max_position_error_m"] <= max_error
    assert s["max_attitude_error_deg"] <= 5.0
    assert s["limit_cycle_ratio"] <= 2e-3
    assert s["closed_loop_spectral_radius"] < 1.0


@pytest.mark.slow
@pytest.mark.parametrize("name", list(FLEET))
def test_fleet_hovers_and_flies_two_legs(name):
    """Hover 3 s within 2 mm, two legs of 30 mm in 3 s each within 5 mm (the controller is
    designed once per vehicle: the identification flights are shared by both missions), each
    from a small asymmetric kick (a tilt and a body rate)."""
    base = load_mission(CONFIGS / "hover.yaml")
    v = box_vehicle(name, *FLEET[name])
    hover = replace(base, vehicle=v, waypoints=HOVER, duration=3.0, initial=kicked(base.initial))
    ctl = build_controller(hover)
    # the closed loop may rock within a wingbeat as much as the vehicle's own periodic orbit
    # does (the rocking corner: +-8 deg of pitch), not more: 1.25 times that, at least 5 deg
    orbit = _orbit_rocking_deg(v, ctl, base.settings)
    if name == "rocking_corner_41Hz":  # docs/guides/robustness.md: "rocks about 17 deg"
        assert 15.0 < orbit < 19.0
    rocking = math.radians(max(5.0, 1.25 * orbit))
    ctl.tolerance["rocking"] = rocking
    h = _fly(ctl, hover)
    _check(h, 2e-3)
    legs = replace(hover, waypoints=TWO_LEGS, duration=6.5)
    twin = WingbeatController.from_spec(legs.controller, legs, design_model=ctl.design_model, plant=ctl.plant)
    twin.tolerance["rocking"] = rocking
    t = _fly(twin, legs)
    _check(t, 5e-3)
    assert t["final_position_error_m"] <= 5e-3


def _fly_cli(tmp_path, path):
    # no figures: the claims are the flight's (test_flight_figures.py draws them)
    res = runner.invoke(app, ["fly", str(path), "--json", "--out", str(tmp_path / "out"), "--format", "none"])
    assert res.exit_code == 0, res.output
    return json.loads(res.stdout), res.stderr


def _mission_file(tmp_path, base: str, **controller):
    text = (
        (CONFIGS / base)
        .read_text()
        .replace("vehicle: paper_vehicle.yaml", f"vehicle: {CONFIGS / 'paper_vehicle.yaml'}")
    )
    extra = ", ".join(f"{k}: {v}" for k, v in controller.items())
    text = text.replace(
        "controller: {type: wingbeat, allocation: hover}",
        f"controller: {{type: wingbeat, allocation: hover, {extra}}}",
    )
    if base.startswith("hover"):  # a hover starts with a small asymmetric kick
        text += KICK_YAML
    f = tmp_path / f"m_{base}"
    f.write_text(text)
    return f


@pytest.mark.slow
def test_fast_mission(tmp_path):
    """configs/fast_mission.yaml: the paper's legs 12.5 times longer, ~0.5 m at ~0.5 m/s."""
    d, _ = _fly_cli(tmp_path, CONFIGS / "fast_mission.yaml")
    assert d["status"] == "ok" and d["warnings"] == []
    assert d["max_position_error_m"] <= 10e-3
    assert d["final_position_error_m"] <= 1e-3
    assert d["max_attitude_error_deg"] <= 5.0
    assert d["max_abs_bias_deg"] < 10.0
    assert d["trim_frequency_hz"] == pytest.approx(120.0, abs=1.0)


@pytest.mark.slow
def test_paper_mission_designed_on_the_quasi_steady_model(tmp_path):
    """The paper's robustness experiment (issue 19's "done when"): gains, trim and allocation
    from the simplified model alone (with the wing-phase loads it makes on a free body), the
    truth model flown: ok, attitude error within 5 deg, final error within 1 mm, the wings in
    phase (within 0.3 rad all flight), and the loop as implemented, evaluated against the truth
    model, stable. Without the phase loads it flew degraded: 9.3 deg, then antiphase
    (docs/guides/controller-design-models.md)."""
    f = _mission_file(tmp_path, "paper_mission.yaml", design_model="quasi_steady")
    d, _ = _fly_cli(tmp_path, f)
    assert d["design_model"] == "quasi_steady"
    assert d["status"] == "ok", d["warnings"]
    assert d["max_attitude_error_deg"] <= 5.0
    assert d["final_position_error_m"] <= 1e-3
    assert d["max_phase_difference_rad"] <= 0.3
    assert d["closed_loop_spectral_radius"] < 1.0


@pytest.mark.slow
def test_deliberately_wrong_gains_limit_cycle_and_say_degraded(tmp_path):
    """A hover designed for a wing-phase yaw moment 2.2 times too small (phase_yaw 4e-7 N m/rad
    against the identified 8.7e-7) leans on the phase too hard: the wings' frequencies swing
    from one wingbeat to the next in a limit cycle that repeats itself (the health check's
    coherence, unlike the jitter of sensor noise), and the flight finishes degraded (exit
    status 0) with one warning per cause. (4.4 times too small, 2e-7, now diverges within
    0.2 s: the phase channel is designed faster than it was.)"""
    f = _mission_file(tmp_path, "hover.yaml", phase_yaw='"4e-7 N*m/rad"')
    f.write_text(f.read_text().replace("duration: 4 s", "duration: 2 s"))
    d, err = _fly_cli(tmp_path, f)
    assert d["status"] == "degraded"
    assert d["limit_cycle_ratio"] > 2e-3 and d["limit_cycle_coherence"] > 0.5
    assert any("limit cycle" in w for w in d["warnings"])
    assert len([ln for ln in err.splitlines() if ln.startswith("warning: ")]) == len(d["warnings"])
    man = json.loads((tmp_path / "out" / "manifest.json").read_text())
    assert man["status"] == "degraded" and not man["partial"] and man["warnings"] == d["warnings"]


@pytest.mark.slow
def test_spectral_radius_predicts_the_flight():
    """closed_loop_spectral_radius is the loop as implemented against the flown model: below 1
    for the default design (the hover holds), above 1 for a design whose phase yaw has the
    wrong sign (the hover runs away by tens of millimetres)."""
    base = load_mission(CONFIGS / "hover.yaml")
    base = replace(base, duration=2.0, initial=kicked(base.initial))
    good = build_controller(base)
    wrong = replace(base, controller=replace(base.controller, phase_yaw=-8.7e-7))
    bad = WingbeatController.from_spec(
        wrong.controller, wrong, design_model=good.design_model, plant=good.plant
    )
    g, b = _fly(good, base), _fly(bad, wrong)
    assert good.closed_loop_radius < 1.0 and g["status"] == "ok" and g["max_position_error_m"] < 1e-3
    assert bad.closed_loop_radius > 1.0 and b["status"] != "ok" and b["max_position_error_m"] > 10e-3


@pytest.mark.slow
def test_sweep_of_the_hover_over_wing_length(tmp_path):
    """configs/sweep_fly_wing.yaml: {fly: hover.yaml} over wing length 11-20 mm (hover 183 to
    80 Hz); every row flies ok, and fly_status carries the flight's health."""
    import pandas as pd

    out = tmp_path / "sweep"
    # the hover each design flies starts with a small asymmetric kick
    (tmp_path / "paper_vehicle.yaml").write_text((CONFIGS / "paper_vehicle.yaml").read_text())
    (tmp_path / "hover.yaml").write_text((CONFIGS / "hover.yaml").read_text() + KICK_YAML)
    (tmp_path / "sweep.yaml").write_text((CONFIGS / "sweep_fly_wing.yaml").read_text())
    res = runner.invoke(app, ["sweep", str(tmp_path / "sweep.yaml"), "--workers", "2", "--out", str(out)])
    assert res.exit_code == 0, res.output
    df = pd.read_csv(out / "results.csv", keep_default_na=False, na_values=[""])
    assert len(df) == 10 and set(df["status"]) == {"ok"}
    assert set(df["fly_status"]) == {"ok"}
    assert df["fly_max_position_error_m"].max() <= 2e-3
    assert df["fly_limit_cycle_ratio"].max() <= 2e-3 and df["fly_saturated_fraction"].max() <= 0.05
    assert df["fly_warnings"].isna().all()


@pytest.mark.parametrize("name", list(FLEET))
def test_riccati_solution_at_least_as_accurate_as_scipys(name, monkeypatch):
    """The controller design solves its Riccati equation with :mod:`flapcli.linalg` (doubling;
    no scipy import on the flight path). On every vehicle of the fleet its solution satisfies
    the equation to round-off (relative residual <= 1e-12; scipy's Schur method leaves up to
    2e-8, the weights spanning 15 decades), and equals scipy's solution refined by Newton's
    method (Hewer's iteration: a Stein equation per step, quadratically convergent from a
    stabilising start) to 1e-9 in its gains, while scipy's own gains are 1e-4 away at most."""
    from scipy import linalg as sla

    import flapcli.control.design as design

    problems = []
    real = design.discrete_lqr

    def capture(Phi, Gam, Q, R):
        problems.append((Phi, Gam, Q, R))
        return real(Phi, Gam, Q, R)

    monkeypatch.setattr(design, "discrete_lqr", capture)
    base = load_mission(CONFIGS / "hover.yaml")
    m = replace(base, vehicle=box_vehicle(name, *FLEET[name]), waypoints=HOVER, duration=1.0)
    build_controller(m)  # records the Riccati problem of its design
    Phi, Gam, Q, R = problems[-1]

    def residual(P):
        K = np.linalg.solve(R + Gam.T @ P @ Gam, Gam.T @ P @ Phi)
        return np.linalg.norm(Phi.T @ P @ Phi - Phi.T @ P @ Gam @ K + Q - P) / np.linalg.norm(P)

    P = linalg.solve_discrete_are(Phi, Gam, Q, R)
    P_ref = sla.solve_discrete_are(Phi, Gam, Q, R)
    assert residual(P) <= max(1e-12, residual(P_ref))

    def gain(P):
        return np.linalg.solve(R + Gam.T @ P @ Gam, Gam.T @ P @ Phi)

    P_newton = P_ref
    for _ in range(6):
        K = gain(P_newton)
        Acl = Phi - Gam @ K
        P_newton = sla.solve_discrete_lyapunov(Acl.T, Q + K.T @ R @ K)
    K_newton = gain(P_newton)
    assert np.linalg.norm(gain(P) - K_newton) <= 1e-9 * np.linalg.norm(K_newton)
    assert np.linalg.norm(gain(P_ref) - K_newton) <= 1e-4 * np.linalg.norm(K_newton)
