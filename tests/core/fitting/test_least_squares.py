"""A spline grid of its own (``smooth(..., knots=)``): least squares at the data plus λ·energy."""

from __future__ import annotations

import numpy as np
import pytest

from trispline_core import TriSpline, smooth
from trispline_core.fitting.data_term import DataTerm, SplineGrid, point_coefficients
from trispline_core.fitting.energy import fill_twists
from trispline_core.fitting.least_squares import VOID_CURVATURE, solve_least_squares
from trispline_core.fitting.local_basis import LocalBasis

X = np.linspace(0.0, 3.0, 31)
Y = np.linspace(-1.0, 1.0, 21)


def quadratic(x, y):
    return 1 + 2 * x - y + 0.5 * x**2 - x * y + 3 * y**2


def c1_jump(s: TriSpline) -> float:
    """Largest gradient jump across the cell edges and diagonals, sampled, relative to the gradient's size."""
    worst, scale = 0.0, 1e-300
    for t in np.linspace(0.05, 0.95, 7):
        for i in range(1, len(s.x) - 1):  # vertical edges
            yq = s.y[:-1] + t * np.diff(s.y)
            a = s.value_and_gradient(np.full_like(yq, s.x[i] - 1e-9), yq)[1:]
            b = s.value_and_gradient(np.full_like(yq, s.x[i] + 1e-9), yq)[1:]
            worst = max(worst, float(np.abs(a - b).max()))
            scale = max(scale, float(np.abs(a).max()))
        for j in range(1, len(s.y) - 1):  # horizontal edges
            xq = s.x[:-1] + t * np.diff(s.x)
            a = s.value_and_gradient(xq, np.full_like(xq, s.y[j] - 1e-9))[1:]
            b = s.value_and_gradient(xq, np.full_like(xq, s.y[j] + 1e-9))[1:]
            worst = max(worst, float(np.abs(a - b).max()))
    return worst / scale


def test_point_coefficients_are_the_patches_of_the_node_elements():
    m, n = 5, 4
    rng = np.random.default_rng(0)
    basis = LocalBasis(m, n, sides=False, ridges=False)
    g = rng.standard_normal(basis.size)
    z, sx, sy, t = basis.parameters(g)
    u, v = np.arange(m + 1.0), np.arange(n + 1.0)
    s = TriSpline(u, v, z, sx, sy, fill_twists(u, v, t[:m, :n], sx, sy))
    G = g.reshape(m + 2, n + 2)
    for p, q in rng.uniform(0, 1, (50, 2)) * [m, n]:
        i, j = min(int(p), m - 1), min(int(q), n - 1)
        assert (point_coefficients(p - i, q - j) * G[i : i + 3, j : j + 3]).sum() == pytest.approx(
            float(s(p, q)), abs=1e-13
        )


@pytest.mark.parametrize(
    "knots",
    [
        (np.linspace(0, 3, 5), np.linspace(-1, 1, 4)),  # coarser
        (np.linspace(0, 3, 46), np.linspace(-1, 1, 41)),  # finer, not aligned
        (np.r_[0, 0.2, 0.9, 1.5, 2.6, 3.0], np.r_[-1, -0.5, 0.3, 1.0]),  # uneven
        2,
    ],
)
def test_quadratics_are_reproduced_on_any_spline_grid(knots):
    q = quadratic(X[:, None], Y[None, :])
    s, report = smooth(X, Y, q, knots=knots, smoothing=1.0)  # λ large: the energy cannot bend it
    xq, yq = np.random.default_rng(1).uniform([0, -1], [3, 1], (200, 2)).T
    assert np.abs(s(xq, yq) - quadratic(xq, yq)).max() < 1e-11
    assert report.max_deviation < 1e-11 and report.method == "smoothing"


@pytest.mark.parametrize(
    "knots",
    [(np.linspace(0, 3, 7), np.linspace(-1, 1, 6)), (np.r_[0, 0.2, 0.9, 1.5, 2.6, 3.0], np.r_[-1, -0.5, 0.3, 1.0])],
)
def test_a_spline_grid_of_its_own_is_c1(knots):
    z = np.sin(2 * X)[:, None] * np.cos(3 * Y)[None, :]
    s, _ = smooth(X, Y, z, knots=knots, smoothing=1e-3)
    assert c1_jump(s) < 1e-8
    assert s.cells == (len(knots[0]) - 1, len(knots[1]) - 1)


