"""Planform integrals against adaptive quadrature, and docs/theory/model.md's Table 2 numbers."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad

from flapcli.geometry import chord_at, planform, span_nodes
from flapcli.vehicle import Wing


def _quad(f, wing):
    # split at the kink so quad sees smooth pieces; tolerance 1e-13 relative
    a = quad(f, 0, wing.taper_start, epsrel=1e-13)[0] if wing.taper_start > 0 else 0.0
    return a + quad(f, wing.taper_start, wing.length, epsrel=1e-13)[0]


@settings(max_examples=40, deadline=None)
@given(c=st.floats(1e-3, 10e-3), frac=st.floats(0.0, 0.95), R=st.floats(5e-3, 40e-3))
def test_planform_matches_quadrature(c, frac, R):
    wing = Wing(chord=c, taper_start=frac * R, length=R, alpha=0.7)
    pf = planform(wing)
    IA = _quad(lambda r: r**2 * chord_at(wing, r), wing)
    I3 = _quad(lambda r: r**3 * chord_at(wing, r), wing)
    I2c2 = _quad(lambda r: r**2 * chord_at(wing, r) ** 2, wing)
    assert pf.IA == pytest.approx(IA, rel=1e-10)
    assert pf.ycp == pytest.approx(I3 / IA, rel=1e-10)
    assert pf.xcp == pytest.approx(-0.5 * I2c2 / IA, rel=1e-10)


def test_table2_planform(paper):
    # docs/theory/model.md: IA = 1.4040e-9 m^4, ycp = 9.0115 mm, xcp = -0.99487 mm
    pf = planform(paper.wing)
    assert pf.IA == pytest.approx(1.4040e-9, rel=1e-4)
    assert pf.ycp == pytest.approx(9.0115e-3, rel=1e-4)
    assert pf.xcp == pytest.approx(-0.99487e-3, rel=1e-4)


def test_gauss_span_nodes_exact_for_still_air_loads(paper):
    # 3 points per straight piece integrate degree <= 5 exactly: r^2 c and r^3 c, r^2 c^2
    r, w = span_nodes(paper.wing, 3)
    pf = planform(paper.wing)
    c = chord_at(paper.wing, r)
    assert np.sum(w * r**2 * c) == pytest.approx(pf.IA, rel=1e-13)
    assert np.sum(w * r**3 * c) / pf.IA == pytest.approx(pf.ycp, rel=1e-13)


@pytest.mark.parametrize("b_frac", [0.0, 0.3, 0.999999, 1.0])
def test_planform_integrals_against_quadrature_including_the_rectangular_limit(b_frac):
    """The closed forms (the taper's factor L = R - b taken out) against composite Gauss
    quadrature of c(r) r^k on each straight piece (exact for these polynomials, to round-off):
    a rectangular wing (b = R) is the limit, with no division by R - b."""
    from flapcli.geometry import gauss_legendre, planform_moments
    from flapcli.vehicle import Wing

    c, R = 4e-3, 15e-3
    wing = Wing(chord=c, taper_start=b_frac * R, length=R, alpha=0.7)
    x, w = gauss_legendre(8)
    tot = {"area": 0.0, "IA": 0.0, "I3": 0.0, "I2c2": 0.0}
    for lo, hi in ((0.0, wing.taper_start), (wing.taper_start, R)):
        if hi <= lo:
            continue
        r = lo + (hi - lo) * (x + 1) / 2
        # the chord just inside the piece (c(r) is continuous, the Gauss nodes are interior)
        cr = chord_at(wing, r)
        wt = w * (hi - lo) / 2
        tot["area"] += float(wt @ cr)
        tot["IA"] += float(wt @ (cr * r**2))
        tot["I3"] += float(wt @ (cr * r**3))
        tot["I2c2"] += float(wt @ (cr**2 * r**2))
    m = planform_moments(c, wing.taper_start, R)
    for k, v in tot.items():
        assert float(m[k]) == pytest.approx(v, rel=1e-12), k
    if b_frac == 1.0:  # the rectangle: c R, c R^3 / 3, c R^4 / 4, c^2 R^3 / 3
        assert float(m["IA"]) == pytest.approx(c * R**3 / 3, rel=1e-14)
        assert float(m["I3"]) == pytest.approx(c * R**4 / 4, rel=1e-14)
        assert float(m["area"]) == pytest.approx(c * R, rel=1e-14)
