"""docs/guides/robustness.md quotes docs/guides/robustness_envelope.json, which
docs/guides/robustness_envelope.py wrote (several minutes of flights, so not rerun whole here):
a cheap test checks the page against the JSON, a slow one flies the mass envelope's edges again."""

import importlib.util
import json
import math
import sys
from dataclasses import replace

import pytest

from ..conftest import CONFIGS, KICK_ATTITUDE_DEG, KICK_RATES

ROOT = CONFIGS.parent
GUIDE = ROOT / "docs" / "guides" / "robustness.md"
DATA = ROOT / "docs" / "guides" / "robustness_envelope.json"
_spec = importlib.util.spec_from_file_location(
    "robustness_envelope", ROOT / "docs" / "guides" / "robustness_envelope.py"
)
envelope = importlib.util.module_from_spec(_spec)
sys.modules["robustness_envelope"] = envelope  # its dataclasses look their module up there
_spec.loader.exec_module(envelope)


def _data():
    return json.loads(DATA.read_text())


def test_the_guide_quotes_the_envelope_the_script_wrote():
    page = GUIDE.read_text()
    start = page.index("<!-- envelope table")
    end = page.index("<!-- end of the envelope table -->")
    table = page[start:end].split("\n", 1)[1].strip()
    assert table == envelope.table(_data()), "regenerate: python docs/guides/robustness_envelope.py"
    # the prose's claims about the mass envelope's edges
    e = _data()["envelope"]
    edges = [e[k]["at_largest_ok"] for k in ("mass_heavier", "mass_lighter")]
    assert [f"{f['max_rocking_deg']:.2g}" for f in edges] == ["0.32", "0.86"]
    assert "rock 0.32 and 0.86 deg" in page
    for f in edges:  # "the attitude error stays within 4 deg, the wings within 0.06 rad of phase"
        assert f["status"] == "ok" and f["max_attitude_error_deg"] < 4.0
        assert f["max_phase_difference_rad"] < 0.06 and f["max_rocking_deg"] < 1.0
    # what ends it: heavier, the position tolerance alone; lighter, a limit cycle
    bad = e["mass_heavier"]["at_first_not_ok"]
    assert bad["status"] == "degraded" and len(bad["warnings"]) == 1
    assert bad["warnings"][0].startswith("tracking: position error")
    bad = e["mass_lighter"]["at_first_not_ok"]
    assert bad["status"] == "degraded" and bad["warnings"][0].startswith("wingbeat-to-wingbeat limit cycle")
    assert "limit_cycle_coherence 0.96" in bad["warnings"][0] and "coherence 0.96" in page
    for k, att in (("chord_left_shorter", "4.82"), ("cg_z", "4.9")):  # what ends these: attitude
        bad = e[k]["at_first_not_ok"]
        assert bad["status"] == "degraded" and len(bad["warnings"]) == 1
        assert bad["warnings"][0].startswith("tracking: attitude error")
        assert f"{e[k]['at_largest_ok']['max_attitude_error_deg']:.3g}" == att
    assert "4.82 and 4.9 deg" in page
    for k, att in (("wind_y", "5.05"), ("gust_z", "5.16")):  # one step beyond: the attitude
        w = e[k]["at_first_not_ok"]["warnings"]
        assert len(w) == 1 and w[0].startswith(f"tracking: attitude error up to {att} deg")
    # the noise ends in a limit cycle that repeats itself (not the jitter of the noise)
    w = e["sensor_noise"]["at_first_not_ok"]["warnings"]
    assert "limit_cycle_coherence 0.84" in w[0] and "coherence 0.84" in page
    ok_noise = e["sensor_noise"]["at_largest_ok"]
    assert ok_noise["max_position_error_m"] < 1e-3 and ok_noise["max_attitude_error_deg"] < 2.0
    assert e["chord_left_shorter"]["largest_ok"] == 3.0 and "now flies 3 %" in page
    # issue 19's single perturbations: every one ok with the default controller
    assert all(f["status"] == "ok" for f in _data()["observer_flights"].values())
    # the flights designed on each model: the simplified designs fly the paper mission ok
    start = page.index("<!-- design models")
    end = page.index("<!-- end of the design models -->")
    assert page[start:end].split("\n", 1)[1].strip() == envelope.design_models_table(_data())
    for name in ("flown", "quasi_steady", "averaged"):
        f = _data()["design_models"][name]
        assert f["status"] == "ok" and f["max_attitude_error_deg"] <= 5.0
        assert f["final_position_error_m"] <= 1e-3 and f["max_phase_difference_rad"] < 0.3
    # the tolerance study's sentence
    start = page.index("<!-- tolerance study")
    end = page.index("<!-- end of the tolerance study -->")
    assert page[start:end].split("\n", 1)[1].strip() == envelope.study_text(_data())
    # the kick the page describes is the suite's
    assert KICK_ATTITUDE_DEG == (0.0, 0.3, -0.2) and all(KICK_RATES)
    assert "a tilt of 0.3 deg in pitch and 0.2 deg in yaw" in page