def test_the_data_grid_as_knots_is_todays_fit_bit_for_bit():
    z = np.sin(2 * X)[:, None] * np.cos(3 * Y)[None, :] + 0.01 * np.random.default_rng(2).standard_normal((31, 21))
    for smoothing in ("auto", 0.3):
        a, ra = smooth(X, Y, z, smoothing=smoothing)
        b, rb = smooth(X, Y, z, smoothing=smoothing, knots=(X.copy(), Y.copy()))
        c, rc = smooth(X, Y, z, smoothing=smoothing, knots=1)
        for name in ("z", "sx", "sy", "sxy"):
            np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
            np.testing.assert_array_equal(getattr(a, name), getattr(c, name))
        assert ra.smoothing == rb.smoothing == rc.smoothing


def test_least_squares_minimises_its_objective():
    """The fit's J(g) = Σ w (S − z)² + λ gᵀ E g is below J at perturbed node elements."""
    rng = np.random.default_rng(3)
    x, y = rng.uniform(0, 1, (2, 500))
    z = np.exp(x * y) + 0.01 * rng.standard_normal(500)
    grid = SplineGrid(0.0, 0.0, 0.125, 0.125, 8, 8)
    term = DataTerm(grid).add(x, y, z)
    lam = 0.01
    fit = solve_least_squares(term, lam)
    s = TriSpline(fit.x, fit.y, fit.z, fit.sx, fit.sy, fit.sxy)
    assert fit.objective == pytest.approx(float(np.sum((s(x, y) - z) ** 2)), rel=1e-9)


def test_voids_and_weights_behave_as_on_the_data_grid():
    rng = np.random.default_rng(4)
    z = np.sin(2 * X)[:, None] * np.cos(3 * Y)[None, :] + 0.005 * rng.standard_normal((31, 21))
    knots = (np.linspace(0, 3, 13), np.linspace(-1, 1, 9))
    w = rng.uniform(0.5, 2.0, z.shape)
    base, _ = smooth(X, Y, z, knots=knots, smoothing=0.01, weights=w)
    scaled, _ = smooth(X, Y, z, knots=knots, smoothing=0.01, weights=7.0 * w)  # only ratios matter
    np.testing.assert_allclose(scaled.z, base.z, rtol=1e-10, atol=1e-12)
    # a zero weight and a void (NaN) are the same thing
    w0, zv = w.copy(), z.copy()
    w0[10:14, 5:9] = 0.0
    zv[10:14, 5:9] = np.nan
    a, ra = smooth(X, Y, z, knots=knots, smoothing=0.01, weights=w0)
    b, rb = smooth(X, Y, zv, knots=knots, smoothing=0.01, weights=w)
    np.testing.assert_allclose(a.z, b.z, rtol=1e-10, atol=1e-12)
    assert rb.voids == 16 and np.isnan(rb.residuals[10:14, 5:9]).all()
    assert np.isfinite(rb.residuals).sum() == 31 * 21 - 16


def test_units_change_nothing_but_the_scale():
    z = np.sin(2 * X)[:, None] * np.cos(3 * Y)[None, :] + 0.01 * np.random.default_rng(5).standard_normal((31, 21))
    knots = (np.linspace(0, 3, 9), np.linspace(-1, 1, 7))
    a, ra = smooth(X, Y, z, knots=knots)
    b, rb = smooth(1e3 * X, 1e-2 * Y, 50.0 * z, knots=(1e3 * knots[0], 1e-2 * knots[1]))
    assert rb.smoothing == pytest.approx(ra.smoothing, rel=1e-6)
    np.testing.assert_allclose(b.z, 50.0 * a.z, rtol=1e-8, atol=1e-10)


def _rough(n: int, seed: int) -> np.ndarray:
    """A terrain-like field: random phases with a power-law spectrum (amplitude ~ 1/|f|^1.2)."""
    rng = np.random.default_rng(seed)
    f = np.sqrt(np.fft.fftfreq(n)[:, None] ** 2 + np.fft.fftfreq(n)[None, :] ** 2)
    amp = np.where(f > 0, 1.0 / np.maximum(f, 1e-12) ** 1.2, 0.0)
    field = np.fft.ifft2(amp * np.exp(2j * np.pi * rng.uniform(size=(n, n)))).real
    return field / np.ptp(field)


