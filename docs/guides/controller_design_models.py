"""The numbers of docs/guides/controller-design-models.md.

``python docs/guides/controller_design_models.py`` computes them (the linear diagnosis, the
paper mission flown with each design, the test fleet, the box's 256 corners, a two-leg mission
across the fleet: about an hour on one core), writes ``controller_design_models.json`` beside
this file and rewrites the guide's generated blocks from it; ``--only PART`` refreshes one part
(``linear``, ``paper_missions``, ``fleet``, ``corners``, ``short_missions``); ``--render``
computes nothing and rewrites the blocks from the JSON. tests/acceptance/test_design_models_guide.py
checks that the page's blocks are the JSON's rendering and recomputes a cheap part (the designed
loop's spectral radius on two fleet vehicles); tests/acceptance/test_design_models.py runs the
functions below and checks the claims.

Linear part: the wingbeat controller designed on the simplified model (``design_model:
quasi_steady``; ``averaged`` has the same closed forms and the same design) against the flown
truth model identified on its periodic orbit, as the loop is implemented (one map per
wingbeat): as designed (the simplified model's wing-phase loads on a free body,
:mod:`flapcli.rocking`) and, for the diagnosis of why those loads are needed, on the closed
forms alone. The identified numbers are used here only to *judge* the simplified design, never
inside it.
Flight part: the paper mission with each design, and the envelope test's two-leg mission across
the fleet.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import warnings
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
OUT = Path(__file__).with_name("controller_design_models.json")
GUIDE = Path(__file__).with_name("controller-design-models.md")
#: the phase loop (wingbeats) of the simplified design before its margins: the `flown` design's
#: until that was made faster for its observer (the simplified design keeps that design's other
#: scales, flapcli/control/wingbeat.py); the margins make it QS_PHASE_WINGBEATS
BEFORE_PHASE_WINGBEATS = 4.0
#: the paper mission's configs per design (``controller.design_model``)
PAPER_MISSIONS = {
    "flown": "paper_mission.yaml",
    "quasi_steady": "paper_mission_quasi_steady.yaml",
    "averaged": "paper_mission_averaged.yaml",
}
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
        "dMx_dp_identified": float(flown.stability[3, 3]),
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
    ones how many the simplified model says rock beyond 5 deg (the design's warning); the box
    values that all the unstable corners rocking within 5 deg share (``rows`` named as
    :func:`corner_vehicles` names them)."""
    unstable = {k: r for k, r in rows.items() if not r["spectral_radius"] < 1.0}
    quiet = {k: r["spectral_radius"] for k, r in unstable.items() if r["rocking_deg"] <= 5.0}
    sys.path.insert(0, str(ROOT))
    from tests.acceptance.test_envelope import BOX

    corners = corner_vehicles()
    shared = {}
    for i, key in enumerate(BOX):
        values = {corners[k][i] for k in quiet if k in corners}
        if len(values) == 1:
            shared[key] = values.pop()
    return {
        "vehicles": len(rows),
        "unstable": len(unstable),
        "unstable_before": sum(not r["spectral_radius_before"] < 1.0 for r in rows.values()),
        "unstable_rocking_beyond_5_deg": len(unstable) - len(quiet),
        "largest_radius_rocking_within_5_deg": max(quiet.values(), default=None),
        "unstable_rocking_within_5_deg": sorted(quiet),
        "shared_by_those_within_5_deg": shared,
    }


def _ratio(a: float, b: float) -> float | None:
    return None if b == 0.0 else float(a / b)


