"""The "auto" boundary estimate: its normal derivative as weights on the first rows."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.interpolate import make_interp_spline

from trispline_core.scheme.boundary import _normal_derivative

from ..conftest import random_axis


@pytest.mark.parametrize("nodes", [2, 3, 5, 8, 40])
def test_the_normal_derivative_is_the_spline_through_the_first_rows(rng, nodes):
    """The weights combine the rows into what the spline through all of them gives
    (the estimate's definition), to rounding."""
    t = random_axis(rng, nodes - 1, start=-2.0, span=3.0)
    rows = rng.normal(size=(nodes, 57)) * 10.0 ** rng.uniform(-3, 3, size=57)
    q = min(nodes, 8)
    want = make_interp_spline(t[:q], rows[:q], k=min(5, q - 1))(t[0], 1)
    got = _normal_derivative(t, rows)
    scale = np.abs(rows[:q]).max(axis=0) / (t[q - 1] - t[0])
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-11 * scale.max())
    assert np.all(np.abs(got - want) <= 1e-11 * scale)