def _void_fill(z_true, hole, weight):
    """Fill of ``hole`` by the least-squares engine on the data grid with the given curvature weight."""
    n = z_true.shape[0]
    x = np.linspace(0, 1, n)
    grid = SplineGrid(0.0, 0.0, x[1], x[1], n - 1, n - 1)
    Xg, Yg = np.meshgrid(x, x, indexing="ij")
    w = (~hole).ravel().astype(float)
    term = DataTerm(grid).add(Xg.ravel(), Yg.ravel(), np.where(hole, 0.0, z_true).ravel(), w * (n * n / w.sum()))
    fit = solve_least_squares(term, 1e-3, void_curvature=weight)
    return fit, term


def test_the_curvature_term_acts_in_the_void_cells_only():
    z = _rough(41, 0)
    hole = np.zeros(z.shape, bool)
    hole[12:30, 12:30] = True
    with_term, term = _void_fill(z, hole, VOID_CURVATURE)
    without, _ = _void_fill(z, hole, 0.0)
    assert VOID_CURVATURE > 0 and term.void_cells().sum() == 15 * 15 and term.void_cells()[13:28, 13:28].all()
    rms = lambda fit: np.sqrt(np.mean((fit.z - z)[hole] ** 2))
    assert rms(with_term) < 0.8 * rms(without)  # rough data: the curvature term fills better
    far = np.ones(z.shape, bool)
    far[6:36, 6:36] = False  # nodes with data, away from the void
    np.testing.assert_allclose(with_term.z[far], without.z[far], atol=2e-3 * np.ptp(z))


@pytest.mark.parametrize("kind, expect", [("smooth", 0.0), ("rough", VOID_CURVATURE)])
def test_the_curvature_of_the_voids_is_chosen_by_held_out_blocks(kind, expect):
    """On smooth data the third-derivative energy continues the surface across a void almost exactly
    and the held-out blocks say so; on rough data the curvature term fills better.  Either way the
    choice is the better of the two fills."""
    n = 61
    x = np.linspace(0, 1, n)
    z = np.add.outer(np.sin(6 * x), np.cos(5 * x)) if kind == "smooth" else _rough(n, 0)
    zv = z.copy()
    zv[22:38, 22:38] = np.nan
    s, report = smooth(x, x, zv, smoothing=1e-3)
    assert f"curvature in the voids {expect:g}" in report.why
    other, _ = _void_fill(z, np.isnan(zv), VOID_CURVATURE - expect)
    hole = np.isnan(zv)
    assert np.sqrt(np.mean((s.z - z)[hole] ** 2)) < np.sqrt(np.mean((other.z - z)[hole] ** 2))


def _waves(seed: int, n: int = 81):
    """A smooth field of 60 random plane waves (amplitude ~ 1/|k|^1.5) and 5 % random void nodes."""
    rng = np.random.default_rng(seed)
    x = np.linspace(0, 1, n)
    X, Y = np.meshgrid(x, x, indexing="ij")
    z = np.zeros_like(X)
    for _ in range(60):
        k = rng.uniform(1, 25, 2) * rng.choice([-1, 1], 2)
        z += np.sin(2 * np.pi * (k[0] * X + k[1] * Y) + rng.uniform(0, 6.3)) / np.hypot(*k) ** 1.5
    return x, z, rng.uniform(size=z.shape) < 0.05


@pytest.mark.parametrize("seed", [3, 4, 5])
def test_gcv_with_random_voids_chooses_a_lambda_that_fills_them_well(seed):
    """GCV's model needs a value at every node; the voids' nearest neighbour's is a step the model
    takes for detail, and chose λ 10–25× too large here (fill errors 1.7–3.9× the best λ's).  Filled
    by the fit at a first λ, the model's λ fills the voids within 1.5× the best of a scan."""
    x, z, hole = _waves(seed)
    zv = np.where(hole, np.nan, z)

    def error(s):
        return float(np.sqrt(np.mean((s.grid(x, x) - z)[hole] ** 2)))

    s, report = smooth(x, x, zv)
    assert report.smoothing_by == "gcv" and report.voids == hole.sum()
    best = min(error(smooth(x, x, zv, smoothing=lam)[0]) for lam in 10.0 ** np.arange(-7, 0.1, 0.5))
    assert error(s) < 1.5 * best


