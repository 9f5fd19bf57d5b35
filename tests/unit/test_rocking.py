"""The simplified model on a free body (flapcli.rocking): the wing-phase loads the simplified
controller design derives from it, checked against symmetry, limits and the blade-element
model's measurements (MODEL.md: identified by flying the truth model with the body free)."""

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from flapcli import rocking
from flapcli.control.trim import hover_trim
from flapcli.vehicle import paper_vehicle

from ..conftest import make_vehicle


def _phase_loads(v, inertia=None, mass=None):
    hp = hover_trim(v)
    cycles = rocking.held_cycles(hp.omega0, hp.u)
    I = v.inertia_diag if inertia is None else inertia
    return rocking.phase_loads(hp.k, v.mass if mass is None else mass, I, cycles)


@given(
    chord=st.floats(3e-3, 6e-3),
    frac=st.floats(0.0, 0.5),
    length=st.floats(10e-3, 20e-3),
    alpha=st.floats(30.0, 60.0),
    dx=st.floats(0.5e-3, 3.5e-3),
    dz=st.floats(-0.3e-3, 0.3e-3),
)
def test_mirror_symmetry(chord, frac, length, alpha, dx, dz):
    """Mirroring a symmetric vehicle in its y = 0 plane swaps the wings, i.e. turns theta into
    -theta, and flips Fy, Mx and Mz: the derivatives of Fx, Fz and My in theta vanish, and
    with the wings in phase the body's antisymmetric motion (v, p, r) is zero. Tolerance: the
    rocking is iterated to 1e-10 m/s and 1e-8 rad/s, far below 1e-9 of the weight (and of the
    weight times the wing length) per 0.05 rad of phase."""
    v = make_vehicle(chord, frac, length, alpha, dx=dx, dz=dz)
    pw = _phase_loads(v)
    force = 1e-9 * v.weight / 0.05
    assert abs(pw[0]) <= force and abs(pw[2]) <= force
    assert abs(pw[4]) <= force * length
    assert abs(pw[5]) > 1e5 * force * length  # while the yaw moment is there
    hp = hover_trim(v)
    _, x, _ = rocking.rocking_orbit(hp.k, v.mass, v.inertia_diag, rocking.held_cycles(hp.omega0, hp.u))
    assert np.abs(x[:, [1, 3, 5]]).max() <= 1e-12 * (1.0 + np.abs(x).max())


def test_a_body_held_fixed_has_no_phase_loads():
    """Each wing's cycle mean does not depend on when it flaps: with the body held (mass and
    inertia 1e12 times the vehicle's) the phase loads vanish, to a part in 1e9 of the free
    body's (the rocking, and so the loads, scale as the inverse inertia)."""
    v = paper_vehicle()
    free = _phase_loads(v)
    held = _phase_loads(v, inertia=1e12 * v.inertia_diag, mass=1e12 * v.mass)
    assert np.all(np.abs(held) <= 1e-9 * np.abs(free).max())


def test_paper_vehicle_against_the_blade_element_model():
    """MODEL.md, measured on the truth model with the body free (short flights on the periodic
    orbit, one wing held back): dMz/dtheta = +8.7e-7 N m/rad for Table 2, and 1.68e-6, 8.7e-7,
    4.4e-7, 2.2e-7 for Ixx times 0.5, 1, 2, 4 (the roll rocking); with roll locked 92 % smaller.
    The free-body simplified model has no angle-of-attack change (the velocity normal to the
    stroke plane), the part MODEL.md finds left with roll locked: 8 % of 8.7e-7, 7e-8 N m/rad,
    which does not shrink with Ixx. Tolerance: that part, absolute (or 5 % where it is larger:
    MODEL.md gives two digits)."""
    v = paper_vehicle()
    I = np.asarray(v.inertia_diag, float)
    for scale, measured in ((0.5, 1.68e-6), (1.0, 8.7e-7), (2.0, 4.4e-7), (4.0, 2.2e-7)):
        pw = _phase_loads(v, inertia=I * np.array([scale, 1.0, 1.0]))
        assert pw[5] == pytest.approx(measured, rel=0.05, abs=7e-8)
    locked = _phase_loads(v, inertia=I * np.array([1e12, 1.0, 1.0]))
    assert abs(locked[5]) <= 0.1 * _phase_loads(v)[5]


def test_an_asymmetric_design_vehicle_is_identified_at_its_wings_mean_frequency():
    """A vehicle whose left wing is 3 % shorter in chord trims at unequal wing frequencies;
    the phase loads are those of both wings at their mean frequency, finite and of the
    symmetric vehicle's size (within 10 %: the loads scale with the wings' drag and lift)."""
    from flapcli.vehicle import WingOverride

    v = paper_vehicle()
    a = replace(v, wing_left=WingOverride(chord=0.97 * v.wing.chord))
    hp = hover_trim(a)
    assert hp.u[2] != hp.u[3]
    omega = hp.omega0 + 0.5 * (hp.u[2] + hp.u[3])
    pw = rocking.phase_loads(hp.k, a.mass, a.inertia_diag, rocking.held_cycles(omega, hp.u))
    assert np.all(np.isfinite(pw))
    assert pw[5] == pytest.approx(_phase_loads(v)[5], rel=0.1)
