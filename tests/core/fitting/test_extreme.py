"""Extreme λ: from 1e-12 to 1e30 and ∞ the smoothing fit is finite, C¹ and right, and tends to its limit.

The limit λ → ∞ is the weighted least-squares quadratic of the data: the energy vanishes on
global quadratics and only on them (checked below on both spaces, the node elements of the
local solver and the whole C¹ space of the direct one), so the smoothing term forces the fit
into them and the data term picks the weighted least-squares one.  Grids are small, so that no
test can hang whatever the solver does.
"""

import numpy as np
import pytest
import scipy.linalg as sl

from trispline_core import smooth
from trispline_core.fitting.energy import Layout, c1_rows, energy_rows, twist_map
from trispline_core.fitting.smoothing import null_basis
from trispline_core.fitting.smoothing_operator import Operator, value_map


def _data(nx, ny, uneven, seed=0):
    rng = np.random.default_rng(seed)
    x, y = np.linspace(0.0, 1.0, nx), np.linspace(0.0, 2.0, ny)
    if uneven:
        x = x + 0.2 * (x[1] - x[0]) * np.sin(np.arange(nx)) * (np.arange(nx) % (nx - 1) != 0)
        y = y + 0.2 * (y[1] - y[0]) * np.cos(np.arange(ny)) * (np.arange(ny) % (ny - 1) != 0)
    z = np.sin(3 * x)[:, None] * np.cos(2 * y)[None, :] + 0.01 * rng.standard_normal((nx, ny))
    w = 0.3 + rng.random(z.shape)
    return x, y, z, w / w.mean()


def _limit(x, y, z, w):
    """The weighted least-squares quadratic: node values and slopes, independently of the fit's code."""
    X, Y = np.meshgrid(x, y, indexing="ij")
    B = np.stack([np.ones_like(X), X, Y, X * X, X * Y, Y * Y], axis=-1).reshape(-1, 6)
    sw = np.sqrt(w.ravel())
    a = np.linalg.lstsq(B * sw[:, None], z.ravel() * sw, rcond=None)[0]
    value = (B @ a).reshape(X.shape)
    sx = a[1] + 2 * a[3] * X + a[4] * Y
    sy = a[2] + a[4] * X + 2 * a[5] * Y
    return value, sx, sy, a


def _quadratic_values(m, n, vals):
    u, v = np.meshgrid(np.arange(m + 1.0), np.arange(n + 1.0), indexing="ij")
    Q = np.stack([np.ones_like(u), u, v, u * u, u * v, v * v], axis=-1).reshape(-1, 6)
    return vals - Q @ np.linalg.lstsq(Q, vals, rcond=None)[0]


def test_the_energy_vanishes_exactly_on_the_quadratics_in_both_spaces():
    m, n = 6, 5
    # local solver's space (node elements): the kernel of Bᵀ H B is 6-dimensional, its values quadratics
    op = Operator(m, n, np.ones((m + 1, n + 1)), 1.0)
    size = (m + 2) * (n + 2)
    K = np.array([op(e, data=False) for e in np.eye(size)])
    ev, V = np.linalg.eigh(0.5 * (K + K.T))
    kernel = ev < 1e-12 * ev[-1]
    assert kernel.sum() == 6 and ev[6] > 1e-6 * ev[-1]
    assert np.abs(_quadratic_values(m, n, value_map(m, n) @ V[:, kernel])).max() < 1e-12
    # ... and null_basis spans exactly that kernel
    B = null_basis(m, n)
    assert np.abs(K @ B).max() < 1e-12 * ev[-1]
    assert np.linalg.matrix_rank(np.c_[B, V[:, kernel]], tol=1e-8) == 6
    # direct solver's space: the energy on the C¹ subspace of (z, S10, S01, twists) has the same kernel
    x, y = np.arange(m + 1.0), np.arange(n + 1.0)
    lay = Layout(x, y)
    T = twist_map(lay)
    C1 = sl.null_space((c1_rows(lay) @ T).toarray())
    G = (energy_rows(lay) @ T).toarray() @ C1
    ev2, V2 = np.linalg.eigh(G.T @ G)
    kernel2 = ev2 < 1e-12 * ev2[-1]
    assert kernel2.sum() == 6 and ev2[6] > 1e-7 * ev2[-1]
    z = (C1 @ V2[:, kernel2])[: (m + 1) * (n + 1)]
    assert np.abs(_quadratic_values(m, n, z)).max() < 1e-10


