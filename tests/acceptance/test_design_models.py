"""Issue 19 item 5: the paper's robustness experiment, the controller designed on the simplified
model (``design_model: quasi_steady`` or ``averaged``) flying the truth model.

The numbers of docs/guides/controller-design-models.md come from the script beside it
(docs/guides/controller_design_models.py); these tests run it. What they pin: the heading error
the simplified designs leave after the start-up (their heading integral and their turn rate),
and the diagnosis of what is still missing (an unstable yaw / wing-phase mode that a design
without the phase's yaw moment cannot remove).
"""

import importlib.util
import math

import pytest

from ..conftest import CONFIGS

_spec = importlib.util.spec_from_file_location(
    "controller_design_models", CONFIGS.parent / "docs" / "guides" / "controller_design_models.py"
)
measure = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(measure)


@pytest.fixture(scope="module")
def linear():
    return measure.linear(CONFIGS / "paper_mission_quasi_steady.yaml")


@pytest.mark.slow
def test_the_simplified_design_leaves_an_unstable_yaw_and_phase_mode(linear):
    """The loop as implemented (designed on the closed forms, flying the identified truth
    model) is unstable, in the yaw rate and the wing phase; it is stable once the design is
    given the phase's yaw moment, and not with a fifth of it: the design must know that load
    (its sign and, within a factor of about two, its size), which the simplified model lacks."""
    assert linear["designed_spectral_radius"] < 1.0
    assert linear["spectral_radius_quasi_steady"] > 1.1  # grows by >10 % a wingbeat
    mode = linear["unstable_mode"]
    assert mode["r"] == pytest.approx(1.0) and mode["phase"] > 0.2  # normalised eigenvector
    assert linear["spectral_radius_given_phase_yaw"]["1"] < 1.0
    assert linear["spectral_radius_given_phase_yaw"]["0.2"] > 1.0
    # slower yaw loops (the differential frequency 33 times dearer) and a phase-lock term on
    # the differential frequency do not remove it (the growth goes with the loop gain's root)
    assert min(linear["spectral_radius_nu_scale_times"].values()) > 1.1
    assert min(linear["spectral_radius_phase_lock_gain_per_s"].values()) > 1.1
    # leaving the yaw axis alone does not help: the flown model's lateral hover is unstable
    assert linear["spectral_radius_without_yaw_control"] > 1.0
    # the phase's moment and the differential frequency's direct one have opposite signs: a
    # right-half-plane zero, tens of rad/s (62 for Table 2), inside the yaw loop's bandwidth
    assert linear["phase_yaw_identified_Nm_per_rad"] * linear["frequency_yaw_Nms_per_rad"] < 0
    assert 20.0 < linear["rhp_zero_rad_s"] < 200.0
    # the differential bias (the simplified model's other yaw input: a moment only in the
    # wingbeat it changes) gives, from zero to its limit, about half the angular impulse one
    # 90 deg turn's rectified yaw asks for
    assert linear["differential_bias_impulse_from_zero_Nms"] < 0.75 * linear["turn_yaw_impulse_Nms_per_90deg"]


@pytest.mark.slow
@pytest.mark.parametrize("design", ["quasi_steady", "averaged"])
def test_simplified_designs_hold_heading_after_the_start(design):
    """The first 3 s of the paper mission (the first turn, 90 deg, and 30 mm of the first leg):
    the flight finishes, the position stays within the mission's 10 mm tolerance, and after
    the first second the attitude error is within 5 deg (32 deg with neither the heading
    integral nor the turn-rate limit). The start-up transient (9.4 deg) and the wings' drift to
    antiphase are not fixed (the guide's 'What is left')."""
    f = measure.flight(CONFIGS / f"paper_mission_{design}.yaml", duration=3.0)
    assert f["status"] in ("ok", "degraded")  # not diverged
    assert f["max_position_error_m"] <= 10e-3
    assert f["attitude_error_after_1s_deg"] <= 5.0
    assert math.isfinite(f["max_attitude_error_deg"])
