"""The numbers of docs/guides/robustness.md: the robustness envelope of the paper vehicle.

``python docs/guides/robustness_envelope.py`` flies them (several minutes) and writes
``docs/guides/robustness_envelope.json``; ``--only NAME`` refreshes one probe; ``--render``
flies nothing and rewrites the generated blocks of the guide and of README.md from the JSON. The cheap test
(tests/acceptance/test_robustness_guide.py) checks that the page quotes the JSON; a slow one
flies the edges of one probe again and checks that they still say what the JSON says.

What is measured: the controller is designed once, for the paper vehicle on the paper mission
(configs/paper_mission.yaml), and flown, one change at a time, on that mission with the change
made to the flown vehicle or to the air or to what the controller reads. For each change the
magnitude grows along a grid until a flight is not ``ok`` (degraded or diverged), and the last
``ok`` and the first not-``ok`` magnitudes are then narrowed by bisection. The envelope is the
last ``ok`` magnitude: a flight one resolution step further is not ``ok``. Resolution: the
bisection's last interval (stated per probe in the JSON).
"""

from __future__ import annotations

import argparse
import copy
import json
import math
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, fields, replace
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
OUT = Path(__file__).with_name("robustness_envelope.json")


@dataclass(frozen=True)
class Probe:
    """One change: ``make(mission, x)`` is the flown mission at magnitude ``x`` (in ``unit``
    times ``factor`` from SI), along ``grid`` (increasing), narrowed ``bisections`` times."""

    name: str
    what: str
    unit: str
    grid: tuple[float, ...]
    make: Callable
    bisections: int = 3
    needs: str = ""  # a spec field the probe needs ("Vehicle.cg", "Mission.environment")
    observer: bool | None = None  # controller.feedback.disturbance_observer (None: the default, on)


def _mass(sign: float):
    def make(m, x):
        return replace(m, vehicle=replace(m.vehicle, mass=m.vehicle.mass * (1 + sign * x / 100)))

    return make


def _chord_left(m, x):
    from flapcli.vehicle import WingOverride

    v = m.vehicle
    return replace(m, vehicle=replace(v, wing_left=WingOverride(chord=v.wing.chord * (1 - x / 100))))


def _cg_z(m, x):
    return replace(m, vehicle=replace(m.vehicle, cg=(0.0, 0.0, x * 1e-3)))


def _environment(**kw):
    from flapcli.environment import Environment  # type: ignore[import-not-found]

    return Environment(**kw)


def _wind_y(m, x):
    return replace(m, environment=_environment(wind=(0.0, x, 0.0)))


def _gust_z(m, x):
    from flapcli.environment import Gust  # type: ignore[import-not-found]

    return replace(m, environment=_environment(gusts=(Gust(2.0, 0.05, (0.0, 0.0, x), "one_minus_cosine"),)))


def _noise(m, x):
    """Sensor noise x times (0.1 mm, 0.2 deg, 5 deg/s) on the position, attitude and rates (the
    velocity read exactly)."""
    from flapcli.control.sensors import Sensors  # type: ignore[import-not-found]

    s = Sensors(
        position_noise=x * 0.1e-3,
        attitude_noise=x * math.radians(0.2),
        rate_noise=x * math.radians(5.0),
        seed=1,
    )
    return replace(m, sensors=s)


