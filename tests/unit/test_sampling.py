"""flapcli's own Latin hypercube and normal quantiles against scipy.stats (the independent
route: the library flapcli no longer imports for them)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from flapcli.study.designs import latin_hypercube, normal_ppf


@settings(max_examples=40, deadline=None)
@given(n=st.integers(1, 300), d=st.integers(1, 8), seed=st.integers(0, 2**32 - 1))
def test_latin_hypercube_is_scipys(n, d, seed):
    from scipy.stats import qmc

    ref = qmc.LatinHypercube(d=d, seed=np.random.default_rng(seed)).random(n)
    np.testing.assert_array_equal(latin_hypercube(n, d, seed), ref)


def test_latin_hypercube_fills_each_stratum_once():
    u = latin_hypercube(50, 3, 7)
    assert np.all((u > 0) & (u < 1))
    for j in range(3):
        assert sorted(np.floor(u[:, j] * 50).astype(int)) == list(range(50))


@pytest.mark.parametrize("u", [np.linspace(1e-12, 1 - 1e-12, 2001), np.array([[0.5, 0.975], [0.025, 1e-9]])])
def test_normal_ppf_is_scipys(u):
    from scipy.stats import norm

    # AS241 is accurate to about 1e-16 relative; scipy's ndtri to about the same
    np.testing.assert_allclose(normal_ppf(u), norm.ppf(u), rtol=1e-13, atol=1e-14)
    assert normal_ppf(u).shape == u.shape
