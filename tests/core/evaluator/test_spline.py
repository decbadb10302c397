"""TriSpline: interpolation, C¹, polynomial reproduction, invariances, evaluation API."""

from __future__ import annotations

import pickle
from math import factorial

import numpy as np
import pytest

from trispline_core import BB_INDICES, MONOMIAL_POWERS, TriSpline

from ..conftest import franke, random_axis


def _grid(rng, m, n, start=(0.0, 0.0), span=(1.0, 1.0), ratio=4.0):
    return (random_axis(rng, m, start[0], span[0], ratio), random_axis(rng, n, start[1], span[1], ratio))


def triangle_poly(s, i, j, tri, u, v):
    """Value and (∂x, ∂y) of triangle ``tri`` of cell (i, j) at cell coordinates (u, v),
    from the exact monomial coefficients (valid off the triangle too)."""
    c = s.monomial_coefficients()[i, j, tri]
    h, k = s.x[i + 1] - s.x[i], s.y[j + 1] - s.y[j]
    a, b = (u, v) if tri == 0 else (v, u)
    val = sum(cc * a**p * b**q for cc, (p, q) in zip(c, MONOMIAL_POWERS))
    da = sum(cc * p * a ** max(p - 1, 0) * b**q for cc, (p, q) in zip(c, MONOMIAL_POWERS))
    db = sum(cc * q * a**p * b ** max(q - 1, 0) for cc, (p, q) in zip(c, MONOMIAL_POWERS))
    du, dv = (da, db) if tri == 0 else (db, da)
    return val, du / h, dv / k


def max_gradient_jump(s, samples=5):
    """Largest gradient jump across any edge, from the two adjacent triangles' polynomials."""
    m, n = s.cells
    t = np.linspace(0, 1, samples)
    worst = 0.0
    for i in range(m):
        for j in range(n):
            # diagonal of cell (i, j)
            a, b = triangle_poly(s, i, j, 0, t, t), triangle_poly(s, i, j, 1, t, t)
            worst = max(worst, *(np.abs(p - q).max() for p, q in zip(a, b)))
            if i + 1 < m:  # vertical edge x = x_{i+1}: II of (i, j) | I of (i+1, j)
                a = triangle_poly(s, i, j, 1, np.ones_like(t), t)
                b = triangle_poly(s, i + 1, j, 0, np.zeros_like(t), t)
                worst = max(worst, *(np.abs(p - q).max() for p, q in zip(a, b)))
            if j + 1 < n:  # horizontal edge y = y_{j+1}: I of (i, j) | II of (i, j+1)
                a = triangle_poly(s, i, j, 0, t, np.ones_like(t))
                b = triangle_poly(s, i, j + 1, 1, t, np.zeros_like(t))
                worst = max(worst, *(np.abs(p - q).max() for p, q in zip(a, b)))
    return worst


@pytest.mark.parametrize("m,n", [(1, 1), (3, 7), (12, 9)])
def test_interpolates_the_nodes(rng, m, n):
    x, y = _grid(rng, m, n)
    z = rng.normal(size=(m + 1, n + 1))
    s = TriSpline(x, y, z)
    got = s(x[:, None], y[None, :])
    assert np.abs(got - z).max() <= 1e-12 * np.abs(z).max()


@pytest.mark.parametrize("seed", range(4))
def test_c1_across_every_edge_on_random_nonuniform_grids(seed):
    rng = np.random.default_rng(seed)
    m, n = rng.integers(2, 9, size=2)
    x, y = _grid(rng, m, n, ratio=10.0)
    z = np.sin(3 * x[:, None]) * np.cos(2 * y[None, :]) + 0.1 * rng.normal(size=(m + 1, n + 1))
    s = TriSpline(x, y, z)
    scale = max(np.abs(s.sx).max(), np.abs(s.sy).max())
    assert max_gradient_jump(s) <= 1e-9 * scale


def test_values_and_derivatives_match_the_exact_polynomials(rng):
    x, y = _grid(rng, 6, 5)
    s = TriSpline(x, y, rng.normal(size=(7, 6)))
    for _ in range(50):
        i, j = rng.integers(0, 6), rng.integers(0, 5)
        u, v = rng.uniform(size=2)
        tri = 0 if v >= u else 1
        xq, yq = x[i] + u * (x[i + 1] - x[i]), y[j] + v * (y[j + 1] - y[j])
        want = triangle_poly(s, i, j, tri, u, v)
        got = s.value_and_gradient(xq, yq)
        np.testing.assert_allclose(got, want, rtol=1e-11, atol=1e-11)
        for nu, w in zip([(0, 0), (1, 0), (0, 1)], want):
            np.testing.assert_allclose(s(xq, yq, nu=nu), w, rtol=1e-11, atol=1e-11)


