"""The numbers the docs quote in prose, recomputed (cheaply) and compared.

Numbers in ``console`` blocks are compared with what the commands print (test_blocks.py); the
ones below sit in the text. Each check finds the sentence on its page (so that a reworded page
fails here rather than going unchecked) and compares the number in it with the code, the
shipped files or the test that enforces it. Tolerances: a number the docs round is compared to
its rounding (one unit in the last digit quoted); a threshold or a constant exactly.
"""

from __future__ import annotations

import importlib
import inspect
import math
import pkgutil
import re
import subprocess
import sys

import numpy as np
import pytest

import flapcli

from .blocks import ROOT, blocks, tolerance

GUIDES = ROOT / "docs" / "guides"


def _text(page: str) -> str:
    return " ".join((ROOT / page).read_text(encoding="utf-8").split())  # one line: phrases wrap


def _quoted(page: str, pattern: str) -> list[str]:
    """The numbers a phrase of a page quotes (pattern: a regex whose groups are the numbers)."""
    m = re.search(pattern, _text(page))
    assert m, f"{page} no longer says {pattern!r}: update the page and this test together"
    return list(m.groups())


def _close(quoted: str, value: float) -> bool:
    return math.isclose(float(quoted), value, rel_tol=0.0, abs_tol=tolerance(quoted) * (1 + 1e-9))


def _constant(name: str):
    """A module-level constant of flapcli, wherever it is defined (modules move; names stay)."""
    found = {}
    for info in pkgutil.walk_packages(flapcli.__path__, "flapcli."):
        if info.name.endswith(("__main__", ".cli")) or ".report." in info.name:
            continue
        module = importlib.import_module(info.name)
        if name in vars(module) and not inspect.ismodule(vars(module)[name]):
            found.setdefault(id(vars(module)[name]), vars(module)[name])
    assert len(found) == 1, f"{name}: {len(found)} definitions"
    return next(iter(found.values()))


def test_flight_health_thresholds():
    lcr, sat = _quoted(
        "docs/guides/vehicles-and-missions.md",
        r"`limit_cycle_coherence`, above ([\d.e-]+)\), inputs at a limit in more than (\d+) %",
    )
    assert float(lcr) == _constant("LIMIT_CYCLE_RATIO_MAX")
    assert float(sat) / 100 == _constant("SATURATED_FRACTION_MAX")


def test_feasibility_tolerance():
    (tol,) = _quoted(
        "docs/guides/design-studies.md", r"no constraint is violated by more than ([\d.e-]+) of its bound"
    )
    assert float(tol) == _constant("FEASIBILITY_TOL")


def test_bad_input_exit_status(tmp_path):
    """Exit status 2 for bad input, one line naming the file and the key (getting started)."""
    (two,) = _quoted("docs/guides/getting-started.md", r"\| (\d) \| bad input: one line per problem")
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\nmass: -1 mg\n")
    out = subprocess.run(
        [sys.executable, "-m", "flapcli", "validate", str(bad)], capture_output=True, text=True
    )
    assert out.returncode == int(two) and "bad.yaml" in out.stderr


def _legs(name: str) -> np.ndarray:
    m = flapcli.load_mission(ROOT / "configs" / name)
    return np.diff(np.array([w.position for w in m.waypoints]), axis=0)


def test_the_fast_mission_is_the_paper_mission_scaled():
    (k,) = _quoted("docs/guides/vehicles-and-missions.md", r"the same legs ([\d.]+) times longer")
    (k2,) = _quoted("docs/guides/controller.md", r"The same legs ([\d.]+) times longer")
    ratio = _legs("fast_mission.yaml") / np.where(
        _legs("paper_mission.yaml") == 0, np.nan, _legs("paper_mission.yaml")
    )
    assert np.allclose(ratio[np.isfinite(ratio)], float(k)) and k2 == k
    (length, time) = _quoted("docs/guides/controller.md", r"([\d.]+) m legs in about (\d+) s each")
    fast = flapcli.load_mission(ROOT / "configs" / "fast_mission.yaml")
    horizontal = np.linalg.norm(_legs("fast_mission.yaml")[:, 1:], axis=1)
    assert np.allclose(horizontal[[0, 2, 3]], float(length), rtol=0.01)  # the three level legs
    t = np.diff([w.time for w in fast.waypoints])
    assert np.all(np.abs(t[[0, 2, 3]] - float(time)) <= 0.5)  # "about"


def test_the_paper_mission_legs():
    """controller.md: 40 mm along Y, a climb of 20 mm with 40 mm along Z, two level legs of 40 mm,
    a descent of 20 mm."""
    along_y, climb, along_z, level, descent = _quoted(
        "docs/guides/controller.md",
        r"while translating (\d+) mm along Y, a climb of (\d+) mm while moving (\d+) mm along Z, "
        r"two constant-altitude legs of (\d+) mm and a descent of (\d+) mm",
    )
    legs_mm = np.round(_legs("paper_mission.yaml") * 1e3, 9)
    expected = [
        (0, float(along_y), 0),
        (float(climb), 0, float(along_z)),
        (0, 0, float(level)),
        (0, -float(level), 0),
        (-float(descent), 0, 0),
    ]
    np.testing.assert_allclose(legs_mm, expected, atol=1e-9)


