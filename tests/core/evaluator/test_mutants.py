"""Evaluation tests written to fail on hand-made mutants that survived the rest of the suite (issue 14).

* A point exactly on a cell's diagonal belongs to triangle I (``v >= u`` in the kernels):
  its second derivatives, which jump across the diagonal, are triangle I's.
* The uniform-grid fast path is taken only for truly uniform axes (``_is_uniform``,
  relative tolerance 1e-12): a graded grid evaluates exactly as the binary search does.
"""

from __future__ import annotations

import numpy as np
import pytest

from trispline_core import TriSpline
from trispline_core.evaluator import kernels
from trispline_core.scheme.patches import MONOMIAL_POWERS


def _patch_derivative(coef, ds, dt, s, t):
    """∂^(ds+dt)/∂s^ds ∂t^dt of ``Σ coef[r] s^a t^b`` (MONOMIAL_POWERS) at (s, t)."""
    out = 0.0
    for c, (a, b) in zip(coef, MONOMIAL_POWERS):
        if a >= ds and b >= dt:
            fa = np.prod(np.arange(a - ds + 1, a + 1)) if ds else 1.0
            fb = np.prod(np.arange(b - dt + 1, b + 1)) if dt else 1.0
            out += c * fa * fb * s ** (a - ds) * t ** (b - dt)
    return out


def _random_spline(seed, x, y):
    rng = np.random.default_rng(seed)
    shape = (len(x), len(y))
    return TriSpline(
        x, y, rng.normal(size=shape), rng.normal(size=shape), rng.normal(size=shape), rng.normal(size=shape)
    )


@pytest.mark.parametrize("nu", [(2, 0), (1, 1), (0, 2)])
def test_second_derivatives_on_the_diagonal_are_triangle_ones(nu):
    # the same nonuniform axis for x and y: on the diagonal of cell (i, i), u and v are
    # the very same float, so the tie v == u is really met
    axis = np.array([0.0, 0.3, 0.45, 1.0, 1.2, 1.9])
    s = _random_spline(7, axis, axis)
    coef = s.monomial_coefficients()
    cells = np.arange(len(axis) - 1)
    tau = np.array([0.125, 0.37, 0.5, 0.81])
    q = (axis[cells, None] + tau[None, :] * np.diff(axis)[:, None]).ravel()
    i = np.repeat(cells, len(tau))
    u = (q - axis[i]) / np.diff(axis)[i]
    h = np.diff(axis)[i]
    expected = np.array([_patch_derivative(coef[c, c, 0], nu[0], nu[1], uu, uu) for c, uu in zip(i, u)])
    expected /= h ** nu[0] * h ** nu[1]
    other = np.array([_patch_derivative(coef[c, c, 1], nu[1], nu[0], uu, uu) for c, uu in zip(i, u)])
    other /= h ** nu[0] * h ** nu[1]
    assert np.min(np.abs(expected - other)) > 1e-3  # the two triangles disagree there
    np.testing.assert_allclose(s(q, q, nu=nu), expected, rtol=1e-11, atol=1e-11)
    np.testing.assert_allclose(np.diagonal(s.grid(q, q, nu=nu)), expected, rtol=1e-11, atol=1e-11)


def _graded(cells: int) -> np.ndarray:
    """Steps growing linearly by 18 % across the axis (0.91 … 1.09 of the mean)."""
    steps = np.linspace(0.91, 1.09, cells)
    return np.concatenate([[0.0], np.cumsum(steps)])


def test_graded_grid_evaluates_as_the_binary_search_does():
    x, y = _graded(60), _graded(50)[::-1] * -1.0
    y = y - y[0]
    s = _random_spline(11, x, y)
    assert s._uniform == (False, False)
    rng = np.random.default_rng(5)
    xq = rng.uniform(x[0], x[-1], 4000)
    yq = rng.uniform(y[0], y[-1], 4000)
    # reference: the cell by searchsorted, the value from that triangle's monomials
    coef = s.monomial_coefficients()
    i = np.clip(np.searchsorted(x, xq, side="right") - 1, 0, len(x) - 2)
    j = np.clip(np.searchsorted(y, yq, side="right") - 1, 0, len(y) - 2)
    u = (xq - x[i]) / np.diff(x)[i]
    v = (yq - y[j]) / np.diff(y)[j]
    first = v >= u
    ss, tt = np.where(first, u, v), np.where(first, v, u)
    c = coef[i, j, np.where(first, 0, 1)]
    reference = sum(c[:, r] * ss**a * tt**b for r, (a, b) in enumerate(MONOMIAL_POWERS))
    scale = np.abs(reference).max()
    np.testing.assert_allclose(s(xq, yq), reference, rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(s.value_and_gradient(xq, yq)[0], reference, rtol=0, atol=1e-12 * scale)
    grid = s.grid(xq[:300], yq[:200])
    np.testing.assert_allclose(grid, s(xq[:300, None], yq[None, :200]), rtol=0, atol=1e-12 * scale)
    # and the binary-search kernel itself agrees
    out = np.empty(xq.size)
    kernels.evaluate(s.x, s.y, s.z, s.sx, s.sy, s.sxy, xq, yq, 0, 0, False, False, out)
    np.testing.assert_allclose(s(xq, yq), out, rtol=0, atol=1e-12 * scale)


def test_uniform_grid_takes_the_fast_path_and_agrees():
    x = np.linspace(0.0, 3.0, 31)
    s = _random_spline(2, x, x)
    assert s._uniform == (True, True)
    rng = np.random.default_rng(1)
    xq, yq = rng.uniform(0, 3, 2000), rng.uniform(0, 3, 2000)
    out = np.empty(xq.size)
    kernels.evaluate(s.x, s.y, s.z, s.sx, s.sy, s.sxy, xq, yq, 0, 0, False, False, out)
    np.testing.assert_array_equal(s(xq, yq), out)