def test_second_derivatives_by_finite_differences(rng):
    x, y = _grid(rng, 4, 4)
    s = TriSpline(x, y, rng.normal(size=(5, 5)))
    # a point well inside triangle II of cell (1, 2)
    xq = x[1] + 0.7 * (x[2] - x[1])
    yq = y[2] + 0.2 * (y[3] - y[2])
    e = 1e-5
    fxx = (s(xq + e, yq) - 2 * s(xq, yq) + s(xq - e, yq)) / e**2
    fyy = (s(xq, yq + e) - 2 * s(xq, yq) + s(xq, yq - e)) / e**2
    fxy = (s(xq + e, yq + e) - s(xq + e, yq - e) - s(xq - e, yq + e) + s(xq - e, yq - e)) / (4 * e * e)
    for nu, want in (((2, 0), fxx), ((0, 2), fyy), ((1, 1), fxy)):
        np.testing.assert_allclose(s(xq, yq, nu=nu), want, rtol=1e-4, atol=1e-4)


POLYS = [(a, b) for a in range(4) for b in range(4) if a + b <= 3]


def _monomial_boundary(a, b):
    def exact(X, Y):
        fx = a * X ** max(a - 1, 0) * Y**b
        fy = b * X**a * Y ** max(b - 1, 0)
        fxy = a * b * X ** max(a - 1, 0) * Y ** max(b - 1, 0)
        return fx, fy, fxy

    return exact


@pytest.mark.parametrize("a,b", POLYS)
def test_reproduces_every_cubic_with_exact_boundary_data(rng, a, b):
    x, y = _grid(rng, 7, 6, start=(-1.0, -0.5), span=(2.0, 1.5))
    z = x[:, None] ** a * y[None, :] ** b
    s = TriSpline(x, y, z, boundary=_monomial_boundary(a, b))
    xq, yq = rng.uniform(x[0], x[-1], 200), rng.uniform(y[0], y[-1], 200)
    np.testing.assert_allclose(s(xq, yq), xq**a * yq**b, rtol=0, atol=1e-12)
    np.testing.assert_allclose(s(xq, yq, nu=(1, 0)), a * xq ** max(a - 1, 0) * yq**b, atol=1e-11)


def test_does_not_reproduce_quartic_x2y2(rng):
    x, y = _grid(rng, 7, 6)
    s = TriSpline(
        x, y, x[:, None] ** 2 * y[None, :] ** 2, boundary=lambda X, Y: (2 * X * Y**2, 2 * X**2 * Y, 4 * X * Y)
    )
    xq, yq = rng.uniform(0, 1, 200), rng.uniform(0, 1, 200)
    assert np.abs(s(xq, yq) - xq**2 * yq**2).max() > 1e-6


