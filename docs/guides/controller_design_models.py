"""The numbers of docs/guides/controller-design-models.md (run by
tests/acceptance/test_design_models.py; ``python docs/guides/controller_design_models.py``
prints them; ``... fleet [--flights]`` the fleet table, ``... corners`` the box's 256 corners).

Linear part: the wingbeat controller designed on the simplified model (``design_model:
quasi_steady``; ``averaged`` has the same closed forms and the same design) against the flown
truth model identified on its periodic orbit, as the loop is implemented (one map per
wingbeat): as designed (the simplified model's wing-phase loads on a free body,
:mod:`flapcli.rocking`) and, for the diagnosis of why those loads are needed, on the closed
forms alone. The identified numbers are used here only to *judge* the simplified design, never
inside it.
Flight part: the paper mission's first seconds with each design.
"""

from __future__ import annotations

import json
import math
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

from flapcli.analysis import StabilityDerivatives
from flapcli.config import load_mission
from flapcli.control import design as lin
from flapcli.control.health import assess
from flapcli.control.wingbeat import DesignModel, WingbeatController, attitude_error, hover_trim
from flapcli.fly_mission import build_controller
from flapcli.identify import aero_model
from flapcli.sim import simulate

ROOT = Path(__file__).resolve().parents[2]
STATES = "X Y Z u v w heading tilt_y tilt_z p q r int_X int_Y int_Z phase".split()


def _loop(ctl: WingbeatController, plant: DesignModel) -> np.ndarray:
    """The implemented loop of ``ctl`` (its design) flying ``plant``."""
    hp = hover_trim(ctl.vehicle)
    Ap, Bp = lin.continuous_model(
        ctl.vehicle, StabilityDerivatives(np.asarray(plant.stability)), plant.phase_wrench
    )
    B1p = hp.B1 + (np.asarray(plant.effectiveness) - hp.P)
    return lin.implemented_loop(lin.wingbeat(Ap, Bp, ctl.T), ctl.lin, B1p, hp.B1, hp.B2, ctl.N)


def linear(mission_path=ROOT / "configs" / "paper_mission_quasi_steady.yaml") -> dict:
    """Spectral radii of the simplified design on the flown model: as designed (with the phase
    loads of the simplified model on a free body) and, for the diagnosis, on the closed forms
    alone (no phase loads: the unstable mode)."""
    m = load_mission(mission_path)
    hp = hover_trim(m.vehicle)
    flown = aero_model(m.vehicle, m.settings, trim=(hp.u, hp.P, hp.lower, hp.upper))
    spec = m.controller
    derived = DesignModel.simplified(spec.design_model, m.vehicle)
    design = WingbeatController.from_spec(spec, m, design_model=derived, plant=flown)

    def ctl_with(phase_yaw):
        dm = DesignModel.simplified(spec.design_model)
        if phase_yaw:
            pw = np.zeros(6)
            pw[5] = phase_yaw
            dm = replace(dm, phase_wrench=pw)
        return WingbeatController.from_spec(spec, m, design_model=dm, plant=flown)

    qs = ctl_with(0.0)
    L = _loop(qs, flown)
    ev, V = np.linalg.eig(L)
    j = int(np.argmax(np.abs(ev)))
    mode = np.abs(V[:16, j])
    mode /= mode.max()
    c = float(flown.phase_wrench[5])
    b = float(qs.b_yaw)
    # no yaw control at all: the differential-frequency command's row of the gain zeroed
    no_yaw = replace(qs.lin, K=qs.lin.K * np.array([1, 1, 1, 1, 0])[:, None])
    blind = ctl_with(0.0)
    blind.lin = no_yaw
    # slower or faster yaw loops: the differential frequency's Bryson scale times f (a smaller
    # scale makes it dearer, the loop slower)
    nu_scale = {}
    for f in (0.03, 0.3, 3.0):
        w = dict(spec.weights.overrides(), nu=qs.weights["nu"] * f)
        slow = WingbeatController(
            m.vehicle, qs.trajectory, spec.allocation, w, design_model=qs.design_model, plant=flown
        )
        nu_scale[f"{f:g}"] = slow.closed_loop_radius
    # a phase-lock term on the differential frequency, nu -= k theta (k in 1/s)
    lock = {}
    for k in (20.0, 60.0, 120.0):
        K = qs.lin.K.copy()
        K[4, lin.I_PHASE] = k
        locked = ctl_with(0.0)
        locked.lin = replace(qs.lin, K=K)
        lock[f"{k:g}"] = lin.spectral_radius(_loop(locked, flown))
    radius_given = {f"{s:g}": ctl_with(s * c).closed_loop_radius for s in (0.2, 0.5, 1.0, 2.0, 5.0)}
    T = qs.T
    # the differential bias: a one-wingbeat yaw moment per change (B_A1 and B_A2 cancel when
    # held), so the most angular impulse it can give is set by its range
    impulse_per_rad = abs(hp.B1[5, 4] - hp.B1[5, 5]) * 0.5 * T  # N m s per rad of eta_R - eta_L
    eta_max = m.vehicle.limits.eta_max
    return {
        "spectral_radius_quasi_steady": design.closed_loop_radius,
        "designed_spectral_radius_quasi_steady": design.designed_radius,
        "phase_loads_derived": [float(x) for x in derived.phase_wrench],
        "phase_loads_identified": [float(x) for x in flown.phase_wrench],
        "phase_yaw_derived_Nm_per_rad": float(derived.phase_wrench[5]),
        "spectral_radius_closed_forms_only": qs.closed_loop_radius,
        "designed_spectral_radius": qs.designed_radius,
        "unstable_mode": {STATES[i]: float(mode[i]) for i in range(16) if mode[i] > 0.05},
        "spectral_radius_without_yaw_control": lin.spectral_radius(_loop(blind, flown)),
        "spectral_radius_given_phase_yaw": radius_given,
        "spectral_radius_nu_scale_times": nu_scale,
        "spectral_radius_phase_lock_gain_per_s": lock,
        "phase_yaw_identified_Nm_per_rad": c,
        "frequency_yaw_Nms_per_rad": b,
        "rhp_zero_rad_s": -c / b,
        "dMz_dp_identified": float(flown.stability[5, 3]),
        "turn_yaw_impulse_Nms_per_90deg": abs(float(flown.stability[5, 3])) * math.pi / 2,
        "differential_bias_impulse_from_zero_Nms": impulse_per_rad * 2 * eta_max,
        "heading_rate_limit_rad_s": qs.trajectory.max_heading_rate,
        "heading_integral_time_s": qs.heading_integral_time,
    }