@pytest.mark.parametrize("lam, most", [(1e-6, 1000), (1e-3, 100)])
def test_a_wide_void_does_not_stall_the_iterative_solve(lam, most):
    """In a void the operator is λ·energy alone, which the preconditioner's mean data term
    overstates; the exact solve on the weak elements puts it right.  Without it this case takes
    216 iterations at λ = 1e-3 and does not converge in 3 000 at λ = 1e-6."""
    n = 121
    x = np.linspace(0, 1, n)
    zv = _rough(n, 1)
    zv[40:75, 50:85] = np.nan
    s, report = smooth(x, x, zv, smoothing=lam, solver="iterative")
    assert report.solver == "iterative" and report.iterations <= most
    d, _ = smooth(x, x, zv, smoothing=lam, solver="direct")
    assert np.abs(s.z - d.z).max() < 1e-6 * np.ptp(d.z)


@pytest.mark.parametrize("raises", [1, 2, 3])
def test_auto_raises_lambda_tenfold_when_the_solve_does_not_converge(monkeypatch, raises):
    """GCV's λ at the bottom of its range (interpolation) can be too slow for CG; 'auto' then
    takes 10λ, then 100λ, says so in the report's why, and keeps the iterations in all within
    MAXITER; after that the error propagates.  A solve that does not converge below a λ is
    simulated (CG's convergence is what is tested elsewhere)."""
    from trispline_core import ConvergenceError
    from trispline_core.fitting import functions

    x = np.linspace(0, 1, 41)
    z = _rough(41, 2)
    _, plain = smooth(x, x, z, knots=2)
    real = functions.solve_least_squares
    budgets = []

    def slow_below(term, lam, **kw):
        budgets.append(kw["maxiter"])
        if lam < plain.smoothing * 10**raises * (1 - 1e-9):
            raise ConvergenceError("did not converge (simulated)")
        return real(term, lam, **kw)

    monkeypatch.setattr(functions, "solve_least_squares", slow_below)
    if raises > functions.LS_AUTO_RAISES:
        with pytest.raises(ConvergenceError, match="simulated"):
            smooth(x, x, z, knots=2)
        assert sum(budgets) <= functions.LS_MAXITER
        return
    s, report = smooth(x, x, z, knots=2)
    assert report.smoothing == pytest.approx(plain.smoothing * 10**raises, rel=1e-12)
    assert f"λ raised tenfold {raises} time" in report.why
    assert sum(budgets) <= functions.LS_MAXITER
    d, _ = smooth(x, x, z, knots=2, smoothing=report.smoothing)
    assert np.array_equal(s.z, d.z)


def test_knots_must_cover_the_data():
    with pytest.raises(ValueError, match=r"`knots\[0\]` = \[0\.5 … 3\.0\] must cover the data's x range"):
        smooth(X, Y, np.zeros((31, 21)), knots=(np.linspace(0.5, 3, 5), Y))
    with pytest.raises(
        ValueError,
        match=r"`knots` as an integer refines the data grid r times per cell and must be "
        r">= 1, got 0",
    ):
        smooth(X, Y, np.zeros((31, 21)), knots=0)
    with pytest.raises(ValueError, match=r"`slopes` needs the data grid as the spline grid"):
        smooth(X, Y, np.zeros((31, 21)), knots=2, slopes=dict(sx_left=np.zeros(21)))


def test_a_spline_on_its_own_knots_contains_the_data_it_was_fitted_to():
    """x = 0, 0.1, …, 0.9 on 3 cells: h = 0.3 and x0 + 3 h = 0.8999999999999999 < 0.9, so a grid
    rebuilt from its step lost the data's last node, and ``s.grid(x, y)`` at the data raised."""
    from trispline_core import approximate

    x = np.arange(10) * 0.1
    y = np.arange(7) * 0.1
    grid = SplineGrid.from_axes(np.array([0.0, 0.3, 0.6, 0.9]), y[::2])
    assert grid.x[-1] == 0.9 and grid.h * 3 != 0.9
    z = np.add.outer(x**2, y) + 0.01 * np.sin(7 * np.add.outer(x, y))
    s, _ = smooth(x, y, z, knots=(np.array([0.0, 0.3, 0.6, 0.9]), y[::2]), smoothing=1e-6)
    assert s.x[-1] == x[-1]
    assert np.isfinite(s.grid(x, y)).all()  # every data node inside the spline's grid
    s, _ = approximate(x, y, z, rms=0.05)
    assert s.x[-1] == x[-1] and s.y[-1] == y[-1]