PROBES = {
    p.name: p
    for p in (
        Probe(
            "mass_heavier",
            "flown vehicle heavier than the design",
            "%",
            (5, 10, 15, 20, 25, 30, 40, 50, 60, 70, 80, 100),
            _mass(1),
        ),
        Probe(
            "mass_lighter",
            "flown vehicle lighter than the design",
            "%",
            (5, 10, 15, 20, 25, 30, 40),
            _mass(-1),
        ),
        Probe(
            "chord_left_shorter",
            "left wing's chord shorter than the right's",
            "%",
            (0.1, 0.2, 0.5, 1, 2, 3, 5),
            _chord_left,
            needs="Vehicle.wing_left",
        ),
        Probe(
            "cg_z",
            "centre of mass offset along body z (fore/aft)",
            "mm",
            (0.1, 0.2, 0.4, 0.7, 1.0, 1.5, 2.0),
            _cg_z,
            needs="Vehicle.cg",
        ),
        Probe(
            "wind_y",
            "steady wind along +Y (horizontal)",
            "m/s",
            (0.1, 0.2, 0.3, 0.5, 0.7, 1.0, 1.5, 2.0),
            _wind_y,
            needs="Mission.environment",
        ),
        Probe(
            "chord_left_shorter_no_observer",
            "left wing's chord shorter, without the disturbance observer",
            "%",
            (0.5, 1, 2, 3, 5),
            _chord_left,
            needs="Vehicle.wing_left",
            observer=False,
        ),
        Probe(
            "cg_z_no_observer",
            "centre of mass along body z, without the disturbance observer",
            "mm",
            (0.2, 0.4, 0.7, 1.0, 1.5, 2.0),
            _cg_z,
            needs="Vehicle.cg",
            observer=False,
        ),
        Probe(
            "wind_y_no_observer",
            "steady wind along +Y, without the disturbance observer",
            "m/s",
            (0.3, 0.5, 0.7, 1.0, 1.5, 2.0),
            _wind_y,
            needs="Mission.environment",
            observer=False,
        ),
        Probe(
            "gust_z",
            "1-cosine gust along +Z at t = 2 s, 50 ms long (peak speed)",
            "m/s",
            (0.25, 0.5, 1.0, 1.5, 2.0, 3.0, 4.0),
            _gust_z,
            needs="Mission.environment",
        ),
        Probe(
            "sensor_noise",
            "sensor noise, times (0.1 mm, 0.2 deg, 5 deg/s) standard deviations (position, attitude, rates)",
            "x",
            (0.5, 1, 2, 3, 5, 7, 10),
            _noise,
            needs="Mission.sensors",
        ),
    )
}


def available(probe: Probe) -> bool:
    """Whether this flapcli has what the probe changes."""
    if not probe.needs:
        return True
    from flapcli.mission import Mission
    from flapcli.vehicle import Vehicle

    cls, _, name = probe.needs.partition(".")
    return name in {f.name for f in fields({"Vehicle": Vehicle, "Mission": Mission}[cls])}


def paper_mission():
    from flapcli.config import load_mission

    return load_mission(ROOT / "configs" / "paper_mission.yaml")


def fly_once(mission, controller) -> dict:
    """One flight of ``mission`` with a fresh copy of ``controller``: what the guide quotes."""
    from flapcli.fly_mission import fly

    ctl = copy.deepcopy(controller)
    if getattr(mission, "sensors", None) is not None:  # the controller reads through them
        from flapcli.control.sensors import SensedController

        ctl = SensedController(ctl, mission.sensors)
    res = fly(mission, controller=ctl)
    s = res.to_dict()
    return {
        "status": s["status"],
        "max_position_error_m": s.get("max_position_error_m"),
        "max_attitude_error_deg": s.get("max_attitude_error_deg"),
        "final_position_error_m": s.get("final_position_error_m"),
        "max_phase_difference_rad": s.get("max_phase_difference_rad"),
        "max_rocking_deg": s.get("max_rocking_deg"),
        "warnings": list(s["warnings"]),
    }


def envelope(probe: Probe, mission, controller, log=print) -> dict:
    """The largest magnitude of ``probe`` flown ``ok`` (grid, then bisection)."""
    flights = {}

    def ok(x: float) -> bool:
        f = fly_once(probe.make(mission, x), controller)
        flights[x] = f
        log(f"  {probe.name} {x:g} {probe.unit}: {f['status']}")
        return f["status"] == "ok"

    last_ok, first_bad = 0.0, None
    for x in probe.grid:
        if ok(x):
            last_ok = x
        else:
            first_bad = x
            break
    if first_bad is not None:
        for _ in range(probe.bisections):
            mid = 0.5 * (last_ok + first_bad)
            if ok(mid):
                last_ok = mid
            else:
                first_bad = mid
    return {
        "what": probe.what,
        "unit": probe.unit,
        "largest_ok": last_ok,
        "first_not_ok": first_bad,  # None: ok up to the end of the grid
        "resolution": None if first_bad is None else first_bad - last_ok,
        "at_largest_ok": flights.get(last_ok),
        "at_first_not_ok": None if first_bad is None else flights[first_bad],
        "flights": len(flights),
    }