def fleet_row(name: str, params: tuple, variants: bool = True) -> dict:
    """One vehicle of :func:`fleet` (``variants``: also the designs with parts taken out)."""
    from flapcli.control import wingbeat
    from flapcli.control.reference import Trajectory

    sys.path.insert(0, str(ROOT))
    from tests.acceptance.test_envelope import box_vehicle

    settings = load_mission(ROOT / "configs" / "hover.yaml").settings
    hover = Trajectory(np.zeros(1), np.zeros((1, 3)), np.zeros(1))
    v = box_vehicle(name, *params)
    truth = aero_model(v, settings)
    dm = DesignModel.simplified("quasi_steady", v)

    def design(model, margins=True):
        saved = wingbeat.QS_ZERO_RATIO, wingbeat.QS_PHASE_WINGBEATS
        if not margins:  # neither margin
            wingbeat.QS_ZERO_RATIO, wingbeat.QS_PHASE_WINGBEATS = 0.0, BEFORE_PHASE_WINGBEATS
        try:
            return WingbeatController(v, hover, design_model=model, plant=truth, design_choice="quasi_steady")
        finally:
            wingbeat.QS_ZERO_RATIO, wingbeat.QS_PHASE_WINGBEATS = saved

    ctl = design(dm)
    s, t = np.asarray(dm.stability), np.asarray(truth.stability)
    row = {
        "hover_frequency_hz": 1.0 / ctl.T,
        "spectral_radius": ctl.closed_loop_radius,
        "attitude_time_scale_s": ctl.weights["tilt"] / ctl.weights["rate"],
        "phase_zero_rad_s": float(abs(ctl.phase_yaw / ctl.b_yaw)),
        "rocking_deg": math.degrees(dm.rocking),
        # the wing phase's loads (N or N m per rad of phase): the simplified model on a free
        # body and the truth model identified on its orbit
        "phase_loads_derived": [float(x) for x in dm.phase_wrench],
        "phase_loads_identified": [float(x) for x in truth.phase_wrench],
        # the moment derivatives the design uses, derived over identified
        "dMz_dv_derived": float(s[5, 1]),
        "dMz_dv_identified": float(t[5, 1]),
        "dMz_dv_ratio": _ratio(s[5, 1], t[5, 1]),
        "dMx_dp_ratio": _ratio(s[3, 3], t[3, 3]),
        "dMy_dw_ratio": _ratio(s[4, 2], t[4, 2]),
    }
    if variants:
        no_moments = replace(dm, stability=np.zeros((6, 6)))
        row["spectral_radius_without_moment_derivatives"] = design(no_moments).closed_loop_radius
        row["spectral_radius_without_margins"] = design(dm, margins=False).closed_loop_radius
        row["spectral_radius_before"] = design(no_moments, margins=False).closed_loop_radius
    return row


def fleet(vehicles: dict | None = None) -> dict:
    """The simplified design across the test fleet (tests/acceptance/test_envelope.py), for a
    hover: the spectral radius of the loop as implemented on each vehicle's truth model
    identified on its orbit, as designed and with parts of the design taken out (the free-body
    moment derivatives; the margins of the simplified design, i.e. attitude loops no slower
    than the flown design's and a phase loop of BEFORE_PHASE_WINGBEATS; both: the design before
    either), the simplified model's own rocking within a
    wingbeat, its wing-phase loads and moment derivatives against the identified ones."""
    sys.path.insert(0, str(ROOT))
    from tests.acceptance.test_envelope import FLEET

    vehicles = FLEET if vehicles is None else vehicles
    return {name: fleet_row(name, params) for name, params in vehicles.items()}


def short_missions(vehicles: dict | None = None) -> dict:
    """The envelope test's two-leg mission (tests/acceptance/test_envelope.py: 30 mm along +Y,
    turning to face it, then 30 mm along +Z) from the suite's kick, designed on the simplified
    model, on each fleet vehicle."""
    sys.path.insert(0, str(ROOT))
    from tests.acceptance.test_envelope import FLEET, TWO_LEGS, box_vehicle
    from tests.conftest import kicked

    base = load_mission(ROOT / "configs" / "hover.yaml")
    out = {}
    for name, params in (FLEET if vehicles is None else vehicles).items():
        m = replace(
            base,
            vehicle=box_vehicle(name, *params),
            waypoints=TWO_LEGS,
            duration=6.5,
            initial=kicked(base.initial),
            controller=replace(base.controller, design_model="quasi_steady"),
        )
        with warnings.catch_warnings(record=True) as said:
            warnings.simplefilter("always")
            c = build_controller(m)
        res = simulate(m.vehicle, c, m.duration, m.initial, m.settings)
        sm = c.summary(res)
        sm.update(assess(res, sm))
        out[name] = {
            k: sm[k]
            for k in ("status", "max_position_error_m", "final_position_error_m", "max_attitude_error_deg")
        }
        out[name]["warnings"] = list(sm["warnings"])
        out[name]["design_warnings"] = [str(w.message) for w in said]
    return out