def test_every_generated_block_is_what_the_script_renders_from_the_json():
    """README's "Robustness" numbers and the guide's tables and sentence are the script's
    rendering of the JSON (`python docs/guides/robustness_envelope.py --render` rewrites them)."""
    data = _data()
    made = envelope.blocks(data)
    pages = {p for p, _, _ in made}
    assert pages == {GUIDE, ROOT / "README.md"}
    # every block the pages carry is rendered: the observer flights and README's included
    assert len(made) == 6  # with the flights without the observer
    for (path, opening, closing), text in made.items():
        assert envelope.block_text(path.read_text(), opening, closing) == text, (
            f"{path.name} {opening!r}: regenerate with python docs/guides/robustness_envelope.py --render"
        )
    readme = (ROOT / "README.md").read_text()
    assert len(readme.splitlines()) <= 200
    block = envelope.block_text(readme, "<!-- robustness", "<!-- end of robustness -->")
    # the README quotes each single change's envelope, the study's three fractions and the three designs
    for name in ("mass_heavier", "mass_lighter", "chord_left_shorter", "cg_z", "wind_y", "gust_z"):
        e = data["envelope"][name]
        assert f"{e['largest_ok']:.3g} {e['unit']}" in block
    assert f"{data['envelope']['sensor_noise']['largest_ok']:.3g} x" in block
    for share in data["tolerance_study"]["fly_status_fractions"].values():
        assert f"{100 * share:.3g} %" in block
    for name in ("flown", "quasi_steady", "averaged"):
        assert f"`{name}`" in block
    # the observer table names each flight of the script, in its order
    page = GUIDE.read_text()
    table = envelope.block_text(page, "<!-- observer flights", "<!-- end of the observer flights -->")
    labels = [row.split(" | ")[0].lstrip("| ") for row in table.splitlines()[2:]]
    flown = data["observer_flights"]
    assert labels == [label for key, label, _, _ in envelope.OBSERVER_FLIGHTS if key in flown]


@pytest.mark.slow
def test_the_mass_envelope_edges_fly_as_the_json_says():
    """The largest mass errors flown ok are ok again, and the first beyond them are not."""
    from flapcli.fly_mission import build_controller

    m = envelope.paper_mission()
    ctl = build_controller(m)
    e = _data()["envelope"]
    for name in ("mass_heavier", "mass_lighter"):
        probe = envelope.PROBES[name]
        ok = envelope.fly_once(probe.make(m, e[name]["largest_ok"]), ctl)
        bad = envelope.fly_once(probe.make(m, e[name]["first_not_ok"]), ctl)
        assert ok["status"] == "ok" and bad["status"] != "ok"
        # the same flights as the script's, to the last digits printed
        ref = e[name]["at_largest_ok"]["max_position_error_m"]
        assert ok["max_position_error_m"] == pytest.approx(ref, rel=1e-9)
        assert math.isfinite(bad["max_position_error_m"])
    # the probe changes the flown vehicle only
    assert (
        replace(m.vehicle, mass=m.vehicle.mass * 1.1) == envelope.PROBES["mass_heavier"].make(m, 10.0).vehicle
    )