def test_invariant_under_shifting_and_scaling_the_grid(rng):
    x, y = _grid(rng, 9, 8)
    z = franke(x[:, None], y[None, :])
    s = TriSpline(x, y, z)
    ax, bx, ay, by, c = 1e3, -7.0, 0.02, 4.0, 5.0
    t = TriSpline(ax * x + bx, ay * y + by, c * z)
    xq, yq = rng.uniform(0, 1, 300), rng.uniform(0, 1, 300)
    np.testing.assert_allclose(t(ax * xq + bx, ay * yq + by), c * s(xq, yq), rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(
        t(ax * xq + bx, ay * yq + by, nu=(1, 0)), c / ax * s(xq, yq, nu=(1, 0)), rtol=1e-8, atol=1e-8
    )


def test_pickle_round_trip(rng):
    x, y = _grid(rng, 4, 5)
    s = TriSpline(x, y, rng.normal(size=(5, 6)))
    t = pickle.loads(pickle.dumps(s))
    xq, yq = rng.uniform(0, 1, 20), rng.uniform(0, 1, 20)
    np.testing.assert_array_equal(s(xq, yq), t(xq, yq))


def test_franke_accuracy_and_third_order_with_auto_boundary():
    g = np.linspace(0, 1, 401)
    errors = []
    for cells in (32, 64):
        x = np.linspace(0, 1, cells + 1)
        s = TriSpline(x, x, franke(x[:, None], x[None, :]))
        errors.append(np.abs(s.grid(g, g) - franke(g[:, None], g[None, :])).max())
    assert errors[1] <= 6e-5
    assert 2.7 < np.log2(errors[0] / errors[1]) < 3.5


def test_exact_boundary_from_a_callable(franke_derivatives):
    x = np.linspace(0, 1, 65)
    s = TriSpline(x, x, franke(x[:, None], x[None, :]), boundary=franke_derivatives)
    g = np.linspace(0, 1, 401)
    assert np.abs(s.grid(g, g) - franke(g[:, None], g[None, :])).max() <= 6e-5


# ---------------------------------------------------------------- exact polynomial forms


def test_bezier_ordinates_evaluate_to_the_spline(rng):
    x, y = _grid(rng, 3, 4)
    s = TriSpline(x, y, rng.normal(size=(4, 5)))
    bb = s.bezier_ordinates()
    assert bb.shape == (3, 4, 2, 10)
    weights = [factorial(3) / (factorial(a) * factorial(b) * factorial(c)) for a, b, c in BB_INDICES]
    for _ in range(30):
        i, j = rng.integers(0, 3), rng.integers(0, 4)
        u, v = rng.uniform(size=2)
        tri = 0 if v >= u else 1
        s_, t_ = (u, v) if tri == 0 else (v, u)
        lam = (1 - t_, t_ - s_, s_)
        val = sum(
            w * o * lam[0] ** a * lam[1] ** b * lam[2] ** c
            for w, o, (a, b, c) in zip(weights, bb[i, j, tri], BB_INDICES)
        )
        want = s(x[i] + u * (x[i + 1] - x[i]), y[j] + v * (y[j + 1] - y[j]))
        np.testing.assert_allclose(val, want, rtol=1e-12, atol=1e-12)
    # corner ordinates are the node values
    np.testing.assert_allclose(bb[:, :, 0, 0], s.z[:-1, :-1])
    np.testing.assert_allclose(bb[:, :, 0, -1], s.z[1:, 1:])


def test_bicubic_control_points_evaluate_to_the_spline(rng):
    from math import comb

    x, y = _grid(rng, 3, 3)
    s = TriSpline(x, y, rng.normal(size=(4, 4)))
    cp = s.bicubic_control_points()
    bern = lambda p, t: comb(3, p) * t**p * (1 - t) ** (3 - p)
    for _ in range(30):
        i, j = rng.integers(0, 3, size=2)
        u, v = rng.uniform(size=2)
        tri = 0 if v >= u else 1
        val = sum(cp[i, j, tri, p, q] * bern(p, u) * bern(q, v) for p in range(4) for q in range(4))
        want = s(x[i] + u * (x[i + 1] - x[i]), y[j] + v * (y[j + 1] - y[j]))
        np.testing.assert_allclose(val, want, rtol=1e-12, atol=1e-12)


def test_integral_is_exact(rng):
    x, y = _grid(rng, 5, 4)
    z = 1 + x[:, None] ** 2 * y[None, :] - y[None, :] ** 3
    s = TriSpline(x, y, z, boundary=lambda X, Y: (2 * X * Y, X**2 - 3 * Y**2, 2 * X))
    want = 1 + 1 / 6 - 1 / 4  # ∫∫ over the unit square
    assert abs(s.integral() - want) <= 1e-13


# ---------------------------------------------------------------- evaluation semantics


def test_broadcasting_scalars_and_nan(rng):
    x, y = _grid(rng, 3, 3)
    s = TriSpline(x, y, rng.normal(size=(4, 4)))
    assert s(0.5, 0.5).shape == ()
    assert s(np.full((2, 3), 0.5), 0.25).shape == (2, 3)
    assert s(np.full((4, 1), 0.5), np.full((1, 5), 0.5)).shape == (4, 5)
    assert s.value_and_gradient([0.1, 0.2], 0.3).shape == (3, 2)
    assert s.grid([0.1, 0.2, 0.3], [0.5, 0.6]).shape == (3, 2)
    out = s([0.5, np.nan], [np.nan, 0.5])
    assert np.isnan(out).all()
    assert np.isnan(s.value_and_gradient(np.nan, 0.5)).all()


def test_extrapolate_uses_the_nearest_cell(rng):
    x = y = np.linspace(0, 1, 5)
    z = 1 + 2 * x[:, None] - y[None, :] + x[:, None] * y[None, :]
    s = TriSpline(x, y, z, boundary=lambda X, Y: (2 + Y, -1 + X, np.ones_like(X)))
    xq, yq = np.array([-0.5, 1.5, 0.3]), np.array([0.2, 0.7, -0.4])
    np.testing.assert_allclose(s(xq, yq, extrapolate=True), 1 + 2 * xq - yq + xq * yq, atol=1e-12)


@pytest.mark.parametrize("xq,yq,name", [(1.5, 0.5, "xq"), (0.5, -0.1, "yq"), ([0.2, 2.0], 0.1, "xq")])
def test_points_outside_raise(rng, xq, yq, name):
    s = TriSpline([0, 0.5, 1], [0, 1], np.zeros((3, 2)))
    with pytest.raises(ValueError, match=rf"`{name}` has a point outside the grid"):
        s(xq, yq)


def test_mismatched_query_shapes_raise():
    s = TriSpline([0, 0.5, 1], [0, 1], np.zeros((3, 2)))
    with pytest.raises(ValueError, match="must broadcast together"):
        s(np.zeros(3), np.zeros(4))
    with pytest.raises(ValueError, match="must be 1-D for grid"):
        s.grid(np.zeros((2, 2)), np.zeros(3))
    with pytest.raises(TypeError, match="`xq` must be numeric"):
        s("a", 0.5)


@pytest.mark.parametrize("nu", [(3, 0), (1, 2), (0,), "x", (0.5, 0), (-1, 0)])
def test_unsupported_nu_raises(nu):
    s = TriSpline([0, 1], [0, 1], np.zeros((2, 2)))
    with pytest.raises(ValueError, match="unsupported `nu`"):
        s(0.5, 0.5, nu=nu)


def test_grid_evaluation_matches_pointwise(rng):
    x, y = _grid(rng, 7, 5)
    s = TriSpline(x, y, rng.normal(size=(8, 6)))
    xq, yq = np.sort(rng.uniform(0, 1, 13)), rng.uniform(0, 1, 9)
    xq[3] = np.nan
    for nu in [(0, 0), (1, 0), (0, 1), (2, 0), (1, 1), (0, 2)]:
        np.testing.assert_array_equal(s.grid(xq, yq, nu=nu), s(xq[:, None], yq[None, :], nu=nu))
    with pytest.raises(ValueError, match=r"`yq` has a point outside the grid: yq\[0\] = 2.0"):
        s.grid(xq, [2.0])


@pytest.mark.parametrize("n", [3, 11, 17, 101, 199])
def test_uniform_fast_path_locates_like_the_binary_search(n):
    """On node lines the triangle of the cell to the right is used, whatever the spacing."""
    from trispline_core.evaluator import kernels as _kernels

    x = np.linspace(0.1, 0.3, n)
    xq = np.concatenate([x, np.nextafter(x, -np.inf), np.nextafter(x, np.inf), [-1e300, 1e300, -5.0, 5.0]])
    fast = [_kernels._locate.py_func(x, q, True) for q in xq]
    search = [_kernels._locate.py_func(x, q, False) for q in xq]
    assert fast == search


def test_second_derivatives_on_node_lines_do_not_depend_on_uniformity():
    x = np.linspace(0.1, 0.3, 11)
    y = np.linspace(0, 1, 5)
    z = np.random.default_rng(3).normal(size=(11, 5))
    s = TriSpline(x, y, z)
    t = TriSpline(x + np.r_[0, 1e-9, np.zeros(9)], y, z)  # no longer uniform: binary search
    xq = x[1:-1]
    np.testing.assert_allclose(s(xq, 0.55, nu=(2, 0)), t(xq + np.r_[1e-9, np.zeros(8)], 0.55, nu=(2, 0)), rtol=1e-5)


def test_far_extrapolation_uses_the_last_cell():
    x = np.linspace(0, 1, 5)
    s = TriSpline(x, x, np.outer(x, 1 - x), boundary=lambda X, Y: (1 - Y, X, -np.ones_like(X)))
    np.testing.assert_allclose(s([2.0, 10.0, -3.0], 0.5, extrapolate=True), [1.0, 5.0, -1.5], rtol=1e-9)
    # more than 2**63 cells away the cell index must not overflow (the cubic is still finite there)
    assert np.isfinite(s([1e19, -1e19], 0.5, extrapolate=True)).all()