def test_the_envelope_is_the_tests():
    """controller.md's design box, fleet missions and criteria are test_envelope's."""
    from tests.acceptance import test_envelope as env

    page = "docs/guides/controller.md"
    q = _quoted(
        page,
        r"mass (\d+)-(\d+) mg, wing length (\d+)-(\d+) mm, chord (\d+)-(\d+) mm, taper start up to half "
        r"the length, hinge angle (\d+)-(\d+) deg, wing root ([\d.]+)-([\d.]+) mm above the centre of "
        r"gravity and within ([\d.]+) mm of it fore and aft, body height (\d+)-(\d+) mm",
    )
    b = env.BOX
    box = [
        *(v * 1e6 for v in b["mass"]),
        *(v * 1e3 for v in b["length"]),
        *(v * 1e3 for v in b["chord"]),
        *b["alpha_deg"],
        *(v * 1e3 for v in b["root_x"]),
        b["root_z"][1] * 1e3,
        *(v * 1e3 for v in b["height"]),
    ]
    assert b["taper_fraction"] == (0.0, 0.5) and b["root_z"][0] == -b["root_z"][1]
    np.testing.assert_allclose([float(x) for x in q], box, rtol=1e-12)
    # the frequency range: the fleet's two ends, by the closed form
    lo, hi = _quoted(page, r"hover frequencies from about (\d+) to (\d+) Hz")
    f = {n: flapcli.hover_frequency(env.box_vehicle(n, *v)) / (2 * math.pi) for n, v in env.FLEET.items()}
    assert _close(lo, min(f.values())) or abs(float(lo) - min(f.values())) < 1  # "about": to the Hz
    assert abs(float(hi) - max(f.values())) < 1
    # the missions and the criteria the fleet test asserts
    hover_s, hover_mm, leg_mm, turn, legs_mm, att = _quoted(
        page,
        r"hover for (\d+) s within (\d+) mm and fly two legs of (\d+) mm \(a (\d+) deg heading turn, then "
        r"a climbing leg\) within (\d+) mm, with its attitude error within (\d+) deg",
    )
    source = inspect.getsource(env.test_fleet_hovers_and_flies_two_legs)
    assert f"duration={float(hover_s)}" in source
    assert f"_check(h, {int(hover_mm)}e-3)" in source and f"_check(t, {int(legs_mm)}e-3)" in source
    assert f"<= {float(att)}" in inspect.getsource(env._check)
    first_leg = np.array(env.TWO_LEGS[1].position) - np.array(env.TWO_LEGS[0].position)
    assert np.isclose(np.linalg.norm(first_leg) * 1e3, float(leg_mm)) and first_leg[1] > 0  # along +Y
    assert turn == "90"  # a leg along +Y from a heading facing +Z: the table of headings


def test_the_paper_wing_power_is_the_one_the_controller_page_prints():
    (quoted,) = _quoted(
        "docs/guides/design-studies.md", r"The paper's wing flies the same mission at ([\d.]+) mW"
    )
    (console,) = [b for b in blocks(GUIDES / "controller.md") if "paper_mission.yaml" in b.text]
    printed = re.search(r"mean aerodynamic power ([\d.]+) mW", console.text).group(1)
    assert quoted == printed  # that block is compared with the flight itself (test_blocks.py)


def _matrix(text: str, rows: int) -> np.ndarray:
    values = [[float(x) for x in re.findall(r"-?\d\.\d+e[-+]\d+|(?<![\w.])0(?![\w.])", ln)] for ln in text]
    return np.array([v for v in values if v][:rows])


@pytest.mark.parametrize("timing", ["paper", "realizable"])
def test_the_reference_matrices_of_the_model(timing):
    """theory/model.md prints B_A1 and B_A2 of Table 2 to 7 digits (paper timing, and the My row
    of the realizable one): each entry within half a unit of its 7th digit, plus the closed
    form's agreement with quadrature (1e-9)."""
    model = [b for b in blocks(ROOT / "docs" / "theory" / "model.md") if b.lang == "text"]
    d = flapcli.control_derivatives(flapcli.paper_vehicle(), numerical=False)
    b1, b2 = d.B_A1[timing]["closed_form"], d.B_A2[timing]["closed_form"]
    if timing == "paper":
        lines = model[0].text.splitlines()
        split = next(i for i, ln in enumerate(lines) if "eta_prev_R" in ln)
        got = [(_matrix(lines[:split], 6), b1), (_matrix(lines[split:], 6), b2)]
    else:
        lines = model[1].text.splitlines()
        got = [(_matrix(lines[:1], 1), b1[4:5, 4:]), (_matrix(lines[1:2], 1), b2[4:5, :])]
    for printed, computed in got:
        assert printed.shape == computed.shape
        scale = np.abs(printed) + (printed == 0)
        assert np.all(np.abs(printed - computed) <= 5e-7 * scale + 1e-9 * np.abs(computed) + 1e-18)
