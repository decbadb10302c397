"""Smoothing on uniform grids: the local basis, scale-free λ, weights and voids."""

import numpy as np
import pytest

from trispline_core import AUTO_MAX_NODES, TriSpline, interpolate, smooth
from trispline_core.fitting.energy import Layout, c1_rows, twist_map
from trispline_core.fitting.local_basis import LocalBasis
from trispline_core.fitting.smoothing import gcv_lambda


def franke(x, y):
    return (
        0.75 * np.exp(-((9 * x - 2) ** 2 + (9 * y - 2) ** 2) / 4)
        + 0.75 * np.exp(-((9 * x + 1) ** 2) / 49 - (9 * y + 1) / 10)
        + 0.5 * np.exp(-((9 * x - 7) ** 2 + (9 * y - 3) ** 2) / 4)
        - 0.2 * np.exp(-((9 * x - 4) ** 2) - (9 * y - 7) ** 2)
    )


def noisy(nodes, seed=1, sigma=0.01):
    x = np.linspace(0, 1, nodes)
    f = franke(x[:, None], x[None, :])
    return x, f, f + sigma * np.random.default_rng(seed).standard_normal(f.shape)


def _parameter_vector(basis, c):
    m, n = basis.m, basis.n
    z, sx, sy, t = basis.parameters(c)
    return np.r_[z.ravel(), sx.ravel(), sy.ravel(), t[:m, :n].ravel()]


def test_local_basis_is_exactly_c1_and_spans_the_space():
    m, n = 6, 5
    lay = Layout(np.arange(m + 1.0), np.arange(n + 1.0))
    C, T7 = c1_rows(lay).toarray(), twist_map(lay).toarray()
    N = (m + 1) * (n + 1)
    full = LocalBasis(m, n, sides=True, ridges=True)
    cols = []
    for r in range(full.size):
        e = np.zeros(full.size)
        e[r] = 1.0
        p = _parameter_vector(full, e)
        assert np.abs(C @ p).max() < 1e-13  # (5), (6)
        assert np.abs((T7 @ p[: 3 * N])[3 * N :] - p[3 * N :]).max() < 1e-13  # (7)
        cols.append(p)
    assert np.linalg.matrix_rank(np.array(cols).T, tol=1e-9) == N + 3 * m + 3 * n + 2
    nodes_only = LocalBasis(m, n, sides=False, ridges=False)
    assert np.linalg.matrix_rank(np.array(cols[: nodes_only.size]).T, tol=1e-9) == (m + 2) * (n + 2)


def test_local_basis_adjoint_is_the_transpose():
    rng = np.random.default_rng(0)
    m, n = 7, 4
    for sides, ridges in ((False, False), (True, True)):
        basis = LocalBasis(m, n, sides, ridges)
        c = rng.standard_normal(basis.size)
        grads = [rng.standard_normal((m + 1, n + 1)) for _ in range(4)]
        grads[3][m, :] = 0.0
        grads[3][:, n] = 0.0
        lhs = sum(float(np.sum(a * b)) for a, b in zip(basis.parameters(c), grads))
        rhs = float(c @ basis.adjoint(*grads, np.empty(basis.size)))
        assert lhs == pytest.approx(rhs, rel=1e-12)


def test_smoothing_is_exactly_c1_on_the_diagonals_and_edges():
    x, _, z = noisy(33)
    s, report = smooth(x, x, z, smoothing=1.0)
    assert report.solver == "local"
    h = x[1] - x[0]
    # gradient continuity across the diagonal of every cell, at its midpoint
    mids = x[:-1] + h / 2
    X, Y = np.meshgrid(mids, mids, indexing="ij")
    eps = 1e-7 * h
    above = s.value_and_gradient(X - eps, Y + eps)
    below = s.value_and_gradient(X + eps, Y - eps)
    assert np.abs(above[1:] - below[1:]).max() < 1e-5 * np.abs(above[1:]).max()


def test_units_do_not_change_the_fit():
    x, _, z = noisy(41)
    for smoothing in (2.0, "auto"):
        a, ra = smooth(x, x, z, smoothing=smoothing)
        b, rb = smooth(1000 * x + 5, 3 * x - 2, 1e-3 * z, smoothing=smoothing)
        assert np.abs(1e3 * b.z - a.z).max() <= 1e-6 * np.ptp(z)
        assert np.abs(1e3 * b.sx * 1000 - a.sx).max() <= 1e-6 * np.abs(a.sx).max()
        assert rb.smoothing == pytest.approx(ra.smoothing, rel=1e-6)