def design_models() -> dict:
    """The paper mission with the controller designed on each model (configs/paper_mission*.yaml)."""
    from flapcli.config import load_mission
    from flapcli.fly_mission import build_controller

    out = {}
    for name, file in (
        ("flown", "paper_mission.yaml"),
        ("quasi_steady", "paper_mission_quasi_steady.yaml"),
        ("averaged", "paper_mission_averaged.yaml"),
    ):
        path = ROOT / "configs" / file
        if path.exists():
            m = load_mission(path)
            out[name] = fly_once(m, build_controller(m))
    return out


#: Issue 19's single perturbations, flown with the disturbance observer on (the guide's table
#: "the observer on"): key, the guide's row label, the probe and magnitude (None: nothing changed).
OBSERVER_FLIGHTS = (
    ("nominal", "nothing changed", None, 0.0),
    ("mass_heavier_10", "mass +10 %", "mass_heavier", 10.0),
    ("mass_lighter_10", "mass -10 %", "mass_lighter", 10.0),
    ("chord_left_shorter_3", "left wing's chord -3 %", "chord_left_shorter", 3.0),
    ("cg_z_0.2", "centre of mass 0.2 mm along body z", "cg_z", 0.2),
    ("wind_y_0.3", "steady wind 0.3 m/s along +Y, unknown (`wind_trim: false`)", "wind_y", 0.3),
    ("gust_z_0.5", "1-cosine gust, 0.5 m/s peak along +Z, 50 ms at t = 2 s", "gust_z", 0.5),
    ("sensor_noise_1", "sensor noise 0.1 mm, 0.2 deg, 5 deg/s", "sensor_noise", 1.0),
    ("quasi_steady", "designed on the simplified model (`design_model: quasi_steady`)", None, 0.0),
)


def observer_flights(log=print, on: bool = True) -> dict:
    """The paper mission with ``controller.feedback.disturbance_observer`` on (``on``; the
    default of the flown design) or off, the controller designed once for the paper vehicle,
    flown with each of :data:`OBSERVER_FLIGHTS` (the last designed on the simplified model, the
    observer on or off as well)."""
    from flapcli.fly_mission import build_controller

    m = paper_mission()
    spec = m.controller
    ctl = build_controller(m)
    ctl.observer = on  # controller.feedback.disturbance_observer
    out = {}
    for key, _label, probe, x in OBSERVER_FLIGHTS:
        if key == "quasi_steady":
            qs = replace(
                m,
                controller=replace(
                    spec,
                    design_model="quasi_steady",
                    feedback=replace(spec.feedback, disturbance_observer=on),
                ),
            )
            out[key] = fly_once(qs, build_controller(qs))
        elif probe is None:
            out[key] = fly_once(m, ctl)
        elif available(PROBES[probe]):
            out[key] = fly_once(PROBES[probe].make(m, x), ctl)
        else:
            continue
        log(f"  observer {'on' if on else 'off'} {key}: {out[key]['status']}")
    return out


def tolerance_study(workers: int = 2) -> dict:
    """configs/tolerance_study.yaml (one nominal controller, 64 flights): the share of the flights
    per status and the percentiles of their tracking errors, as its summary gives them."""
    from flapcli.config import load_sweep
    from flapcli.report.sweep_job import flight_summary
    from flapcli.study.designs import generate_designs
    from flapcli.study.sweep import run_sweep

    spec = load_sweep(ROOT / "configs" / "tolerance_study.yaml")
    t0 = time.perf_counter()
    df = run_sweep(spec, workers=workers).table
    elapsed = time.perf_counter() - t0
    s = flight_summary(spec, df, len(generate_designs(spec)), elapsed, {})
    return {
        "parameters": list(spec.paths),
        "flights": s["flights"],
        "fly_status_fractions": s["fly_status_fractions"],
        "tracking_percentiles": s["tracking_percentiles"],
        "warnings": sorted({w for ws in df["fly_warnings"].dropna() for w in str(ws).split("; ") if w}),
    }


