"""Ranks, named directions, controllability and attainable sets."""

import numpy as np
import pytest

from flapcli.analysis import (
    actuation_schemes,
    attainable_wrench,
    controllability,
    hover_model,
    name_directions,
    numerical_rank,
    rank_analysis,
    stability_derivatives,
)


@pytest.fixture(scope="module")
def ranks():
    from flapcli.vehicle import paper_vehicle

    return rank_analysis(paper_vehicle())


def test_ranks_4_5_6(ranks):
    assert ranks.schemes["sccpfm"].rank == 4
    assert ranks.schemes["bobweight"].rank == 5
    assert ranks.schemes["bias"].rank == 6


def test_named_missing_directions(ranks):
    assert ranks.schemes["sccpfm"].uncontrollable_directions == ["Fy", "My independently of Fz"]
    assert ranks.schemes["bobweight"].uncontrollable_directions == ["Fy"]
    assert ranks.schemes["bias"].uncontrollable_directions == []
    assert ranks.schemes["bias"].persistent["uncontrollable_directions"] == ["Fy"]


def test_rank_deficient_with_roundoff_noise_is_deficient():
    rng = np.random.default_rng(3)
    B = rng.normal(size=(6, 6))
    B[:, 5] = 2.0 * B[:, 1] - 0.5 * B[:, 3]
    B += 1e-16 * np.abs(B).max() * rng.normal(size=B.shape)
    assert numerical_rank(B)[0] == 5
    assert np.linalg.matrix_rank(B, tol=0) == 6  # a zero tolerance would call it full rank


def test_hover_dynamics_controllable_despite_rank_deficient_wrench(ranks):
    for name in ("sccpfm", "bobweight", "bias"):
        assert ranks.schemes[name].hover["rank"] == 12
        assert ranks.schemes[name].hover["gramian_min_eig"] > 0
    assert ranks.schemes["bias"].five_dof["hover_controllability_rank"] == 12


def test_uncontrollable_modes_found_by_pbh():
    # remove the yaw-ish input path: a scheme with only Fx cannot reach lateral states
    from flapcli.vehicle import paper_vehicle

    v = paper_vehicle()
    stab = stability_derivatives(v)
    B = np.zeros((6, 1))
    B[0, 0] = 1.0
    m = hover_model(v, B, stab)
    c = controllability(m.A, m.B, np.ones(12), np.ones(1))
    assert c["rank"] < 12 and len(c["uncontrollable_modes"]) > 0


def test_open_loop_hover_has_the_pendulum_instability(ranks):
    unstable = [z for z in ranks.hover_modes if z.real > 1e-9]
    assert len(unstable) == 2 and all(abs(z.imag) > 1 for z in unstable)


def test_attainable_respects_every_bound():
    from flapcli.vehicle import paper_vehicle

    for sch in actuation_schemes(paper_vehicle()).values():
        Bp = np.linalg.pinv(sch.B)
        for a in attainable_wrench(sch.B, sch.input_bounds):
            if a["pinv"] == 0:
                continue
            e = np.zeros(6)
            e[["Fx", "Fy", "Fz", "Mx", "My", "Mz"].index(a["axis"])] = a["sign"] * a["pinv"]
            u = Bp @ e
            lo, hi = sch.input_bounds[:, 0], sch.input_bounds[:, 1]
            assert np.all(u >= lo * (1 + 1e-9) - 1e-15) and np.all(u <= hi * (1 + 1e-9) + 1e-15)
            j = a["saturates"]
            assert min(abs(u[j] - lo[j]), abs(u[j] - hi[j])) <= 1e-9 * max(abs(lo[j]), hi[j])
            assert a["optimal"] >= a["pinv"] * (1 - 1e-9)


def test_scaled_results_do_not_depend_on_units(tmp_path):
    from flapcli.config import load_vehicle

    a = tmp_path / "si.yaml"
    a.write_text(
        "mass: 9.0e-5\nbody: {height: 0.014, width: 0.008, depth: 0.003}\n"
        "wing: {chord: 0.004, taper_start: 0.003, length: 0.015, alpha: 0.7853981633974483}\n"
        "wing_root: {x: 0.002, y: 0.004, z: 0}\nlimits: {eta_max: 0.17453292519943295}\n"
    )
    b = tmp_path / "other.yaml"
    b.write_text(
        "mass: 0.09 g\nbody: {height: 1.4 cm, width: 8000 um, depth: 0.3 cm}\n"
        "wing: {chord: 0.4 cm, taper_start: 3 mm, length: 1.5 cm, alpha: 45 deg}\n"
        "wing_root: {x: 0.2 cm, y: 4 mm, z: 0 m}\nlimits: {eta_max: 10 deg}\n"
    )
    ra = rank_analysis(load_vehicle(a)).to_dict()
    rb = rank_analysis(load_vehicle(b)).to_dict()
    for s in ("sccpfm", "bobweight", "bias"):
        assert ra[s]["condition_number_scaled"] == pytest.approx(rb[s]["condition_number_scaled"], rel=1e-9)
        np.testing.assert_allclose(
            ra[s]["singular_values_scaled"], rb[s]["singular_values_scaled"], rtol=1e-9
        )
        assert ra[s]["rank"] == rb[s]["rank"]


def test_name_directions_examples():
    n = np.zeros((6, 2))
    n[1, 0] = 1.0
    n[2, 1], n[4, 1] = 0.3, -0.95
    assert name_directions(n) == ["Fy", "My independently of Fz"]
