"""Issue 19 item 5: the paper's robustness experiment, the controller designed on the simplified
model (``design_model: quasi_steady`` or ``averaged``) flying the truth model.

The numbers of docs/guides/controller-design-models.md come from the script beside it
(docs/guides/controller_design_models.py); these tests run it. What they pin: the simplified
design (with the wing-phase loads the simplified model makes on a free body) is stable on the
truth model and flies the start of the paper mission with the wings in phase, and the
diagnosis of why it needs those loads (without them, an unstable yaw / wing-phase mode).
"""

import importlib.util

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
def test_the_simplified_design_is_stable_on_the_truth_model(linear):
    """The loop as implemented, designed on the simplified model with the wing-phase loads it
    makes on a free body and evaluated against the truth model identified on its orbit, is
    stable; the derived phase yaw is the identified one within 10 % (the blade-element model's
    angle-of-attack part, MODEL.md: 8 % of it, is not in the simplified model)."""
    assert linear["spectral_radius_quasi_steady"] < 1.0
    assert linear["designed_spectral_radius_quasi_steady"] < 1.0
    assert linear["phase_yaw_derived_Nm_per_rad"] == pytest.approx(
        linear["phase_yaw_identified_Nm_per_rad"], rel=0.1
    )


@pytest.mark.slow
def test_without_the_phase_loads_the_simplified_design_has_an_unstable_yaw_and_phase_mode(linear):
    """The diagnosis: on the closed forms alone (no phase loads) the loop as implemented is
    unstable, in the yaw rate and the wing phase; it is stable once the design is given the
    phase's yaw moment, and not with a fifth of it: the design must know that load (its sign
    and, within a factor of about two, its size)."""
    assert linear["designed_spectral_radius"] < 1.0
    assert linear["spectral_radius_closed_forms_only"] > 1.1  # grows by >10 % a wingbeat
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


@pytest.mark.slow
@pytest.mark.parametrize("design", ["quasi_steady", "averaged"])
def test_simplified_designs_fly_the_start_with_the_wings_in_phase(design):
    """The first 3 s of the paper mission (the first turn, 90 deg, and 30 mm of the first leg)
    from a small asymmetric kick: ok, within the mission's 10 mm, the attitude within 5 deg
    from the start (9.3 deg and the wings drifting to antiphase without the phase loads), the
    wings within 0.3 rad of each other (the phase the reference may ask for)."""
    f = measure.flight(CONFIGS / f"paper_mission_{design}.yaml", duration=3.0, kick=True)
    assert f["status"] == "ok"
    assert f["max_position_error_m"] <= 10e-3
    assert f["max_attitude_error_deg"] <= 5.0
    assert f["max_phase_difference_after_0.5s_rad"] <= 0.3