def study_from(folder: Path) -> dict:
    """The tolerance study as a finished ``flapcli sweep configs/tolerance_study.yaml`` folder
    has it (its summary.json and results.csv)."""
    import pandas as pd

    s = json.loads((folder / "summary.json").read_text())
    df = pd.read_csv(folder / "results.csv", keep_default_na=False, na_values=[""])
    return {
        "parameters": list(df.columns[2 : df.columns.get_loc("status")]),  # design_index, design_id first
        "flights": s["flights"],
        "fly_status_fractions": s["fly_status_fractions"],
        "tracking_percentiles": s["tracking_percentiles"],
        "warnings": sorted({w for ws in df["fly_warnings"].dropna() for w in str(ws).split("; ") if w}),
    }


GUIDE = Path(__file__).with_name("robustness.md")
README = ROOT / "README.md"


def blocks(data: dict) -> dict:
    """Each generated block whose data the JSON has: (page, its opening marker's first words, its
    closing marker) and its text."""
    makers = (  # the JSON key, the page, the block's name in its markers, the renderer
        ("envelope", GUIDE, "the envelope table", table),
        ("design_models", GUIDE, "the design models", design_models_table),
        ("tolerance_study", GUIDE, "the tolerance study", study_text),
        ("observer_flights", GUIDE, "the observer flights", observer_table),
        ("no_observer_flights", GUIDE, "the flights without the observer", no_observer_table),
        ("envelope", README, "robustness", readme_block),
    )
    return {
        (page, "<!-- " + name.removeprefix("the "), f"<!-- end of {name} -->"): make(data)
        for key, page, name, make in makers
        if data.get(key)
    }


def block_text(page: str, opening: str, closing: str) -> str:
    """The text between a generated block's markers (the opening marker's line excluded)."""
    start = page.index(opening)
    end = page.index(closing, start)
    return page[start:end].split("\n", 1)[1].strip()


def render(data: dict) -> list[Path]:
    """Rewrite every generated block from ``data``; returns the pages changed."""
    return rewrite(blocks(data))


def rewrite(made: dict) -> list[Path]:
    """Write each block of ``made`` ({(page, opening, closing): text}, as :func:`blocks` gives
    them) between its markers; returns the pages changed (each written atomically)."""
    changed = []
    for path in dict.fromkeys(p for p, _, _ in made):
        page = old = path.read_text()
        for (p, opening, closing), text in made.items():
            if p != path:
                continue
            start = page.index(opening)
            head = page.index("\n", start) + 1
            end = page.index(closing, start)
            page = page[:head] + text + "\n" + page[end:]
        if page != old:
            tmp = path.with_name(path.name + ".tmp")
            tmp.write_text(page)
            tmp.replace(path)
            changed.append(path)
    return changed


