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


#: symmetric vehicles across the design box's wings and roots (make_vehicle's arguments)
BOX_WINGS = {
    "chord": st.floats(3e-3, 6e-3),
    "frac": st.floats(0.0, 0.5),
    "length": st.floats(10e-3, 20e-3),
    "alpha": st.floats(30.0, 60.0),
    "dx": st.floats(0.5e-3, 3.5e-3),
    "dz": st.floats(-0.3e-3, 0.3e-3),
}


@given(**BOX_WINGS)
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


def _stability(v, inertia=None, mass=None):
    hp = hover_trim(v)
    cycles = rocking.held_cycles(hp.omega0, hp.u)
    I = v.inertia_diag if inertia is None else inertia
    return rocking.stability_derivatives(hp.k, v.mass if mass is None else mass, I, cycles)


SYMMETRIC_ROWS, SYMMETRIC_COLUMNS = [0, 2, 4], [0, 2, 4]  # Fx, Fz, My; u, w, q
ANTISYMMETRIC_ROWS, ANTISYMMETRIC_COLUMNS = [1, 3, 5], [1, 3, 5]  # Fy, Mx, Mz; v, p, r


@given(**BOX_WINGS)
def test_stability_derivatives_mirror_symmetry(chord, frac, length, alpha, dx, dz):
    """Mirroring a symmetric vehicle in its y = 0 plane flips v, p, r and Fy, Mx, Mz: the
    derivatives coupling the symmetric motion (u, w, q) to the antisymmetric loads, and back,
    vanish on the free body too. The simplified model does not see the velocity normal to the
    stroke plane (u): its column is zero. Tolerance: the rocking is iterated to 1e-10 m/s and
    1e-8 rad/s; 1e-7 of each row's largest derivative is far above that and far below any
    derivative the design uses."""
    v = make_vehicle(chord, frac, length, alpha, dx=dx, dz=dz)
    S = _stability(v)
    scale = np.abs(S).max(axis=1, keepdims=True)
    rel = np.abs(S) / np.where(scale > 0, scale, 1.0)  # a row may vanish whole (Fx: dz = 0)
    assert rel[np.ix_(SYMMETRIC_ROWS, ANTISYMMETRIC_COLUMNS)].max() <= 1e-7
    assert rel[np.ix_(ANTISYMMETRIC_ROWS, SYMMETRIC_COLUMNS)].max() <= 1e-7
    assert rel[:, 0].max() <= 1e-7


def test_a_held_body_turning_is_the_wings_moving_with_the_turn():
    """With the body held (no rocking), a rate about z moves each wing's centre of pressure
    along y at r times the roots' x offset (the spar stays in the stroke plane, whose normal
    is x), and a rate about y along z at -q times it: every row of the r column is dx times
    the v column, and of the q column -dx times the w column (rigid-body kinematics, not the
    loads' formula). Tolerance: round-off of the central differences, 1e-6 of the column."""
    v = paper_vehicle()
    dx = v.wing_root[0]
    S = _stability(v, inertia=1e12 * np.asarray(v.inertia_diag), mass=1e12 * v.mass)
    assert np.abs(S[:, 5] - dx * S[:, 1]).max() <= 1e-6 * np.abs(S[:, 5]).max()
    assert np.abs(S[:, 4] + dx * S[:, 2]).max() <= 1e-6 * np.abs(S[:, 4]).max()


def test_the_rocking_turns_a_side_velocity_into_a_moment_about_z():
    """A side velocity unbalances the wings' drag: on the free body the roll rocking it drives
    rectifies into a moment about z, as a wing phase difference does. For Table 2 the
    blade-element model flown on its orbit gives dMz/dv = +2.1e-7 N m/(m/s) against -2.2e-8
    with the body moving steadily (MODEL.md, flapcli.identify.orbit_stability): the free-body
    simplified model reverses the sign too, within 25 % of the flown value (what is left is the
    flow's angle to the wing, which the simplified model has not: 21 % for Table 2), and the
    rocking's share halves when Ixx doubles, within 3 % (first order in the roll rocking). The
    counter-torque dMx/dp is the drag's, which the simplified model has: within 2 % of the
    blade-element model's -4.8643e-8 N m s/rad (MODEL.md)."""
    v = paper_vehicle()
    I = np.asarray(v.inertia_diag, float)
    held = _stability(v, inertia=1e12 * I, mass=1e12 * v.mass)
    free = _stability(v)
    assert held[5, 1] < 0 < free[5, 1]
    assert free[5, 1] == pytest.approx(2.1e-7, rel=0.25)
    doubled = _stability(v, inertia=I * np.array([2.0, 1.0, 1.0]))
    assert doubled[5, 1] - held[5, 1] == pytest.approx(0.5 * (free[5, 1] - held[5, 1]), rel=0.03)
    assert free[3, 3] == pytest.approx(-4.8643e-8, rel=0.02)