def test_units_on_the_direct_path_too():
    rng = np.random.default_rng(3)
    x = np.sort(rng.uniform(0, 1, 14))
    y = np.sort(rng.uniform(0, 2, 12))
    z = np.sin(3 * x)[:, None] * np.cos(y)[None, :] + 0.01 * rng.standard_normal((14, 12))
    a, report = smooth(x, y, z, smoothing=0.5)
    b, _ = smooth(10 * x, 0.1 * y, 7 * z, smoothing=0.5)
    assert report.solver == "direct"
    assert np.abs(b.z / 7 - a.z).max() <= 1e-6 * np.ptp(z)


def test_weights_of_one_are_no_weights_and_only_ratios_matter():
    x, _, z = noisy(33)
    a, _ = smooth(x, x, z, smoothing=3.0)
    b, _ = smooth(x, x, z, smoothing=3.0, weights=np.ones(z.shape))
    c, _ = smooth(x, x, z, smoothing=3.0, weights=np.full(z.shape, 7.5))
    assert np.array_equal(a.z, b.z)
    assert np.abs(a.z - c.z).max() <= 1e-12 * np.ptp(z)


def test_weights_pull_the_surface_to_the_data():
    x, _, z = noisy(33)
    w = np.ones(z.shape)
    w[16, 16] = 100.0
    a, _ = smooth(x, x, z, smoothing=3.0)
    b, _ = smooth(x, x, z, smoothing=3.0, weights=w)
    assert abs(b.z[16, 16] - z[16, 16]) < 0.5 * abs(a.z[16, 16] - z[16, 16])


def test_nan_voids_are_weight_zero_and_are_filled_smoothly():
    x, f, z = noisy(49)
    voids = np.zeros(z.shape, bool)
    voids[20:28, 10:18] = True
    zn = np.where(voids, np.nan, z)
    w = np.where(voids, 0.0, 1.0)
    a, report = smooth(x, x, zn, smoothing=2.0)
    b, _ = smooth(x, x, np.where(voids, 1e6, z), smoothing=2.0, weights=w)
    assert np.all(np.isfinite(a.z))
    assert np.abs(a.z - b.z).max() <= 1e-9 * np.ptp(z)
    assert np.sqrt(np.mean((a.z - f)[voids] ** 2)) < 0.02  # the void follows Franke
    assert np.all(np.isnan(report.residuals[voids]))


def test_auto_runs_beyond_the_direct_limit():
    nodes = int(np.sqrt(AUTO_MAX_NODES)) + 20
    x, f, z = noisy(nodes)
    s, report = smooth(x, x, z, smoothing="auto")
    assert report.solver == "local" and report.smoothing_by == "gcv" and np.isfinite(report.gcv)
    assert np.sqrt(np.mean((s.z - f) ** 2)) < 0.5 * np.sqrt(np.mean((z - f) ** 2))


def test_gcv_optimum_is_inside_its_range():
    x, _, z = noisy(65)
    _, _, at_edge = gcv_lambda(z - z.mean())
    assert not at_edge
    # data without noise: the optimum is tiny, but the range follows it
    lam, _, at_edge = gcv_lambda(franke(x[:, None], x[None, :]) - 0.4)
    assert not at_edge and lam < 1.0


def test_tiny_smoothing_goes_to_the_direct_solve_or_is_refused_with_advice():
    x, _, z = noisy(17)
    assert smooth(x, x, z, smoothing=1e-9)[1].solver == "direct"
    with pytest.raises(ValueError, match=r"below 1e-06.*smoothing=None"):
        smooth(x, x, z, smoothing=1e-9, solver="local")
    _, report = smooth(x, x, np.outer(x, x) ** 3, smoothing="auto")  # smooth data
    assert report.smoothing >= 1e-6


def test_local_and_direct_solvers_agree_on_the_same_problem():
    x, f, z = noisy(25)
    a, ra = smooth(x, x, z, smoothing=1.0)
    b, rb = smooth(x, x, z, smoothing=1.0, solver="direct")
    assert ra.solver == "local" and rb.solver == "direct"
    # the local solver works on the node elements (a subspace of codimension 2m + 2n + 1)
    # (its side elements and ridges are left out): the two fits differ by a fraction of the noise
    # and are equally accurate
    assert np.abs(a.z - b.z).max() <= 5e-3 * np.ptp(z)
    rms = [np.sqrt(np.mean((s.z - f) ** 2)) for s in (a, b)]
    assert rms[0] <= 1.1 * rms[1]