def _save(data: dict, out: Path) -> None:
    """Write the JSON; when it is the one beside this file, re-render the pages from it."""
    tmp = out.with_name(out.name + ".tmp")
    tmp.write_text(json.dumps(data, indent=1, sort_keys=True) + "\n")
    tmp.replace(out)
    if out.resolve() == OUT.resolve():
        for path in render(data):
            print(f"rewrote {path.relative_to(ROOT)}", file=sys.stderr)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", action="append", help="probe(s) to refresh (default all that exist)")
    ap.add_argument("--no-design-models", action="store_true")
    ap.add_argument(
        "--design-models", action="store_true", help="refresh only the flights designed on each model"
    )
    ap.add_argument("--study", action="store_true", help="run only the tolerance study")
    ap.add_argument(
        "--observer-flights", action="store_true", help="refresh only the flights with the observer on"
    )
    ap.add_argument(
        "--no-observer-flights", action="store_true", help="refresh only the flights with the observer off"
    )
    ap.add_argument("--out", type=Path, default=OUT, help="the JSON to update (default: beside this file)")
    ap.add_argument(
        "--study-from", type=Path, help="record the tolerance study from a finished sweep folder instead"
    )
    ap.add_argument("--render", action="store_true", help="fly nothing: rewrite the generated blocks")
    args = ap.parse_args(argv)
    from flapcli.fly_mission import build_controller

    out = args.out
    data = json.loads(out.read_text()) if out.exists() else {}
    if args.render:
        for path in render(data):
            print(f"rewrote {path.relative_to(ROOT)}")
        return
    data.setdefault("envelope", {})
    if args.design_models:
        data["design_models"] = design_models()
        _save(data, out)
        print(design_models_table(data))
        return
    if args.observer_flights:
        data["observer_flights"] = observer_flights(log=lambda s: print(s, file=sys.stderr))
        _save(data, out)
        print(observer_table(data))
        return
    if args.no_observer_flights:
        data["no_observer_flights"] = observer_flights(log=lambda s: print(s, file=sys.stderr), on=False)
        _save(data, out)
        print(no_observer_table(data))
        return
    if args.study or args.study_from:
        data["tolerance_study"] = study_from(args.study_from) if args.study_from else tolerance_study()
        _save(data, out)
        print(json.dumps(data["tolerance_study"], indent=1))
        return
    m = paper_mission()
    t0 = time.perf_counter()
    ctl = build_controller(m)
    data["nominal_design_s"] = time.perf_counter() - t0
    ctl_off = copy.deepcopy(ctl)
    ctl_off.observer = False  # controller.feedback.disturbance_observer: false
    for name, probe in PROBES.items():
        if args.only and name not in args.only:
            continue
        if not available(probe):
            print(f"{name}: skipped ({probe.needs} does not exist in this flapcli)", file=sys.stderr)
            data["envelope"].pop(name, None)
            continue
        flown = ctl_off if probe.observer is False else ctl
        data["envelope"][name] = envelope(probe, m, flown, log=lambda s: print(s, file=sys.stderr))
    if not args.no_design_models and not args.only:
        data["design_models"] = design_models()
        data["observer_flights"] = observer_flights(log=lambda s: print(s, file=sys.stderr))
        data["no_observer_flights"] = observer_flights(log=lambda s: print(s, file=sys.stderr), on=False)
    _save(data, out)
    print(table(data))
    if "design_models" in data:
        print(design_models_table(data))
    if "observer_flights" in data:
        print(observer_table(data))
    print(readme_block(data))


def study_text(data: dict) -> str:
    """The guide's sentence on the tolerance study, from the JSON."""
    t = data["tolerance_study"]
    fr = t["fly_status_fractions"]
    pos = t["tracking_percentiles"].get("fly_max_position_error_m", {})
    att = t["tracking_percentiles"].get("fly_max_attitude_error_deg", {})
    out = (
        f"Of its {t['flights']} flights, {100 * fr['ok']:.3g} % are `ok`, {100 * fr['degraded']:.3g} % "
        f"`degraded` and {100 * fr['diverged']:.3g} % `diverged`."
    )
    if pos and att:
        out += (
            f" Over the flights that finished, the largest position error has a median of "
            f"{1e3 * pos['p50']:.3g} mm and a 95th percentile of {1e3 * pos['p95']:.3g} mm, the largest "
            f"attitude error {att['p50']:.3g} and {att['p95']:.3g} deg."
        )
    return out


def design_models_table(data: dict) -> str:
    """The guide's table of the paper mission flown with the controller designed on each model."""
    rows = [
        "| design (`controller.design_model`) | status | max position error | final position error "
        "| max attitude error | max wing phase difference |",
        "|---|---|---|---|---|---|",
    ]
    for name, f in data.get("design_models", {}).items():
        rows.append(
            f"| `{name}` | {f['status']} | {1e3 * f['max_position_error_m']:.3g} mm "
            f"| {1e3 * f['final_position_error_m']:.3g} mm | {f['max_attitude_error_deg']:.3g} deg "
            f"| {f['max_phase_difference_rad']:.3g} rad |"
        )
    return "\n".join(rows)


def _status(f: dict) -> str:
    if f["status"] == "ok":
        return "ok"
    cycle = any(w.startswith("wingbeat-to-wingbeat limit cycle") for w in f["warnings"])
    return f"**{f['status']}**" + (" (limit cycle)" if cycle else "")


