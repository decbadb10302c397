"""interpolate(method='global') and smooth(): exact C¹, interpolation, reproduction, slopes, validation."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from trispline_core import SingularSystemError, TriSpline, interpolate, smooth
from trispline_core.fitting.energy import Layout, c1_rows, energy_rows, twist_map

from ..conftest import franke, random_axis


def quadratic(x, y):
    return 1 + 2 * x - y + 0.5 * x**2 - x * y + 3 * y**2


def global_fit(x, y, z, smoothing=None, **options):
    """``(spline, report)`` of the global method: the interpolant for ``smoothing=None``, else smoothing."""
    if smoothing is None:
        return interpolate(x, y, z, method="global", **options)
    return smooth(x, y, z, smoothing=smoothing, **options)


def grid(seed, m=7, n=6):
    rng = np.random.default_rng(seed)
    x = random_axis(rng, m, start=-0.3, span=1.2)
    y = random_axis(rng, n, start=0.5, span=0.9)
    return rng, x, y, np.meshgrid(x, y, indexing="ij")


def gradient_jumps(s, rng):
    """Largest gradient jump across vertical, horizontal and diagonal edges, by evaluation."""
    x, y, e, worst = s.x, s.y, 1e-7, 0.0
    for i in range(1, len(x) - 1):
        yy = rng.uniform(y[0], y[-1], 20)
        for nu in ((1, 0), (0, 1)):
            worst = max(worst, np.abs(s(x[i] + e, yy, nu=nu) - s(x[i] - e, yy, nu=nu)).max())
    for j in range(1, len(y) - 1):
        xx = rng.uniform(x[0], x[-1], 20)
        for nu in ((1, 0), (0, 1)):
            worst = max(worst, np.abs(s(xx, y[j] + e, nu=nu) - s(xx, y[j] - e, nu=nu)).max())
    i, j = rng.integers(0, len(x) - 1, 20), rng.integers(0, len(y) - 1, 20)
    tau = rng.uniform(0.05, 0.95, 20)
    px, py = x[i] + tau * (x[i + 1] - x[i]), y[j] + tau * (y[j + 1] - y[j])
    nx, ny = (y[j + 1] - y[j]), -(x[i + 1] - x[i])
    for nu in ((1, 0), (0, 1)):
        worst = max(worst, np.abs(s(px + e * nx, py + e * ny, nu=nu) - s(px - e * nx, py - e * ny, nu=nu)).max())
    return worst


@settings(max_examples=3, deadline=None)
@given(seed=st.integers(0, 10_000), smoothing=st.sampled_from([None, 1e-9, "auto"]))
def test_c1_and_interpolation(seed, smoothing):
    rng, x, y, (X, Y) = grid(seed)
    z = np.sin(3 * X) * np.cos(2 * Y) + 0.05 * rng.standard_normal(X.shape)
    s, report = global_fit(x, y, z, smoothing)
    scale = np.abs(s.sx).max() + np.abs(s.sy).max()
    assert gradient_jumps(s, rng) < 1e-5 * scale
    # exact C¹ through the constraint residuals too
    lay = Layout(x, y)
    q = np.r_[s.z.ravel(), s.sx.ravel(), s.sy.ravel()]
    p = twist_map(lay) @ q
    assert np.abs(c1_rows(lay) @ p).max() < 1e-9 * max(1.0, np.abs(p).max())
    assert np.allclose(p[3 * lay.N :], s.sxy[:-1, :-1].ravel(), rtol=0, atol=1e-9 * np.abs(p).max())
    np.testing.assert_allclose(s(X, Y), s.z, atol=1e-12)
    np.testing.assert_array_equal(report.residuals, z - s.z)  # against the data as given
    if smoothing is None:
        assert np.abs(report.residuals).max() < 1e-12
        assert report.smoothing == 0.0 and report.smoothing_by == "none" and report.method == "global"


@pytest.mark.parametrize("smoothing", [None, 0.0, 1e-6, 10.0, "auto"])
def test_quadratic_and_plane_reproduced(smoothing):
    rng, x, y, (X, Y) = grid(3)
    xe, ye = rng.uniform(x[0], x[-1], 300), rng.uniform(y[0], y[-1], 300)
    for f in (quadratic, lambda a, b: 0.3 - a + 2 * b):
        s, report = global_fit(x, y, f(X, Y), smoothing)
        assert np.abs(s(xe, ye) - f(xe, ye)).max() < 1e-9
        assert isinstance(report.smoothing, float)


def test_energy_vanishes_exactly_on_quadratics_only():
    _, x, y, (X, Y) = grid(5)
    lay = Layout(x, y)
    G, T = energy_rows(lay), twist_map(lay)
    q = np.r_[quadratic(X, Y).ravel(), (2 + X - Y).ravel(), (-1 - X + 6 * Y).ravel()]
    assert np.abs(G @ (T @ q)).max() < 1e-9 * np.abs(G).max()
    c = np.r_[(X**3).ravel(), (3 * X**2).ravel(), 0 * X.ravel()]
    assert np.abs(G @ (T @ c)).max() > 1e-3


def test_lambda_to_zero_tends_to_interpolant():
    rng, x, y, (X, Y) = grid(7)
    z = franke(X, Y) + 0.01 * rng.standard_normal(X.shape)
    # smoothing measures E in grid units (mean cell 1 × 1), interpolation in x, y: the limit
    # is the interpolant when the two agree, i.e. on axes in grid units
    x = (x - x[0]) / np.diff(x).mean()
    y = (y - y[0]) / np.diff(y).mean()
    ref, _ = interpolate(x, y, z, method="global")
    gaps = [
        np.abs(smooth(x, y, z, smoothing=lam)[0].sx - ref.sx).max() for lam in (2e-7, 2e-10, 2e-13)
    ]  # λ is in grid units: 2352× the former λ here
    assert gaps[0] > gaps[1] > gaps[2] and gaps[2] < 1e-3 * np.abs(ref.sx).max()
    zero, _ = smooth(x, y, z, smoothing=0.0)
    np.testing.assert_allclose(zero.sx, ref.sx, atol=1e-12 * np.abs(ref.sx).max())


@pytest.mark.slow
def test_noisy_franke_global_beats_recursion():
    rng = np.random.default_rng(11)
    x = y = np.linspace(0, 1, 17)
    X, Y = np.meshgrid(x, y, indexing="ij")
    F = franke(X, Y)
    z = F + 0.01 * np.ptp(F) * rng.standard_normal(F.shape)
    xe = np.linspace(0, 1, 101)
    fe = franke(xe[:, None], xe[None, :])
    err = {m: np.abs(interpolate(x, y, z, method=m)[0].grid(xe, xe) - fe).max() for m in ("recursion", "global")}
    auto = np.abs(smooth(x, y, z, smoothing="auto")[0].grid(xe, xe) - fe).max()
    assert err["global"] < 0.5 * err["recursion"]
    assert auto < 0.5 * err["global"]


def test_slopes_met_at_nodes_and_along_side():
    rng, x, y, (X, Y) = grid(13, 8, 7)
    f = lambda a, b: a**3 - a * b**2 + 2 * b**3  # cubic: side derivatives are quadratics
    fx = lambda a, b: 3 * a**2 - b**2
    fy = lambda a, b: -2 * a * b + 6 * b**2
    slopes = {
        "sx_left": lambda t: fx(x[0], t),
        "sy_top": lambda t: fy(t, y[-1]),
        "sy_bottom": fy(x, y[0]),
        "sx_right": fx(x[-1], y),
    }
    for smoothing in (None, 1e-6):
        s, _ = global_fit(x, y, f(X, Y) + 0.01 * rng.standard_normal(X.shape), smoothing, slopes=slopes)
        assert np.abs(s(x[0], y, nu=(1, 0)) - fx(x[0], y)).max() < 1e-9
        assert np.abs(s(x[-1], y, nu=(1, 0)) - fx(x[-1], y)).max() < 1e-9
        assert np.abs(s(x, y[0], nu=(0, 1)) - fy(x, y[0])).max() < 1e-9
        assert np.abs(s(x, y[-1], nu=(0, 1)) - fy(x, y[-1])).max() < 1e-9
    tang, _ = interpolate(x, y, f(X, Y), method="global", slopes={"sy_left": fy(x[0], y), "sx_bottom": fx(x, y[0])})
    assert np.abs(tang.sy[0] - fy(x[0], y)).max() < 1e-9 and np.abs(tang.sx[:, 0] - fx(x, y[0])).max() < 1e-9


def test_last_twists_exact_for_cubics():
    from trispline_core.fitting.energy import fill_twists as _fill_twists

    _, x, y, (X, Y) = grid(17)
    sx, sy, sxy = 3 * X**2 + Y**2 - X * Y, 2 * X * Y - 0.5 * X**2 + 3 * Y**2, 2 * Y - X
    out = _fill_twists(x, y, sxy[:-1, :-1], sx, sy)
    np.testing.assert_allclose(out, sxy, atol=1e-10)
    s, _ = interpolate(x, y, np.sin(X + 2 * Y), method="global")
    m, n = s.cells
    np.testing.assert_allclose(s.sxy[m, :n], 2 * (s.sy[m, :n] - s.sy[m - 1, :n]) / (x[-1] - x[-2]) - s.sxy[m - 1, :n])


def test_bad_options_raise():
    _, x, y, (X, Y) = grid(19)
    z = quadratic(X, Y)
    g = lambda **kw: interpolate(x, y, z, method="global", **kw)
    with pytest.raises(ValueError, match="unknown `smoothing` 'gcv'"):
        smooth(x, y, z, smoothing="gcv")
    with pytest.raises(ValueError, match="`smoothing` must be a finite float >= 0"):
        smooth(x, y, z, smoothing=-1.0)
    with pytest.raises(ValueError, match="`smoothing` must be a finite float >= 0"):
        smooth(x, y, z, smoothing=np.nan)  # (+inf is the least-squares quadratic: test_extreme.py)
    with pytest.raises(ValueError, match="`smoothing` must be a finite float >= 0"):
        smooth(x, y, z, smoothing=-np.inf)
    with pytest.raises(TypeError, match="`smoothing` must be None"):
        smooth(x, y, z, smoothing=True)
    with pytest.raises(TypeError, match="`smoothing` must be None"):
        smooth(x, y, z, smoothing=[1.0])
    with pytest.raises(TypeError, match="`slopes` must be None or a mapping"):
        g(slopes=[1, 2])
    with pytest.raises(ValueError, match="unknown `slopes` key.*'sxy_left'.*allowed: sx_left"):
        g(slopes={"sxy_left": np.zeros(len(y))})
    with pytest.raises(ValueError, match=r"`slopes\['sx_left'\]` must have shape \(7,\)"):
        g(slopes={"sx_left": np.zeros(3)})
    with pytest.raises(ValueError, match=r"`slopes\['sx_left'\]` must be finite"):
        g(slopes={"sx_left": np.full(len(y), np.nan)})
    with pytest.raises(ValueError, match=r"`slopes\['sx_top'\]` callable failed"):
        g(slopes={"sx_top": lambda t: 1 / 0})
    with pytest.raises(ValueError, match="inconsistent `slopes` at a corner"):
        g(slopes={"sx_left": np.zeros(len(y)), "sx_bottom": np.ones(len(x))})
    every = {
        k: np.zeros(len(x) if k.endswith(("bottom", "top")) else len(y))
        for k in ("sx_left", "sx_right", "sx_bottom", "sx_top", "sy_left", "sy_right", "sy_bottom", "sy_top")
    }
    with pytest.raises(ValueError, match="prescribe 52 independent values but the C¹ space leaves only 41"):
        g(slopes=every)
    with pytest.raises(
        ValueError,
        match=r"`boundary` belongs to the recursion \(method='recursion'\); "
        r"method='global' chooses all slopes itself.*prescribe side derivatives "
        "with `slopes=` instead",
    ):
        g(boundary={"sx_bottom": 0})
    with pytest.raises(ValueError, match="at least 2 cells along each axis.*got 1×6 cells"):
        interpolate(x[:2], y, z[:2], method="global")


# --------------------------------------------------------------------------- the iterative (null-space) solver

from trispline_core.fitting import problem as problem_mod  # noqa: E402
from trispline_core.fitting import solvers  # noqa: E402
from trispline_core.fitting.cg import NullSpace  # noqa: E402
from trispline_core.fitting.energy_kernels import energy_apply  # noqa: E402
from trispline_core.fitting.seeds import free_layout  # noqa: E402
from trispline_core.fitting.solvers import DIRECT_MAX_NODES  # noqa: E402


def _p_vector(z, sx, sy, t):
    m, n = z.shape[0] - 1, z.shape[1] - 1
    return np.r_[z.ravel(), sx.ravel(), sy.ravel(), t[:m, :n].ravel()]


@settings(max_examples=5, deadline=None)
@given(seed=st.integers(0, 10_000), m=st.integers(2, 9), n=st.integers(2, 9))
def test_march_is_exactly_c1_for_every_free_vector(seed, m, n):
    rng, x, y, _ = grid(seed, m, n)
    space = NullSpace(x, y)
    assert space.size == 3 * m + 3 * n + 2 == len(free_layout(m, n))
    z = rng.standard_normal((m + 1, n + 1))
    q = rng.standard_normal(space.size)
    sx, sy, t = space.march(z, q)
    lay = Layout(x, y)
    p = _p_vector(z, sx, sy, t)
    scale = np.abs(p).max()
    assert np.abs(c1_rows(lay) @ p).max() < 1e-12 * scale  # conditions (5), (6)
    assert np.abs((twist_map(lay) @ p[: 3 * lay.N])[3 * lay.N :] - p[3 * lay.N :]).max() < 1e-12 * scale  # (7)


def test_march_basis_spans_the_whole_c1_space():
    _, x, y, _ = grid(2, 6, 5)
    space = NullSpace(x, y)
    zero = np.zeros((7, 6))
    B = np.array([_p_vector(zero, *space.march(zero, e)) for e in np.eye(space.size)]).T
    lay = Layout(x, y)
    N = lay.N
    diagonal = np.hstack([twist_map(lay)[3 * N :].toarray(), -np.eye(lay.m * lay.n)])  # condition (7)
    A = np.vstack([c1_rows(lay).toarray(), diagonal])[:, N:]  # z fixed
    assert np.linalg.matrix_rank(B) == space.size == A.shape[1] - np.linalg.matrix_rank(A)


def test_march_adjoint_dot_product():
    rng, x, y, _ = grid(4, 8, 6)
    space = NullSpace(x, y)
    zero = np.zeros((9, 7))
    for _ in range(3):
        q = rng.standard_normal(space.size)
        g = [rng.standard_normal((9, 7)) for _ in range(3)]
        g[2][8, :] = 0.0
        g[2][:, 6] = 0.0
        sx, sy, t = space.march(zero, q)
        lhs = np.sum(sx * g[0]) + np.sum(sy * g[1]) + np.sum(t[:8, :6] * g[2][:8, :6])
        rhs = q @ space.adjoint(*g)
        assert abs(lhs - rhs) < 1e-12 * max(1.0, abs(lhs))


def test_energy_kernel_matches_assembled_energy():
    rng, x, y, _ = grid(6, 7, 5)
    lay = Layout(x, y)
    G = energy_rows(lay)
    z, sx, sy, t = (rng.standard_normal((8, 6)) for _ in range(4))
    t[7, :] = 0.0
    t[:, 5] = 0.0
    out = tuple(np.empty((8, 6)) for _ in range(4))
    energy_apply(x, y, z, sx, sy, t, (np.empty((7, 5, 2, 10)), np.empty((7, 5, 2, 10)), np.empty((7, 5, 6))), out)
    ref = G.T @ (G @ _p_vector(z, sx, sy, t))
    np.testing.assert_allclose(_p_vector(*out), ref, rtol=0, atol=1e-12 * np.abs(ref).max())


@pytest.mark.parametrize("seed", [8, 9])
def test_iterative_agrees_with_direct(seed):
    rng, x, y, (X, Y) = grid(seed, 14, 11)
    z = franke(X, Y) + 0.01 * rng.standard_normal(X.shape)
    d, _ = interpolate(x, y, z, method="global", solver="direct")
    it, report = interpolate(x, y, z, method="global", solver="iterative", tol=1e-10)
    assert report.solver == "iterative" and 0 < report.iterations
    assert report.residual_norm <= 1e-10
    for name in ("sx", "sy", "sxy"):
        ref = getattr(d, name)
        assert np.abs(getattr(it, name) - ref).max() < 1e-6 * np.abs(ref).max()
    xe, ye = rng.uniform(x[0], x[-1], 400), rng.uniform(y[0], y[-1], 400)
    vals = [fit(xe, ye) for fit in (d, it)]
    assert np.abs(vals[0] - vals[1]).max() < 1e-6 * np.ptp(z)


def test_iterative_interpolates_and_is_c1():
    rng, x, y, (X, Y) = grid(10, 12, 9)
    z = np.sin(3 * X) * np.cos(2 * Y) + 0.05 * rng.standard_normal(X.shape)
    fit, _ = interpolate(x, y, z, method="global", solver="iterative")
    np.testing.assert_array_equal(fit.z, z)
    lay = Layout(x, y)
    p = twist_map(lay) @ np.r_[fit.z.ravel(), fit.sx.ravel(), fit.sy.ravel()]
    assert np.abs(c1_rows(lay) @ p).max() < 1e-12 * np.abs(p).max()
    np.testing.assert_allclose(p[3 * lay.N :], fit.sxy[:-1, :-1].ravel(), rtol=0, atol=1e-12 * np.abs(p).max())


def test_iterative_reproduces_planes_and_quadratics():
    rng, x, y, (X, Y) = grid(12, 10, 12)
    xe, ye = rng.uniform(x[0], x[-1], 300), rng.uniform(y[0], y[-1], 300)
    for f in (quadratic, lambda a, b: 0.3 - a + 2 * b):
        s, report = interpolate(x, y, f(X, Y), method="global", solver="iterative")
        assert report.solver == "iterative" and report.iterations <= 1  # the quadratic is split off exactly
        assert np.abs(s(xe, ye) - f(xe, ye)).max() < 1e-9


def test_auto_uses_iterative_on_big_grids():
    x = np.linspace(0, 1, 81)
    X, Y = np.meshgrid(x, x, indexing="ij")
    z = franke(X, Y)
    assert x.size**2 >= solvers.ITERATIVE_FROM
    fit, report = interpolate(x, x, z, method="global")
    assert report.solver == "iterative"
    s = TriSpline(x, x, z, method="global")  # the shorthand of interpolate()
    np.testing.assert_allclose(s.sx, fit.sx, rtol=0, atol=1e-6 * np.abs(fit.sx).max())
    np.testing.assert_allclose(s(X, Y), z, rtol=0, atol=1e-12)


def test_solver_options_and_size_limits_raise():
    _, x, y, (X, Y) = grid(19)
    z = quadratic(X, Y)
    with pytest.raises(ValueError, match="unknown `solver` 'lu'; allowed: 'auto', 'direct', 'iterative'"):
        interpolate(x, y, z, method="global", solver="lu")
    with pytest.raises(
        ValueError,
        match=r"solver='iterative' interpolates \(with or without slopes\).*"
        "leave solver='auto'",
    ):
        smooth(x, y, z, solver="iterative", smoothing=1e-3)
    with pytest.raises(ValueError, match=r"`tol` must be a float in \(0, 1\), got 2.0"):
        interpolate(x, y, z, method="global", solver="iterative", tol=2.0)
    with pytest.raises(TypeError, match=r"`tol` must be a float in \(0, 1\), got str"):
        interpolate(x, y, z, method="global", solver="iterative", tol="1e-8")
    rng = np.random.default_rng(1)
    with pytest.raises(ValueError, match="did not reach the relative residual 1e-12 in 3 conjugate-gradient"):
        NullSpace(x, y).minimise(rng.standard_normal(z.shape), 1e-12, maxiter=3)
    big = np.linspace(0, 1, int(np.sqrt(DIRECT_MAX_NODES)) + 1)
    assert big.size**2 > DIRECT_MAX_NODES
    with pytest.raises(
        ValueError, match=f"direct global solve is limited to {DIRECT_MAX_NODES} nodes.*interpolate with smoothing=None"
    ):
        interpolate(big, big, np.zeros((big.size, big.size)), method="global", solver="direct")
    limit = solvers.DIRECT_SMOOTHING_MAX_NODES
    mid = np.linspace(0, 1, int(np.sqrt(limit)) + 1)
    mid[1] *= 1.5  # uneven: uniform grids smooth with the local solver at any size
    assert limit < DIRECT_MAX_NODES and mid.size**2 > limit
    with pytest.raises(
        ValueError,
        match=f"direct global solve is limited to {limit} nodes "
        r"\(about 301² nodes with smoothing.*use a coarser grid",
    ):
        smooth(mid, mid, np.zeros((mid.size, mid.size)), smoothing=1e-3)


def test_auto_smoothing_refuses_uneven_grids_it_would_take_too_long_on():
    from trispline_core.fitting.solvers import AUTO_MAX_NODES

    n = int(np.ceil(np.sqrt(AUTO_MAX_NODES))) + 1
    x = np.linspace(0, 1, n)
    x[1] *= 1.5  # uneven: the direct path (uniform grids take the local solver)
    with pytest.raises(
        ValueError, match=f"smoothing='auto' is limited to {AUTO_MAX_NODES} nodes.*resample it to evenly spaced nodes"
    ):
        smooth(x, x, np.zeros((n, n)), smoothing="auto")


def test_iterative_solve_refuses_grids_beyond_its_limit(monkeypatch):
    monkeypatch.setattr(solvers, "ITERATIVE_MAX_NODES", 100)
    x = np.linspace(0, 1, 11)
    with pytest.raises(ValueError, match=r"the iterative global solve is limited to 100 nodes"):
        interpolate(x, x, np.zeros((11, 11)), method="global", solver="iterative")


# --------------------------------------------------------------------------- the direct solve (fit/direct.py)


@pytest.mark.parametrize("smoothing, slopes", [(None, None), (1e-6, None), (None, "sides"), (1e-4, "sides")])
def test_nested_dissection_order_gives_the_colamd_fit(monkeypatch, smoothing, slopes):
    rng, x, y, (X, Y) = grid(23, 15, 12)
    z = franke(X, Y) + 0.01 * rng.standard_normal(X.shape)
    if slopes:
        slopes = {"sx_left": np.cos(y), "sy_top": np.sin(x), "sy_bottom": np.full(len(x), 0.5)}
    from trispline_core.fitting import direct

    seen = []
    real = direct.KKT.__init__

    def spy(self, *args, **kw):
        real(self, *args, **kw)
        seen.append(self.perm is not None)

    monkeypatch.setattr(direct.KKT, "__init__", spy)
    new = direct.fit_direct(x, y, z, smoothing=smoothing, prescribed=problem_mod.prescribed(x, y, slopes))
    old = direct.fit_direct(
        x, y, z, smoothing=smoothing, prescribed=problem_mod.prescribed(x, y, slopes), order="colamd"
    )
    assert seen == [True, False]
    for name in ("z", "sx", "sy", "sxy"):
        ref = getattr(old, name)
        assert np.abs(getattr(new, name) - ref).max() <= 1e-9 * np.abs(ref).max(), name


def test_slopes_that_contradict_the_c1_space_raise():
    # sy on the left, right and bottom sides plus sx on left and right: 33 values for 41 free
    # parameters, so the count check passes, but with interpolated data they over-determine
    # the C¹ space (same failure with COLAMD); data and slopes of one cubic are consistent
    rng, x, y, (X, Y) = grid(29, 6, 5)
    keys = ("sx_left", "sx_right", "sy_left", "sy_right", "sy_bottom")
    ones = {k: np.ones(len(y) if k.endswith(("left", "right")) else len(x)) for k in keys}
    with pytest.raises(
        ValueError,
        match=r"the prescribed `slopes` cannot all be honoured with the "
        r"C¹ conditions: slopes\['s[xy]_\w+'\]\[\d+\] is missed by",
    ):
        interpolate(x, y, rng.standard_normal(X.shape), method="global", slopes=ones)
    f = lambda a, b: a**3 - 2 * a * b**2 + b**3 + a * b
    fx = lambda a, b: 3 * a**2 - 2 * b**2 + b
    fy = lambda a, b: -4 * a * b + 3 * b**2 + a
    exact = {
        "sx_left": fx(x[0], y),
        "sx_right": fx(x[-1], y),
        "sy_left": fy(x[0], y),
        "sy_right": fy(x[-1], y),
        "sy_bottom": fy(x, y[0]),
    }
    s, _ = interpolate(x, y, f(X, Y), method="global", slopes=exact)
    np.testing.assert_allclose(s.sy[:, 0], fy(x, y[0]), atol=1e-9)


# --------------------------------------------------------------------------- errors and the report (issue 11)


def test_order_is_the_recursions_and_the_report_always_exists():
    _, x, y, (X, Y) = grid(31)
    z = np.sin(X + 2 * Y)
    with pytest.raises(
        ValueError,
        match=r"`order` belongs to the recursion \(method='recursion'\); "
        r"method='global' chooses all slopes itself \(got order='columns'\); "
        r"leave it out \(it is the recursion's marching order\)$",
    ):
        interpolate(x, y, z, method="global", order="columns")
    rec, rec_report = interpolate(x, y, z)
    glo, glo_report = interpolate(x, y, z, method="global")
    par = TriSpline(x, y, z, rec.sx, rec.sy, rec.sxy)
    assert rec_report.order == "columns" and glo_report.order == ""
    # the report belongs to the fit, the evaluator knows nothing of how it was fitted
    for name in (
        "method",
        "data",
        "residuals",
        "smoothing",
        "gcv",
        "slopes",
        "solver_info",
        "order",
        "boundary",
        "seam_angles",
    ):
        assert not any(hasattr(s, name) for s in (rec, glo, par)), name
    for report in (rec_report, glo_report):
        assert all(getattr(report, f.name) is not None for f in dataclasses.fields(report))
    assert rec_report.smoothing == 0.0 and np.isnan(rec_report.gcv) and rec_report.slopes == {}
    assert rec_report.solver == "recursion" and np.array_equal(rec_report.residuals, np.zeros(z.shape))
    assert glo_report.solver == "direct" and glo_report.slopes == {}


def test_auto_falls_back_on_convergence_errors_only(monkeypatch):
    from trispline_core import ConvergenceError

    x = np.linspace(0, 1, 81)  # square cells, 6561 nodes
    z = np.sin(3 * x[:, None] + 2 * x[None, :])

    def bug(*args, **kw):
        raise ValueError("a bug in the iterative path")

    monkeypatch.setattr(solvers, "fit_iterative", bug)
    with pytest.raises(ValueError, match="a bug in the iterative path"):
        interpolate(x, x, z, method="global")

    def slow(*args, **kw):
        raise ConvergenceError("did not converge")

    monkeypatch.setattr(solvers, "fit_iterative", slow)
    _, report = interpolate(x, x, z, method="global")
    assert report.solver == "direct"
    assert "did not converge" in report.fallback and "solved directly" in report.fallback
    assert issubclass(ConvergenceError, ValueError)


def test_superlu_failures_say_what_failed():
    import scipy.sparse as sps

    from trispline_core.fitting.direct import KKT

    H = sps.csr_matrix((4, 4))
    A = sps.csr_matrix(np.ones((1, 4)))
    with pytest.raises(
        SingularSystemError,
        match=r"the KKT matrix of the global fit is singular \(SuperLU: .*\): "
        r"no `slopes` were given",
    ):
        KKT(H, A, order="colamd")
    with pytest.raises(SingularSystemError, match=r"is singular \(SuperLU: .*\): the prescribed `slopes` cannot"):
        KKT(H, A, order="colamd", slopes_given=True)


# --------------------------------------------------------------------------- tangency along whole seams (issue 15)


def _bump(seed=0):
    rng = np.random.default_rng(seed)
    x = np.sort(np.r_[0, rng.uniform(0, 40, 9), 40])
    y = np.sort(np.r_[0, rng.uniform(0, 30, 7), 30])
    X, Y = np.meshgrid(x, y, indexing="ij")
    return x, y, X, Y, 5 + 8 * np.sin(0.5 * np.pi * X / 40) ** 2 * np.sin(0.5 * np.pi * Y / 30) ** 2


def test_a_flat_neighbour_is_met_along_the_whole_seam_not_only_at_the_nodes():
    """Before: 0.04° (left) and 0.02° (bottom) between the nodes on this grid."""
    x, y, X, Y, z = _bump()
    both = dict(
        sx_left=np.zeros_like(y), sy_left=np.zeros_like(y), sx_bottom=np.zeros_like(x), sy_bottom=np.zeros_like(x)
    )
    cross = dict(sx_left=np.zeros_like(y), sy_bottom=np.zeros_like(x))
    for slopes in (both, cross):
        s, report = interpolate(x, y, z, method="global", slopes=slopes)
        angles = report.seam_angles
        assert set(angles) == {"left", "bottom"} and max(angles.values()) < 1e-9
        t = np.linspace(0, 30, 1201)
        assert np.abs(s(np.zeros_like(t), t, nu=(1, 0))).max() < 1e-9  # ∂S/∂x = 0 on the whole side


def test_a_tilted_plane_and_a_quadratic_target_are_met_along_the_seam():
    x, y, X, Y, z = _bump(1)
    plane = lambda a, b: 5 + 0.1 * a - 0.05 * b
    z = z - 5 + plane(X, Y) * 1.0
    z[0, :] = plane(0.0, y)  # the neighbour's heights on the side
    s, report = interpolate(
        x, y, z, method="global", slopes=dict(sx_left=lambda t: 0.1 + 0 * t, sy_left=lambda t: -0.05 + 0 * t)
    )
    assert report.seam_angles["left"] < 1e-9
    quad = lambda t: 0.02 + 1e-3 * t - 2e-5 * t**2  # a cross slope quadratic along the side
    s, report = interpolate(x, y, z, method="global", slopes=dict(sx_right=quad))
    assert report.seam_angles["right"] < 1e-9
    t = np.linspace(0, 30, 901)
    np.testing.assert_allclose(s(np.full_like(t, 40.0), t, nu=(1, 0)), quad(t), rtol=0, atol=1e-10)
    _, arr = interpolate(x, y, z, method="global", slopes=dict(sx_right=quad(y)))  # node values only
    assert arr.seam_angles["right"] < 1e-9  # the cubic through them is the quadratic


def test_targets_the_space_cannot_meet_between_nodes_are_met_at_the_nodes_and_reported():
    x, y, X, Y, z = _bump(2)
    wavy = lambda t: 0.05 * np.sin(t / 3)  # no quadratic along the chained left side
    s, report = interpolate(x, y, z, method="global", slopes=dict(sx_left=wavy, sy_bottom=np.zeros_like(x)))
    np.testing.assert_allclose(s.sx[0], wavy(y), rtol=0, atol=1e-9)
    angles = report.seam_angles
    assert angles["bottom"] < 1e-9  # kept: the bottom side can be met
    assert angles["left"] > 1e-4  # honest: the left one cannot


def test_seam_angles_read_callables_as_given():
    x = np.linspace(0, 1, 6)
    y = np.linspace(0, 1, 7)
    X, Y = np.meshgrid(x, y, indexing="ij")
    target = lambda t: np.sin(6 * t)
    s, report = interpolate(x, y, np.sin(X) * Y, method="global", slopes=dict(sy_bottom=target))
    t = np.linspace(0, 1, 5 * 64 + 1)
    _, sx, sy = s.value_and_gradient(t, np.zeros_like(t))
    ns = np.stack([-sx, -sy, np.ones_like(t)], -1)
    nt = np.stack([-sx, -target(t), np.ones_like(t)], -1)
    direct = np.arctan2(np.linalg.norm(np.cross(ns, nt), axis=-1), np.sum(ns * nt, axis=-1)).max()
    assert problem_mod.seam_angles(s, dict(sy_bottom=target), 64)["bottom"] == pytest.approx(direct, rel=1e-6)
    assert report.seam_angles == problem_mod.seam_angles(s, dict(sy_bottom=target))  # 16 samples per edge