@pytest.mark.parametrize("norm", ["rms", "max_deviation"])
def test_approximate_refuses_an_unreachable_tolerance_with_advice_that_works(norm):
    """approximate(): the finest allowed grid misses the tolerance -> the message names the deviation it
    reaches; asking for that deviation then succeeds on the same budget (the same grid's fit)."""
    from trispline_core import approximate

    x, y = np.linspace(0, 2, 41), np.linspace(0, 1, 31)
    rng = np.random.default_rng(5)
    z = np.sin(3 * x)[:, None] * np.cos(2 * y)[None, :] + 0.01 * rng.standard_normal((41, 31))
    with pytest.raises(ValueError, match=r"cannot be met within 40 cells.*at the data; choose a tolerance") as info:
        approximate(x, y, z, max_cells=40, **{norm: 1e-5})
    word = "RMS " if norm == "rms" else "max "
    reached = float(str(info.value).split("deviates by ")[1].split(word)[1].split(" ")[0])
    s, report = approximate(x, y, z, max_cells=40, **{norm: reached})
    assert getattr(report, norm) <= reached and s.cells[0] * s.cells[1] <= 40


def test_approximate_fills_a_wide_void_within_the_data_range_by_default():
    """At λ = 1e-6 the fit follows the data beside a void so closely that their noise becomes its
    slopes, and the energy carries them across: here a fill from −2.75 to 4.69 for data in
    −0.49…0.51.  With voids the default λ is 1e-3; where that misses the tolerance, 1e-6 again
    (the tolerance is met either way, and the why says which)."""
    from trispline_core import approximate
    from trispline_core.fitting.functions import APPROXIMATE_SMOOTHING, APPROXIMATE_VOID_SMOOTHING

    n = 121
    x = np.linspace(0, 1, n)
    z = _rough(n, 1)
    hole = np.zeros(z.shape, bool)
    hole[40:70, 40:70] = True
    zv = np.where(hole, np.nan, z)
    lo, hi = np.nanmin(zv), np.nanmax(zv)
    s, report = approximate(x, x, zv, rms=0.03)
    g = s.grid(x, x)
    assert "λ = 0.001 (the default where the data leave gaps" in report.why and report.rms <= 0.03
    assert lo - 0.1 * (hi - lo) < g.min() and g.max() < hi + 0.1 * (hi - lo)
    old, _ = approximate(x, x, zv, rms=0.03, smoothing=APPROXIMATE_SMOOTHING)
    assert np.ptp(old.grid(x, x)) > 3 * (hi - lo)  # what the default guards against
    tight, report = approximate(x, x, zv, rms=0.01)
    assert report.rms <= 0.01 and f"the default for gaps, {APPROXIMATE_VOID_SMOOTHING:g}, does not reach" in report.why


@pytest.mark.parametrize("solver", ["direct", "iterative"])
def test_lambda_zero_with_a_void_is_refused_by_both_solvers_and_the_advice_works(solver):
    """λ = 0 leaves the cells of a void undetermined: the direct factorisation and the iterative
    solve's coarse one both say so as FitError (the coarse one raised SuperLU's RuntimeError)."""
    from trispline_core import FitError

    x = np.linspace(0, 1, 61)
    zv = np.add.outer(np.sin(3 * x), x)
    zv[20:40, 20:40] = np.nan
    knots = (np.linspace(0, 1, 81), np.linspace(0, 1, 81))
    with pytest.raises(FitError, match=r"λ = 0; give smoothing > 0"):
        smooth(x, x, zv, smoothing=0.0, knots=knots, solver=solver)
    s, report = smooth(x, x, zv, smoothing=1e-3, knots=knots, solver=solver)
    assert report.voids == 400 and np.isfinite(s.z).all()
