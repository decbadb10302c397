"""Property-based tests (hypothesis) over hostile grids.

Grids from 1×1 to 30×30 cells, steps varying by up to 10⁴ between cells,
values up to 1e6 in magnitude, offsets far from the origin (x ≈ 1e5).  The
default profile keeps the suite fast; ``HYPOTHESIS_PROFILE=long pytest ...``
runs many more examples.
"""

from __future__ import annotations

import os

import numpy as np
import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from trispline_core import TriSpline  # noqa: E402

from .test_spline import max_gradient_jump  # noqa: E402

settings.register_profile("default", max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("long", max_examples=500, deadline=None, suppress_health_check=[HealthCheck.too_slow])
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "default"))


@st.composite
def axes(draw, max_cells=30):
    cells = draw(st.integers(1, max_cells))
    log_steps = draw(st.lists(st.floats(0, 4), min_size=cells, max_size=cells))  # ratio up to 1e4
    scale = draw(st.sampled_from([1e-3, 1.0, 1e3]))
    offset = draw(st.sampled_from([0.0, -7.5, 1e5]))
    steps = scale * 10.0 ** np.array(log_steps)
    return offset + np.concatenate([[0.0], np.cumsum(steps)])


@st.composite
def grids(draw, max_cells=30):
    x = draw(axes(max_cells))
    y = draw(axes(max_cells))
    seed = draw(st.integers(0, 2**32 - 1))
    amplitude = draw(st.sampled_from([1e-6, 1.0, 1e6]))
    kind = draw(st.sampled_from(["noise", "smooth", "flat"]))
    rng = np.random.default_rng(seed)
    if kind == "noise":
        z = amplitude * rng.uniform(-1, 1, (x.size, y.size))
    elif kind == "smooth":
        u = (x - x[0]) / (x[-1] - x[0])
        v = (y - y[0]) / (y[-1] - y[0])
        z = amplitude * np.sin(3 * u)[:, None] * np.cos(2 * v)[None, :]
    else:
        z = np.full((x.size, y.size), amplitude)
    return x, y, z


def _finite_params(s):
    return all(np.isfinite(a).all() for a in (s.sx, s.sy, s.sxy))


@given(grids())
def test_interpolates_and_stays_finite(g):
    x, y, z = g
    s = TriSpline(x, y, z)
    assert _finite_params(s)
    got = s(x[:, None], y[None, :])
    assert np.isfinite(got).all()
    assert np.abs(got - z).max() <= 1e-12 * max(np.abs(z).max(), 1e-300)


@given(grids(max_cells=8))
def test_c1_relative_to_the_parameter_scale(g):
    x, y, z = g
    s = TriSpline(x, y, z)
    data_slope = np.abs(z).max() / min(np.diff(x).min(), np.diff(y).min())
    scale = max(np.abs(s.sx).max(), np.abs(s.sy).max(), data_slope)
    assert max_gradient_jump(s, samples=3) <= 1e-8 * scale


@given(grids())
def test_marching_orders_agree(g):
    x, y, z = g
    a = TriSpline(x, y, z, order="columns")
    b = TriSpline(x, y, z, order="rows")
    for name in ("sx", "sy", "sxy"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))


@given(axes(12), axes(12), st.lists(st.floats(-1, 1), min_size=10, max_size=10))
def test_reproduces_cubics_in_scaled_coordinates(x, y, c):
    """A cubic in (X, Y) = ((x − x0)/Lx, (y − y0)/Ly), exact boundary data → reproduced."""
    x0, lx, y0, ly = x[0], x[-1] - x[0], y[0], y[-1] - y[0]
    powers = [(a, b) for a in range(4) for b in range(4 - a)]

    def f(X, Y, dx=0, dy=0):
        U, V = (X - x0) / lx, (Y - y0) / ly
        out = 0.0
        for coef, (a, b) in zip(c, powers):
            if a >= dx and b >= dy:
                fa = np.prod(range(a - dx + 1, a + 1)) if dx else 1
                fb = np.prod(range(b - dy + 1, b + 1)) if dy else 1
                out = out + coef * fa * fb * U ** (a - dx) * V ** (b - dy)
        return out / lx**dx / ly**dy

    z = f(x[:, None], y[None, :])
    s = TriSpline(x, y, z, boundary=lambda X, Y: (f(X, Y, 1, 0), f(X, Y, 0, 1), f(X, Y, 1, 1)))
    rng = np.random.default_rng(0)
    xq, yq = rng.uniform(x[0], x[-1], 100), rng.uniform(y[0], y[-1], 100)
    scale = max(1.0, np.abs(z).max())
    # rounding in the recursion grows with the ratio of neighbouring steps (found by hypothesis: steps
    # 1e-3 next to 7 gave 2.0e-8); 1e-8 up to a ratio of 1e3, then like its square
    h, k = np.diff(x), np.diff(y)
    ratio = float(np.max(np.r_[1.0, h[1:] / h[:-1], h[:-1] / h[1:], k[1:] / k[:-1], k[:-1] / k[1:]]))
    assert np.abs(s(xq, yq) - f(xq, yq)).max() <= 1e-8 * scale * max(1.0, (ratio / 1e3) ** 2)