def flight(mission_path, duration=None, kick=False) -> dict:
    """Fly a mission (optionally cut to ``duration`` s; ``kick``: from the small asymmetric
    kick the test suite's hovers start with, a tilt of 0.3 deg in pitch and -0.2 deg in yaw and
    a body rate on each axis): the summary's numbers, the attitude error after the first second
    and the largest wing phase difference after the first 0.5 s."""
    m = load_mission(mission_path)
    if kick:
        m = replace(m, initial=replace(m.initial, attitude_deg=(0.0, 0.3, -0.2), rates=(0.1, -0.06, 0.08)))
    ctl = build_controller(m)
    # cut the flight, not the mission: a mission ending before its own waypoints is refused
    res = simulate(m.vehicle, ctl, m.duration if duration is None else duration, m.initial, m.settings)
    s = ctl.summary(res)
    s.update(assess(res, s))
    rows = []
    for cy in res.cycles:
        if cy.side != 1 or cy.mean_state is None:
            continue
        q = cy.mean_state[6:10] / np.linalg.norm(cy.mean_state[6:10])
        tm = cy.t_start + 0.5 * cy.period
        err = math.degrees(float(np.linalg.norm(attitude_error(q, ctl.reference(tm)[3]))))
        ph = cy.controller.get("phase_difference_rad", 0.0)
        rows.append((tm, err, abs((ph + math.pi) % (2 * math.pi) - math.pi)))
    a = np.array(rows)
    late = a[:, 0] > 1.0
    return {
        "status": s["status"],
        "max_position_error_m": s["max_position_error_m"],
        "final_position_error_m": s["final_position_error_m"],
        "max_attitude_error_deg": s["max_attitude_error_deg"],
        "max_phase_difference_rad": s["max_phase_difference_rad"],
        "attitude_error_after_1s_deg": float(a[late, 1].max()),
        "max_phase_difference_after_0.5s_rad": float(a[a[:, 0] > 0.5, 2].max()),
        "closed_loop_spectral_radius": s["closed_loop_spectral_radius"],
    }


def corner_vehicles() -> dict:
    """The 256 corners of the design box (tests/acceptance/test_envelope.py's BOX), by name."""
    import itertools

    sys.path.insert(0, str(ROOT))
    from tests.acceptance.test_envelope import BOX

    names = list(BOX)
    return {
        "corner_" + "".join(map(str, c)): tuple(BOX[k][i] for k, i in zip(names, c, strict=True))
        for c in itertools.product((0, 1), repeat=len(names))
    }


def corners_summary(rows: dict) -> dict:
    """How many of :func:`fleet`'s rows are unstable as designed and before, and of the unstable
    ones how many the simplified model says rock beyond 5 deg (the design's warning)."""
    unstable = [r for r in rows.values() if not r["spectral_radius"] < 1.0]
    quiet = [r["spectral_radius"] for r in unstable if r["rocking_deg"] <= 5.0]
    return {
        "vehicles": len(rows),
        "unstable": len(unstable),
        "unstable_before": sum(not r["spectral_radius_before"] < 1.0 for r in rows.values()),
        "unstable_rocking_beyond_5_deg": len(unstable) - len(quiet),
        "largest_radius_rocking_within_5_deg": max(quiet, default=None),
    }