PARTS = {
    "linear": lambda: linear(),
    "paper_missions": lambda: {d: flight(ROOT / "configs" / f) for d, f in PAPER_MISSIONS.items()},
    "fleet": lambda: fleet(),
    "corners": lambda: corners_summary(fleet(vehicles=corner_vehicles())),
    "short_missions": lambda: short_missions(),
}


# --- the page's generated blocks, from the JSON ---------------------------------------------


def paper_table(data: dict) -> str:
    """The paper mission flown with each design."""
    rows = [
        "| design | status | max position error | final position error | max attitude error "
        "| wing phase after 0.5 s | spectral radius |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, f in data["paper_missions"].items():
        rows.append(
            f"| `{name}` | {f['status']} | {1e3 * f['max_position_error_m']:.3g} mm "
            f"| {1e3 * f['final_position_error_m']:.3g} mm | {f['max_attitude_error_deg']:.2g} deg "
            f"| within {f['max_phase_difference_after_0.5s_rad']:.2g} rad "
            f"| {f['closed_loop_spectral_radius']:.3f} |"
        )
    return "\n".join(rows)


def phase_loads_table(data: dict) -> str:
    """The wing phase's yaw moment across the fleet, derived and identified."""
    rows = [
        "| vehicle | dMz/dtheta, simplified model on a free body | identified on the truth model | ratio |",
        "|---|---|---|---|",
    ]
    ratios = []
    for name, r in data["fleet"].items():
        d, i = r["phase_loads_derived"][5], r["phase_loads_identified"][5]
        ratios.append(d / i)
        rows.append(f"| {name} | {_g(d)} N m/rad | {_g(i)} N m/rad | {d / i:.2f} |")
    t2 = data["fleet"]["table2_120Hz"]
    return "\n".join(rows) + (
        f"\n\nThe derivation gives {min(ratios):.2f} to {max(ratios):.2f} of the identified moment; the "
        "difference is what the blade-element model adds: the flow's angle to the wing changes as "
        f"the body moves. For table2_120Hz the side force is {_g(t2['phase_loads_derived'][1], 2)} N/rad "
        f"against {_g(t2['phase_loads_identified'][1], 2)}."
    )


def fleet_table(data: dict) -> str:
    """The guide's fleet table, and how many vehicles each design is stable on."""
    rows = data["fleet"]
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
    n = len(rows)
    before = sum(r["spectral_radius_before"] < 1.0 for r in rows.values())
    now = sum(r["spectral_radius"] < 1.0 for r in rows.values())
    return "\n".join(lines) + (
        '\n\n"Before both" is the design with the phase loads alone, without the moment '
        f"derivatives and the margins: stable on {_count(before)} of the {_count(n)}. As designed: "
        f"stable on {_count(now)} of the {_count(n)}."
    )


def moments_text(data: dict) -> str:
    """The free-body moment derivatives against the identified ones."""
    rows = data["fleet"]
    t2 = rows["table2_120Hz"]

    def span(key):
        v = [r[key] for r in rows.values() if r[key] is not None]
        return min(v), max(v)

    zv, xp, yw = span("dMz_dv_ratio"), span("dMx_dp_ratio"), span("dMy_dw_ratio")
    return (
        f"For table2_120Hz the side velocity's moment about z is {_g(t2['dMz_dv_derived'], 3, '+')} N m "
        f"per m/s against {_g(t2['dMz_dv_identified'], 2, '+')} identified on the truth model. Across the "
        f"fleet the derivation gives {zv[0]:.2g} to {zv[1]:.2g} of the identified dMz/dv, the counter-torque "
        f"dMx/dp {xp[0]:.2g} to {xp[1]:.2g} of it, and dMy/dw {yw[0]:.2g} to {yw[1]:.2g} times it"
        + (" (a negative ratio: the opposite sign)." if yw[0] < 0 else ".")
    )


def warning_block(data: dict) -> str:
    """The design's warning on the fleet vehicle the simplified model rocks most."""
    name = max(data["fleet"], key=lambda k: data["fleet"][k]["rocking_deg"])
    said = [w for w in data["short_missions"][name]["design_warnings"] if "rocks this vehicle" in w]
    return "```text\n" + "\n".join(f"warning: {w}" for w in said) + "\n```"


def corners_text(data: dict) -> str:
    """The box's corners."""
    c = data["corners"]
    words = {  # the box's parameters (tests/acceptance/test_envelope.py): words, scale, unit
        "mass": ("mass", 1e6, " mg"),
        "length": ("wing length", 1e3, " mm"),
        "chord": ("chord", 1e3, " mm"),
        "taper_fraction": ("taper fraction", 1.0, ""),
        "alpha_deg": ("alpha", 1.0, " deg"),
        "root_x": ("wing root x", 1e3, " mm"),
        "root_z": ("wing root z", 1e3, " mm"),
        "height": ("body height", 1e3, " mm"),
    }
    shared = " and ".join(
        f"{w} {scale * x:g}{unit}"
        for k, x in c["shared_by_those_within_5_deg"].items()
        for w, scale, unit in (words[k],)
    )
    quiet = c["unstable"] - c["unstable_rocking_beyond_5_deg"]
    largest = c["largest_radius_rocking_within_5_deg"]
    out = (
        f"Over the {c['vehicles']} corners of the design box, {c['unstable']} loops are unstable as "
        f"designed, against {c['unstable_before']} before. The simplified model rocks "
        f"{c['unstable_rocking_beyond_5_deg']} of those {c['unstable']} beyond 5 deg, so the design warns "
        f"about them."
    )
    if quiet:
        out += (
            f" The other {quiet} are marginal: spectral radius at most {largest:.5g}, an e-folding of "
            f"{1 / math.log(largest):.3g} wingbeats. They share {shared} (the box's other parameters vary), "
            "and the design warns about them through its spectral radius."
        )
    return out


def short_text(data: dict) -> str:
    """The two-leg mission across the fleet."""
    rows = data["short_missions"]
    ok = {k: r for k, r in rows.items() if r["status"] == "ok"}
    out = (
        f"`ok` on {_count(len(ok))} of the {_count(len(rows))}, within "
        f"{1e3 * max(r['max_position_error_m'] for r in ok.values()):.2g} mm and "
        f"{max(r['max_attitude_error_deg'] for r in ok.values()):.2g} deg."
    )
    for k, r in rows.items():
        if k not in ok:
            pos, att = r["max_position_error_m"], r["max_attitude_error_deg"]
            if math.isfinite(pos) and pos < 1.0:
                out += f" {k}: `{r['status']}`, {1e3 * pos:.3g} mm, {att:.2g} deg."
            else:
                out += f" {k}: `{r['status']}`."
    return out


def diagnosis_text(data: dict) -> str:
    """The unstable loop on the closed forms alone (the paper vehicle)."""
    d = data["linear"]
    return (
        "Without the phase loads, the design's yaw axis is unstable on the truth model: the loop as\n"
        f"implemented has a spectral radius of {d['spectral_radius_closed_forms_only']:.3g} per wingbeat, "
        "its unstable mode the yaw rate (about\nbody z) together with the wing phase difference."
    )


def diagnosis_list(data: dict) -> str:
    """What was tried on the closed forms alone, and the phase's yaw moment given (the paper vehicle)."""
    d = data["linear"]
    nu, lock, given = (
        d["spectral_radius_nu_scale_times"],
        d["spectral_radius_phase_lock_gain_per_s"],
        d["spectral_radius_given_phase_yaw"],
    )
    ratio = d["phase_yaw_derived_Nm_per_rad"] / d["phase_yaw_identified_Nm_per_rad"]
    locks = [f"{v:.3g}" for v in lock.values()]
    gains = list(lock)
    return "\n".join(
        (
            "- The simplified model's only persistent yaw input is the differential frequency, with a",
            f"  direct moment of {_g(d['frequency_yaw_Nms_per_rad'])} N m per rad/s. A differential "
            "frequency also integrates into a",
            f"  phase difference, whose yaw moment ({_g(d['phase_yaw_identified_Nm_per_rad'], 2, '+')} "
            "N m per rad on the truth model) has the",
            f"  opposite sign: a right-half-plane zero at {d['rhp_zero_rad_s']:.3g} rad/s. At the "
            "frequencies an attitude loop",
            "  works at, the yaw input acts with the opposite sign to the one the closed forms give.",
            f"- Slower yaw loops do not help: the differential frequency {1 / 0.03:.0f} times dearer in the "
            f"design still leaves a radius of {nu['0.03']:.3g}; three times cheaper, {nu['3']:.3g}.",
            f"  Leaving the yaw axis alone gives {d['spectral_radius_without_yaw_control']:.3g} (the truth "
            "model's lateral hover is unstable).",
            f"  A phase-lock term on the differential frequency gives {', '.join(locks[:-1])} and "
            f"{locks[-1]} for {', '.join(gains[:-1])} and {gains[-1]} 1/s:",
            "  a right-half-plane zero does not move under feedback.",
            "- Given the phase's yaw moment (and the margins of the fleet section, which come with it), the",
            "  same design is stable, but only if the number is about right (times the identified value): "
            + ", ".join(f"{_TIMES.get(k, k + ' times')} {v:.3g}" for k, v in given.items())
            + ".",
            f"  The free-body derivation above gives {ratio:.2f} times the identified value.",
            "- An estimate of that moment in flight was tried before (a recursive least-squares fit of the",
            "  yaw acceleration on the phase): it came too late and too small, the unstable mode had",
            "  grown by then, and the flight diverged.",
        )
    )


def heading_text(data: dict) -> str:
    """The paper vehicle's heading numbers."""
    d = data["linear"]
    return (
        f"For the paper vehicle the counter-torque is {_g(abs(d['dMx_dp_identified']), 2)} N m per rad/s "
        f"(identified), the heading integral's time constant {1e3 * d['heading_integral_time_s']:.3g} ms "
        f"and the turn-rate limit {d['heading_rate_limit_rad_s']:.3g} rad/s."
    )


_TIMES = {"0.2": "a fifth", "0.5": "half", "1": "once", "2": "twice", "5": "five times"}


def _g(x: float, digits: int = 3, sign: str = "") -> str:
    """``x`` to ``digits`` significant digits, exponents as the page writes them (1.4e-8)."""
    return f"{x:{sign}.{digits}g}".replace("e-0", "e-").replace("e+0", "e")


_WORDS = "zero one two three four five six seven eight nine ten".split()


def _count(n: int) -> str:
    return _WORDS[n] if 0 <= n < len(_WORDS) else str(n)


#: the generated blocks: the block's name in its markers, the JSON parts it needs, the renderer
BLOCKS = (
    ("the paper mission", ("paper_missions",), paper_table),
    ("the phase loads", ("fleet",), phase_loads_table),
    ("the fleet table", ("fleet",), fleet_table),
    ("the moment derivatives", ("fleet",), moments_text),
    ("the rocking warning", ("fleet", "short_missions"), warning_block),
    ("the corners", ("corners",), corners_text),
    ("the short missions", ("short_missions",), short_text),
    ("the heading numbers", ("linear",), heading_text),
    ("the unstable loop", ("linear",), diagnosis_text),
    ("the diagnosis list", ("linear",), diagnosis_list),
)


def _envelope_module():
    """docs/guides/robustness_envelope.py (its block helpers are the ones used here)."""
    here = str(Path(__file__).parent)
    if here not in sys.path:
        sys.path.insert(0, here)
    import robustness_envelope

    return robustness_envelope


def blocks(data: dict) -> dict:
    """Each generated block whose data the JSON has: (page, its opening marker's first words, its
    closing marker) and its text (the markers as docs/guides/robustness_envelope.py names them)."""
    return {
        (GUIDE, "<!-- " + name.removeprefix("the "), f"<!-- end of {name} -->"): make(data)
        for name, needs, make in BLOCKS
        if all(data.get(k) for k in needs)
    }


def render(data: dict) -> list:
    """Rewrite the guide's generated blocks from ``data``; returns the pages changed."""
    return _envelope_module().rewrite(blocks(data))


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", action="append", choices=list(PARTS), help="part(s) to refresh (default all)")
    ap.add_argument("--render", action="store_true", help="compute nothing: rewrite the generated blocks")
    args = ap.parse_args(argv)
    data = json.loads(OUT.read_text()) if OUT.exists() else {}
    if not args.render:
        for part in args.only or PARTS:
            print(f"computing {part}", file=sys.stderr)
            data[part] = PARTS[part]()
        tmp = OUT.with_name(OUT.name + ".tmp")
        tmp.write_text(json.dumps(data, indent=1, default=float) + "\n")
        tmp.replace(OUT)
    for path in render(data):
        print(f"rewrote {path.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