def observer_table(data: dict, key: str = "observer_flights") -> str:
    """The guide's table of issue 19's single perturbations flown with the observer on."""
    rows = [
        "| flown with | status | max position error | final position error | max attitude error "
        "| max wing phase difference |",
        "|---|---|---|---|---|---|",
    ]
    flights = data.get(key, {})
    for name, label, _probe, _x in OBSERVER_FLIGHTS:
        f = flights.get(name)
        if f is None:
            continue
        rows.append(
            f"| {label} | {_status(f)} | {1e3 * f['max_position_error_m']:.3g} mm "
            f"| {1e3 * f['final_position_error_m']:.3g} mm | {f['max_attitude_error_deg']:.3g} deg "
            f"| {f['max_phase_difference_rad']:.2g} rad |"
        )
    return "\n".join(rows)


def no_observer_table(data: dict) -> str:
    """The guide's table of issue 19's single perturbations flown with the observer off."""
    return observer_table(data, "no_observer_flights")


#: README's envelope rows: (label, the probes whose largest ``ok`` magnitudes it quotes, joined by " / ")
README_ENVELOPE = (
    ("mass heavier / lighter than the design", ("mass_heavier", "mass_lighter")),
    ("left wing's chord shorter than the right's", ("chord_left_shorter",)),
    ("centre of mass off along body z", ("cg_z",)),
    ("steady wind along +Y, unknown to the controller", ("wind_y",)),
    ("1-cosine gust along +Z, 50 ms (peak speed)", ("gust_z",)),
    ("sensor noise, times (0.1 mm, 0.2 deg, 5 deg/s)", ("sensor_noise",)),
)
README_DESIGNS = (
    ("flown", "`flown` (default)"),
    ("quasi_steady", "`quasi_steady`"),
    ("averaged", "`averaged`"),
)


def readme_block(data: dict) -> str:
    """README's "Robustness" numbers: the envelope, the tolerance study's fractions and the
    paper mission designed on each model, from the JSON."""
    env = data["envelope"]
    rows = [
        "| change, alone (paper vehicle, paper mission) | largest flown `ok` |",
        "|---|---|",
    ]
    for label, names in README_ENVELOPE:
        if all(n in env for n in names):
            largest = " / ".join(_fmt(env[n]["largest_ok"], env[n]["unit"]) for n in names)
            rows.append(f"| {label} | {largest} |")
    out = "\n".join(rows)
    t = data.get("tolerance_study")
    if t:
        fr = t["fly_status_fractions"]
        out += (
            f"\n\nThe tolerance study (`configs/tolerance_study.yaml`, {t['flights']} flights, every "
            f"tolerance and the wind and noise at once): {100 * fr['ok']:.3g} % `ok`, "
            f"{100 * fr['degraded']:.3g} % `degraded`, {100 * fr['diverged']:.3g} % `diverged`."
        )
    dm = data.get("design_models", {})
    if dm:
        out += (
            "\n\nThe paper mission with the controller designed on each model, the truth model flown "
            "(`quasi_steady` and `averaged`: the simplified model alone):"
            "\n\n| `controller.design_model` | status | max attitude error "
            "| final position error |\n|---|---|---|---|"
        )
        for key, label in README_DESIGNS:
            f = dm.get(key)
            if f is not None:
                out += (
                    f"\n| {label} | {_status(f)} | {f['max_attitude_error_deg']:.3g} deg "
                    f"| {1e3 * f['final_position_error_m']:.3g} mm |"
                )
    return out


def _fmt(x: float | None, unit: str) -> str:
    return "-" if x is None else f"{x:.3g} {unit}"


def table(data: dict) -> str:
    """The envelope table of the guide, from the JSON."""
    rows = [
        "| change (alone, paper mission) | largest flown `ok` | first not `ok` (status) "
        "| at the largest `ok`: max position / attitude error |",
        "|---|---|---|---|",
    ]
    for name in PROBES:
        e = data["envelope"].get(name)
        if e is None:
            continue
        bad = e["at_first_not_ok"]
        beyond = (
            "none on the grid" if bad is None else f"{_fmt(e['first_not_ok'], e['unit'])} ({bad['status']})"
        )
        at = e["at_largest_ok"]
        err = (
            "-"
            if at is None
            else f"{1e3 * at['max_position_error_m']:.3g} mm / {at['max_attitude_error_deg']:.3g} deg"
        )
        rows.append(f"| {e['what']} | {_fmt(e['largest_ok'], e['unit'])} | {beyond} | {err} |")
    return "\n".join(rows)


if __name__ == "__main__":
    main()
