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
