"""Big grids: a 4001×4001-node spline builds and evaluates (about 0.6 GB)."""

from __future__ import annotations

import numpy as np
import pytest

from trispline_core import TriSpline


@pytest.mark.slow
def test_4001_by_4001_nodes_build_and_evaluate():
    n = 4001
    x = np.linspace(0.0, 1.0, n)
    z = np.sin(7 * x)[:, None] * np.cos(5 * x)[None, :]
    s = TriSpline(x, x, z)
    rng = np.random.default_rng(1)
    i, j = rng.integers(0, n, (2, 1000))
    np.testing.assert_allclose(s(x[i], x[j]), z[i, j], rtol=0, atol=1e-12)
    xq, yq = rng.uniform(0, 1, (2, 10**5))
    assert np.abs(s(xq, yq) - np.sin(7 * xq) * np.cos(5 * yq)).max() < 1e-9
    assert all(np.isfinite(a).all() for a in (s.sx, s.sy, s.sxy))