@pytest.mark.parametrize("uneven", [False, True], ids=["uniform-local", "uneven-direct"])
@pytest.mark.parametrize("shape", [(5, 5), (21, 17)], ids=["5x5", "21x17"])
def test_huge_and_infinite_smoothing_is_the_weighted_least_squares_quadratic(shape, uneven):
    x, y, z, w = _data(*shape, uneven)
    value, sx, sy, _ = _limit(x, y, z, w)
    scale = np.abs(z).max()
    for lam in (1e18, 1e24, 1e30, np.inf, float("inf")):
        s, report = smooth(x, y, z, smoothing=lam, weights=w)
        assert report.solver == ("direct" if uneven else "local")
        assert report.smoothing == lam  # the λ used is the λ asked for
        np.testing.assert_allclose(s.grid(x, y), value, rtol=0, atol=1e-11 * scale)
        np.testing.assert_allclose(s.sx, sx, rtol=0, atol=1e-10 * scale)
        np.testing.assert_allclose(s.sy, sy, rtol=0, atol=1e-10 * scale)
        assert np.all(np.isfinite(s.sxy))
    # inf is the limit itself, exactly: twists too (the quadratic's a4 = ∂²/∂x∂y)
    s, _ = smooth(x, y, z, smoothing=np.inf, weights=w)
    np.testing.assert_allclose(s.sxy, _limit(x, y, z, w)[3][4], rtol=0, atol=1e-10 * scale)


@pytest.mark.parametrize("uneven", [False, True], ids=["uniform-local", "uneven-direct"])
def test_the_fit_tends_to_the_limit_monotonically(uneven):
    x, y, z, w = _data(9, 8, uneven, seed=3)
    value, sx, sy, _ = _limit(x, y, z, w)
    lams = 10.0 ** np.arange(0, 31, 3)
    gaps = []
    for lam in lams:
        s, report = smooth(x, y, z, smoothing=lam, weights=w)
        assert report.smoothing == lam
        gaps.append(np.abs(s.grid(x, y) - value).max())
    gaps = np.array(gaps)
    assert np.all(np.diff(gaps) <= 1e-14), gaps  # never further from the limit as λ grows
    big = gaps > 1e-11  # above rounding, the gap falls like 1/λ
    ratios = gaps[1:][big[1:]] / gaps[:-1][big[1:]]
    assert ratios.size >= 2 and np.all(ratios < 0.05), gaps
    assert gaps[-1] < 1e-13 and gaps[0] > 1e-3


def test_weights_enter_the_limit():
    x, y, z, w = _data(7, 6, uneven=False, seed=5)
    plain, _ = smooth(x, y, z, smoothing=np.inf)
    weighted, _ = smooth(x, y, z, smoothing=np.inf, weights=w)
    np.testing.assert_allclose(plain.grid(x, y), _limit(x, y, z, np.ones_like(w))[0], atol=1e-12)
    np.testing.assert_allclose(weighted.grid(x, y), _limit(x, y, z, w)[0], atol=1e-12)
    assert np.abs(plain.grid(x, y) - weighted.grid(x, y)).max() > 1e-3
    # the same on the direct path, and the finite λ at 1e30 agrees
    xu, yu, zu, wu = _data(7, 6, uneven=True, seed=5)
    for lam in (1e30, np.inf):
        s, _ = smooth(xu, yu, zu, smoothing=lam, weights=wu)
        np.testing.assert_allclose(s.grid(xu, yu), _limit(xu, yu, zu, wu)[0], atol=1e-12)


