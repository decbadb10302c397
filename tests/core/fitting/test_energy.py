"""The energy and the smoothing objective, pinned to independently computed values.

* ``energy_rows``: ``E = ‖G p‖²`` equals E integrated symbolically (sympy) from the
  patches' monomials, on one cell and on a 2×2 grid (third derivatives over every
  triangle, Hessian jumps along every interior edge).
* The smoothing fit minimises ``J(S) = Σ (S_ij − z_ij)² + λ E(S)`` with E in grid
  units (mean cell the unit square), on the direct solver (uneven grid, over the
  whole C¹ space) and on the local solver (even grid, over its node elements).
  A fit that minimised another objective (say, λ without the area factor of the
  KKT solve) fails this.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

from trispline_core import TriSpline, smooth
from trispline_core.fitting.energy import Layout, c1_rows, energy_rows, twist_map
from trispline_core.fitting.local_basis import LocalBasis
from trispline_core.scheme.patches import MONOMIAL_POWERS

sp = pytest.importorskip("sympy")


def _parameter_vector(z, sx, sy, sxy):
    """``p = (z, S10, S01, S11)`` in the layout of :mod:`trispline_core.fitting.energy` (cell twists)."""
    m, n = z.shape[0] - 1, z.shape[1] - 1
    return np.concatenate([z.ravel(), sx.ravel(), sy.ravel(), np.asarray(sxy)[:m, :n].ravel()])


def _symbolic_energy(s: TriSpline):
    """E of ``s`` by sympy: ∫∫ |D³S|² over every triangle + β ∫ [S_nn]² dτ along every interior edge,
    from exact rationals of the monomial coefficients and nodes."""
    X, Y, tau = sp.symbols("X Y tau")
    beta = 1  # the documented weight of the jump part
    R = lambda v: sp.Rational(float(v))
    coef = s.monomial_coefficients()
    xs, ys = [R(v) for v in s.x], [R(v) for v in s.y]
    m, n = s.cells
    patch = {}
    for i in range(m):
        for j in range(n):
            h, k = xs[i + 1] - xs[i], ys[j + 1] - ys[j]
            u, v = (X - xs[i]) / h, (Y - ys[j]) / k
            for tri, (a_, b_) in ((0, (u, v)), (1, (v, u))):
                patch[i, j, tri] = sp.expand(
                    sum(R(c) * a_**a * b_**b for c, (a, b) in zip(coef[i, j, tri], MONOMIAL_POWERS))
                )
    total = sp.Integer(0)
    for (i, j, tri), P in patch.items():
        h, k = xs[i + 1] - xs[i], ys[j + 1] - ys[j]
        d3 = (
            sp.diff(P, X, 3) ** 2
            + 3 * sp.diff(P, X, 2, Y, 1) ** 2
            + 3 * sp.diff(P, X, 1, Y, 2) ** 2
            + sp.diff(P, Y, 3) ** 2
        )
        # triangle I: above the diagonal, y_j + k (X − x_i)/h <= Y <= y_{j+1}; II: below it
        line = ys[j] + k * (X - xs[i]) / h
        lo, hi = (line, ys[j + 1]) if tri == 0 else (ys[j], line)
        total += sp.integrate(sp.integrate(d3, (Y, lo, hi)), (X, xs[i], xs[i + 1]))

    def along(expr, x0, y0, x1, y1):
        """(1/ℓ) ∫_e expr² ds = ∫_0^1 expr(point(τ))² dτ."""
        return sp.integrate(expr.subs({X: x0 + tau * (x1 - x0), Y: y0 + tau * (y1 - y0)}) ** 2, (tau, 0, 1))

    for i in range(m):
        for j in range(n):
            h, k = xs[i + 1] - xs[i], ys[j + 1] - ys[j]
            # diagonal: S_nn with n ⟂ (h, k)
            nx, ny = k / sp.sqrt(h * h + k * k), -h / sp.sqrt(h * h + k * k)
            jump = {}
            for tri in (0, 1):
                P = patch[i, j, tri]
                jump[tri] = nx * nx * sp.diff(P, X, 2) + 2 * nx * ny * sp.diff(P, X, Y) + ny * ny * sp.diff(P, Y, 2)
            total += beta * along(jump[0] - jump[1], xs[i], ys[j], xs[i + 1], ys[j + 1])
            if i > 0:  # vertical edge x = x_i: triangle I of (i, j) against II of (i-1, j)
                total += beta * along(
                    sp.diff(patch[i, j, 0] - patch[i - 1, j, 1], X, 2), xs[i], ys[j], xs[i], ys[j + 1]
                )
            if j > 0:  # horizontal edge y = y_j: triangle II of (i, j) against I of (i, j-1)
                total += beta * along(
                    sp.diff(patch[i, j, 1] - patch[i, j - 1, 0], Y, 2), xs[i], ys[j], xs[i + 1], ys[j]
                )
    return sp.nsimplify(total)


@pytest.mark.parametrize(
    "x, y", [([0.0, 1.0], [0.0, 1.0]), ([0.0, 1.5], [0.25, 0.75]), ([0.0, 1.0, 1.5], [0.0, 0.5, 1.25])]
)
def test_energy_rows_against_sympy(x, y):
    x, y = np.array(x), np.array(y)
    shape = (len(x), len(y))
    rng = np.random.default_rng(len(x) * 10 + len(y))
    # random (z, S10, S01) with the twists of condition (7), so that S is C¹ across the diagonals;
    # on the 2×2 grid projected onto the conditions of the straight edges too (E's jump terms are
    # exact on C¹ vectors only).  sympy then integrates the very same floats, as exact rationals.
    lay = Layout(x, y)
    q = rng.integers(-8, 9, size=3 * lay.N) / 4.0
    if len(x) > 2:
        Z = scipy.linalg.null_space((c1_rows(lay) @ twist_map(lay)).toarray())
        q = Z @ (Z.T @ q)
    p = twist_map(lay) @ q
    N = lay.N
    z, sx, sy = (p[a * N : (a + 1) * N].reshape(shape) for a in range(3))
    sxy = np.zeros(shape)
    sxy[:-1, :-1] = p[3 * N :].reshape(len(x) - 1, len(y) - 1)
    s = TriSpline(x, y, z, sx, sy, sxy)
    G = energy_rows(lay)
    numeric = float(np.sum((G @ p) ** 2))
    symbolic = float(_symbolic_energy(s))
    assert symbolic > 1e-3
    assert numeric == pytest.approx(symbolic, rel=1e-10)


# --------------------------------------------------------------------------- the smoothing objective


def _noisy(x, y, seed):
    rng = np.random.default_rng(seed)
    X, Y = np.meshgrid(x, y, indexing="ij")
    return np.sin(2 * X) * np.cos(3 * Y) + 0.3 * rng.normal(size=X.shape)


def _grid_units(s: TriSpline):
    """Layout on the grid-unit axes and ``p`` in grid units (mean step 1 on each axis)."""
    m, n = s.cells
    hb, kb = (s.x[-1] - s.x[0]) / m, (s.y[-1] - s.y[0]) / n
    lay = Layout((s.x - s.x[0]) / hb, (s.y - s.y[0]) / kb)
    return lay, _parameter_vector(s.z, s.sx * hb, s.sy * kb, s.sxy * hb * kb)


def _gradients(lay, p, data, lam):
    """Gradients in p of the data term Σ (S − z)² and of λ E."""
    G = energy_rows(lay)
    g_data = np.zeros(lay.size)
    g_data[: lay.N] = 2 * (p[: lay.N] - data.ravel())
    return g_data, 2 * lam * (G.T @ (G @ p))


def _objective(lay, p, data, lam):
    G = energy_rows(lay)
    return float(np.sum((p[: lay.N] - data.ravel()) ** 2) + lam * np.sum((G @ p) ** 2))


def test_direct_smoothing_minimises_the_grid_unit_objective():
    rng = np.random.default_rng(4)
    x = np.concatenate([[0.0], np.cumsum(rng.uniform(0.5, 1.5, 6))]) * 0.3
    y = np.concatenate([[0.0], np.cumsum(rng.uniform(0.5, 1.5, 5))]) * 2.0
    data = _noisy(x, y / 4, 1)
    lam = 0.7
    s, report = smooth(x, y, data, smoothing=lam, solver="direct")
    assert report.smoothing == pytest.approx(lam) and report.solver == "direct"
    lay, p = _grid_units(s)
    # the C¹ space: p = T q with the straight-edge conditions; Z spans it
    T = twist_map(lay)
    Z = T @ scipy.linalg.null_space((c1_rows(lay) @ T).toarray())
    assert np.abs(c1_rows(lay) @ p).max() < 1e-9 * np.abs(p).max()
    g_data, g_energy = _gradients(lay, p, data, lam)
    scale = np.linalg.norm(Z.T @ g_data) + np.linalg.norm(Z.T @ g_energy)
    assert np.linalg.norm(Z.T @ g_data) > 1e-2  # smoothing is at work
    assert np.linalg.norm(Z.T @ (g_data + g_energy)) < 1e-8 * scale
    # a λ off by a factor (e.g. a missing area) would not be stationary
    assert np.linalg.norm(Z.T @ (g_data + 2 * g_energy)) > 1e-2 * scale
    base = _objective(lay, p, data, lam)
    for _ in range(5):
        d = Z @ rng.normal(size=Z.shape[1])
        d *= 1e-3 / np.abs(d).max()
        assert _objective(lay, p + d, data, lam) > base
        assert _objective(lay, p - d, data, lam) > base


def test_local_smoothing_minimises_the_grid_unit_objective_over_its_space():
    m, n = 24, 20
    x = np.linspace(-1.0, 2.0, m + 1)
    y = np.linspace(0.0, 0.5, n + 1)
    data = _noisy(x, 6 * y, 2)
    lam = 0.5
    s, report = smooth(x, y, data, smoothing=lam, solver="local")
    assert report.smoothing == pytest.approx(lam)
    assert report.solver == "local"
    lay, p = _grid_units(s)
    g_data, g_energy = _gradients(lay, p, data, lam)
    basis = LocalBasis(m, n, sides=False, ridges=False)
    rng = np.random.default_rng(9)
    base = _objective(lay, p, data, lam)
    for trial in range(6):
        c = np.zeros(basis.size)
        if trial < 3:
            c[rng.integers(basis.size)] = 1.0  # one node element
        else:
            c[:] = rng.normal(size=basis.size)  # a mixture
        d = _parameter_vector(*basis.parameters(c))
        slope_data, slope_energy = g_data @ d, g_energy @ d
        assert abs(slope_data + slope_energy) < 1e-5 * (abs(slope_data) + abs(slope_energy)) + 1e-12
        d *= 1e-3 / np.abs(d).max()
        assert _objective(lay, p + d, data, lam) > base
        assert _objective(lay, p - d, data, lam) > base
    # the same check with λ off by a factor fails
    c = rng.normal(size=basis.size)
    d = _parameter_vector(*basis.parameters(c))
    assert abs(g_data @ d + 2 * (g_energy @ d)) > 1e-2 * (abs(g_data @ d) + abs(g_energy @ d))