def test_quadratics_are_reproduced_by_every_smoothing():
    x = np.linspace(-1, 2, 21)
    y = np.linspace(0, 1, 17)
    q = 1 + x[:, None] - 2 * y[None, :] + 0.5 * x[:, None] * y[None, :] + x[:, None] ** 2
    for smoothing in (1e-3, 1e3, "auto"):
        s, _ = smooth(x, y, q, smoothing=smoothing)
        assert np.abs(s.z - q).max() < 1e-12 * np.ptp(q)


@pytest.mark.parametrize(
    "fit, kwargs, match",
    [
        (smooth, dict(weights=np.ones((3, 3))), r"`weights` must have the shape of the node grid"),
        (smooth, dict(smoothing=1.0, weights=-np.ones((9, 9))), r"`weights` must be finite and >= 0"),
        (smooth, dict(smoothing=0.0, weights=np.zeros((9, 9)) + np.eye(9)), r"zero `weights` need smoothing"),
        (smooth, dict(smoothing=1.0, solver="local", slopes={"sx_left": np.zeros(9)}), r"solver='local' needs"),
        (interpolate, dict(method="global", solver="local"), r"solver='local' smooths"),
    ],
    ids=["weights-shape", "weights-negative", "weights-zero-interpolating", "local-slopes", "local-interpolating"],
)
def test_bad_smoothing_options(fit, kwargs, match):
    x = np.linspace(0, 1, 9)
    with pytest.raises(ValueError, match=match):
        fit(x, x, np.outer(x, x), **kwargs)


def test_nan_messages_name_the_way_out():
    x = np.linspace(0, 1, 9)
    z = np.outer(x, x)
    z[3, 4] = np.nan
    for method in ("recursion", "global", "auto"):
        with pytest.raises(
            ValueError,
            match=r"z\[3, 4\] = nan \(NaN marks a void: interpolation needs every node; "
            r"smooth\(x, y, z\) \(smoothing='auto'\) fills voids\)",
        ):
            interpolate(x, x, z, method=method)
    with pytest.raises(ValueError, match=r"z\[3, 4\] = nan .*smooth\(x, y, z\)"):
        TriSpline(x, x, z)
    with pytest.raises(ValueError, match=r"NaN voids in z need smoothing.*smoothing='auto'"):
        smooth(x, x, z, smoothing=0.0)


@pytest.mark.parametrize("m, n", [(11, 11), (12, 17), (40, 37)])
def test_the_stencil_table_operator_is_the_exact_operator(m, n):
    from trispline_core.fitting.smoothing_operator import Operator, StencilOperator, energy_matrix, value_map

    rng = np.random.default_rng(m * n)
    w = rng.uniform(0, 2, (m + 1, n + 1))
    exact, fast = Operator(m, n, w, 0.7), StencilOperator(m, n, w, 0.7)
    c = rng.standard_normal((m + 2) * (n + 2))
    ref = exact(c)
    assert np.abs(fast(c) - ref).max() <= 1e-13 * np.abs(ref).max()
    import scipy.sparse as sp

    Z = value_map(m, n)
    K = Z.T @ sp.diags(w.ravel()) @ Z + 0.7 * energy_matrix(m, n)
    assert np.abs(K @ c - ref).max() <= 1e-13 * np.abs(ref).max()
    assert np.abs(fast.rhs(w) - exact.rhs(w)).max() <= 1e-13


def test_auto_on_a_grid_that_is_mostly_voids_converges():
    x = np.linspace(0, 1, 41)
    f = np.sin(5 * x)[:, None] * np.cos(4 * x)[None, :]
    z = np.full(f.shape, np.nan)
    z[::5, ::5] = f[::5, ::5] + 0.01 * np.random.default_rng(1).standard_normal((9, 9))
    s, report = smooth(x, x, z, smoothing="auto")
    assert report.solver in ("direct", "iterative") and report.voids == 41 * 41 - 81
    assert report.residual_norm <= max(report.tol, 1e-12)
    assert np.sqrt(np.mean((s.z - f) ** 2)) < 0.05


def test_quadratic_data_with_voids_are_reproduced():
    x = np.linspace(0, 2, 31)
    q = 1 + x[:, None] - x[None, :] ** 2
    z = q.copy()
    z[::3, ::2] = np.nan
    s, _ = smooth(x, x, z, smoothing="auto")
    assert np.abs(s.z - q).max() < 1e-12