def fleet(flights: bool = False, vehicles: dict | None = None) -> dict:
    """The simplified design across the test fleet (tests/acceptance/test_envelope.py), for a
    hover: the spectral radius of the loop as implemented on each vehicle's truth model
    identified on its orbit, as designed and with parts of the design taken out (the free-body
    moment derivatives; the margins of the simplified design, i.e. the flown design's time
    scales; both: the design before either), the simplified model's own rocking within a
    wingbeat and, with ``flights``, a 3 s hover from the suite's kick."""
    from flapcli.control import wingbeat
    from flapcli.control.reference import Trajectory

    sys.path.insert(0, str(ROOT))
    from tests.acceptance.test_envelope import FLEET, box_vehicle

    vehicles = FLEET if vehicles is None else vehicles
    settings = load_mission(ROOT / "configs" / "hover.yaml").settings
    hover = Trajectory(np.zeros(1), np.zeros((1, 3)), np.zeros(1))
    out = {}
    for name, params in vehicles.items():
        v = box_vehicle(name, *params)
        truth = aero_model(v, settings)
        dm = DesignModel.simplified("quasi_steady", v)
        no_moments = replace(dm, stability=np.zeros((6, 6)))

        def radius(design, margins=True, v=v, truth=truth):
            saved = wingbeat.QS_ZERO_RATIO, wingbeat.QS_PHASE_WINGBEATS
            if not margins:  # the flown design's time scales
                wingbeat.QS_ZERO_RATIO, wingbeat.QS_PHASE_WINGBEATS = (
                    0.0,
                    lin.DESIGN_DEFAULTS["phase_wingbeats"],
                )
            try:
                c = WingbeatController(
                    v, hover, design_model=design, plant=truth, design_choice="quasi_steady"
                )
            finally:
                wingbeat.QS_ZERO_RATIO, wingbeat.QS_PHASE_WINGBEATS = saved
            return c

        ctl = radius(dm)
        row = {
            "hover_frequency_hz": 1.0 / ctl.T,
            "spectral_radius": ctl.closed_loop_radius,
            "spectral_radius_without_moment_derivatives": radius(no_moments).closed_loop_radius,
            "spectral_radius_without_margins": radius(dm, margins=False).closed_loop_radius,
            "spectral_radius_before": radius(no_moments, margins=False).closed_loop_radius,
            "attitude_time_scale_s": ctl.weights["tilt"] / ctl.weights["rate"],
            "phase_zero_rad_s": abs(ctl.phase_yaw / ctl.b_yaw),
            "rocking_deg": math.degrees(dm.rocking),
        }
        if flights:
            base = load_mission(ROOT / "configs" / "hover.yaml")
            m = replace(
                base,
                vehicle=v,
                duration=3.0,
                initial=replace(base.initial, attitude_deg=(0.0, 0.3, -0.2), rates=(0.1, -0.06, 0.08)),
                controller=replace(base.controller, design_model="quasi_steady"),
            )
            c = build_controller(m)
            res = simulate(m.vehicle, c, m.duration, m.initial, m.settings)
            sm = c.summary(res)
            sm.update(assess(res, sm))
            row["hover_3s"] = {
                k: sm[k]
                for k in (
                    "status",
                    "max_position_error_m",
                    "max_attitude_error_deg",
                    "max_phase_difference_rad",
                )
            }
        out[name] = row
    return out


def fleet_table(rows: dict) -> str:
    """The guide's fleet table from :func:`fleet`."""
    head = (
        "| vehicle | spectral radius | without the moment derivatives | without the margins | before both "
        "| attitude time scale | phase zero | rocking (simplified model) |"
    )
    lines = [head, "|---|---|---|---|---|---|---|---|"]
    for name, r in rows.items():
        lines.append(
            f"| {name} | {r['spectral_radius']:.4f} | {r['spectral_radius_without_moment_derivatives']:.4f} "
            f"| {r['spectral_radius_without_margins']:.4f} | {r['spectral_radius_before']:.4f} "
            f"| {1e3 * r['attitude_time_scale_s']:.3g} ms | {r['phase_zero_rad_s']:.3g} 1/s "
            f"| {r['rocking_deg']:.2g} deg |"
        )
    return "\n".join(lines)


if __name__ == "__main__":
    if sys.argv[1:2] == ["corners"]:
        print(json.dumps(corners_summary(fleet(vehicles=corner_vehicles())), indent=1))
        sys.exit(0)
    if sys.argv[1:2] == ["fleet"]:
        rows = fleet(flights="--flights" in sys.argv)
        print(json.dumps(rows, indent=1))
        print(fleet_table(rows))
        sys.exit(0)
    dur = float(sys.argv[1]) if len(sys.argv) > 1 else None
    out = {"linear": linear()}
    for name in ("paper_mission", "paper_mission_quasi_steady", "paper_mission_averaged"):
        out[name] = flight(ROOT / "configs" / f"{name}.yaml", dur)
    print(json.dumps(out, indent=1))