def _c1_gap(s, x, y):
    """Largest jump of the gradient across the cells' diagonals and the horizontal edges (relative)."""
    xm, ym = 0.5 * (x[1:] + x[:-1]), 0.5 * (y[1:] + y[:-1])
    X, Y = np.meshgrid(xm, ym, indexing="ij")
    eps = 1e-7 * min(np.diff(x).min(), np.diff(y).min())
    a, b = s.value_and_gradient(X - eps, Y + eps), s.value_and_gradient(X + eps, Y - eps)
    Xe, Ye = np.meshgrid(xm, y[1:-1], indexing="ij")
    c, d = s.value_and_gradient(Xe, Ye - eps), s.value_and_gradient(Xe, Ye + eps)
    size = 1.0 + max(np.abs(a).max(), np.abs(c).max())
    return max(np.abs(a - b).max(), np.abs(c - d).max()) / size


@pytest.mark.parametrize("uneven", [False, True], ids=["uniform", "uneven"])
def test_every_lambda_from_1e_minus_12_is_finite_c1_and_between_data_and_limit(uneven):
    x, y, z, w = _data(9, 7, uneven, seed=7)
    value = _limit(x, y, z, w)[0]
    res_limit = float(np.sum(w * (z - value) ** 2))
    previous = -1.0
    for lam in (1e-12, 1e-9, 1e-6, 1e-3, 1.0, 1e3, 1e9, 1e15, 1e21, 1e30, np.inf):
        s, report = smooth(x, y, z, smoothing=lam, weights=w)
        fitted = s.grid(x, y)
        assert np.all(np.isfinite(fitted)) and np.all(np.isfinite(s.sxy))
        # the weighted residual grows with λ, from the interpolant's (0) to the limit's
        res = float(np.sum(w * (z - fitted) ** 2))
        assert previous - 1e-12 <= res <= res_limit * (1 + 1e-9)
        previous = res
        assert _c1_gap(s, x, y) < 1e-5, lam


def test_infinite_smoothing_of_vector_data_and_closed_grids():
    x, y, z, w = _data(7, 8, uneven=False, seed=2)
    vec = np.stack([z, -2 * z + 1], axis=-1)
    s, report = smooth(x, y, vec, smoothing=np.inf)
    np.testing.assert_allclose(s.grid(x, y)[..., 1], -2 * _limit(x, y, z, np.ones_like(z))[0] + 1, atol=1e-12)
    closed = z.copy()
    closed[:, -1] = closed[:, 0]
    lim, _ = smooth(x, y, closed, smoothing=np.inf, periodic=(False, True))
    # closed along y, the energy's null space is the quadratics of x alone; the repeated column counts once
    B = np.stack([np.ones_like(x), x, x * x], axis=1)
    a = np.linalg.lstsq(np.repeat(B, y.size - 1, axis=0), closed[:, :-1].ravel(), rcond=None)[0]
    np.testing.assert_allclose(lim.grid(x, y), np.repeat((B @ a)[:, None], y.size, axis=1), atol=1e-12)
    gaps = []
    for lam in (1e3, 1e9, 1e15, 1e30):
        big, _ = smooth(x, y, closed, smoothing=lam, periodic=(False, True))
        gaps.append(np.abs(big.grid(x, y) - lim.grid(x, y)).max())
    assert gaps[-1] < 1e-12 and np.all(np.diff(gaps) < 0), gaps


def test_infinite_smoothing_with_slopes_is_refused_with_advice():
    x, y, z, _ = _data(6, 6, uneven=True)
    with pytest.raises(ValueError, match="smoothing=inf is the least-squares quadratic"):
        smooth(x, y, z, smoothing=np.inf, slopes={"sx_left": np.zeros(6)})