def test_weights_and_voids_on_uneven_grids_use_the_direct_solve():
    rng = np.random.default_rng(5)
    x = np.cumsum(rng.uniform(0.5, 1.5, 15))
    y = np.cumsum(rng.uniform(0.5, 1.5, 13))
    f = np.sin(x / 4)[:, None] * np.cos(y / 5)[None, :]
    z = f + 0.01 * rng.standard_normal(f.shape)
    a, ra = smooth(x, y, z, smoothing=0.5)
    b, rb = smooth(x, y, z, smoothing=0.5, weights=np.full(z.shape, 4.0))
    assert ra.solver == rb.solver == "direct"
    assert np.abs(a.z - b.z).max() <= 1e-10 * np.ptp(z)
    voids = np.zeros(z.shape, bool)
    voids[5:8, 4:7] = True
    c, rc = smooth(x, y, np.where(voids, np.nan, z), smoothing="auto")
    d, _ = smooth(x, y, np.where(voids, 1e3, z), smoothing=rc.smoothing, weights=np.where(voids, 0.0, 1.0))
    assert np.all(np.isfinite(c.z)) and np.abs(c.z - d.z).max() <= 1e-9 * np.ptp(z)
    assert np.abs(c.z - f)[voids].max() < 0.1
    e, _ = smooth(3 * x, 0.5 * y, 2 * np.where(voids, np.nan, z), smoothing="auto")
    assert np.abs(e.z / 2 - c.z).max() <= 1e-6 * np.ptp(z)


def test_auto_on_pure_noise_is_the_least_squares_quadratic():
    x, y = np.arange(7.0), np.arange(6.0)
    z = np.random.default_rng(0).standard_normal((7, 6))
    s, report = smooth(x, y, z, smoothing="auto")
    assert report.smoothing == np.inf
    X, Y = np.meshgrid(x, y, indexing="ij")
    B = np.stack([np.ones_like(X), X, Y, X * X, X * Y, Y * Y], axis=-1).reshape(-1, 6)
    q = (B @ np.linalg.lstsq(B, z.ravel(), rcond=None)[0]).reshape(z.shape)
    assert np.abs(s.z - q).max() < 1e-12


def test_a_grid_uneven_by_1e_minus_4_is_not_treated_as_uniform():
    """The local solver assumes equal steps (grid units u = i); a grid whose steps differ by a relative
    1e-4 must go to the direct solve, which reproduces quadratics of x, y exactly: on the local path the
    nodes would sit 1e-4 of a step off and the quadratic would be missed by about that much."""
    x = np.linspace(0.0, 1.0, 11)
    x[5] += 1e-4 * (x[1] - x[0])  # one step longer, the next shorter, by 1e-4
    y = np.linspace(0.0, 2.0, 9)
    X, Y = np.meshgrid(x, y, indexing="ij")
    z = 1.0 + 2 * X - Y + 3 * X * X + X * Y - 2 * Y * Y
    for lam in (1.0, "auto"):
        s, report = smooth(x, y, z, smoothing=lam)
        assert report.solver == "direct"
        np.testing.assert_allclose(s.grid(x, y), z, rtol=0, atol=1e-11)
        np.testing.assert_allclose(s.sx, 2 + 6 * X + Y, rtol=0, atol=1e-9)


@pytest.mark.parametrize("m, n", [(5, 3), (30, 21)])
def test_the_separable_null_space_products_are_the_dense_ones(m, n):
    """fitting.smoothing.Quadratics: Vᵀ v from six moments and V a as a quadratic on the grid, against
    the dense orthonormal basis of null_basis (the deflated solve projects with them every iteration)."""
    from trispline_core.fitting.smoothing import Quadratics, null_basis

    q = Quadratics(m, n)
    V = null_basis(m, n)
    v = np.random.default_rng(m).standard_normal((m + 2) * (n + 2))
    a = np.random.default_rng(n).standard_normal(6)
    assert np.allclose(q.V, V, rtol=0, atol=1e-15)
    assert np.allclose(q.coefficients(v), V.T @ v, rtol=0, atol=1e-12)
    assert np.allclose(q.expand(a), V @ a, rtol=0, atol=1e-13)
    assert np.allclose(q.project(v), v - V @ (V.T @ v), rtol=0, atol=1e-12)
