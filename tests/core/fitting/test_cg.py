"""The matrix-free global solve (fitting/seeds.py, march.py, gram.py, cg.py): march rules for slopes, Gram products."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from trispline_core import ConvergenceError, UnsupportedSlopesError, interpolate
from trispline_core.fitting.cg import NullSpace
from trispline_core.fitting.energy import Layout, c1_rows, twist_map
from trispline_core.fitting.energy import node_spacing as _node_spacing
from trispline_core.fitting.problem import make_problem, prescribed
from trispline_core.fitting.seeds import SX, SY, TW, Seeds, plan

from ..conftest import random_axis


def _grid(seed, m, n):
    rng = np.random.default_rng(seed)
    return rng, random_axis(rng, m, start=-0.3, span=1.2), random_axis(rng, n, start=0.5, span=0.9)


def _dense_march(space):
    """Columns ``B e_a`` of the homogeneous march as rows of (sx, sy, cell twists)."""
    m, n = space.m, space.n
    cols = []
    for e in np.eye(space.size):
        sx, sy, t = space.march(space._zero, e)
        cols.append(np.r_[sx.ravel(), sy.ravel(), t[:m, :n].ravel()])
    return np.array(cols).T


SIDE_SETS = [
    (),
    ("sx_bottom",),
    ("sy_bottom",),
    ("sx_left",),
    ("sy_left",),
    ("sx_right",),
    ("sy_right",),
    ("sx_top",),
    ("sy_top",),
    ("sx_left", "sy_left", "sx_bottom", "sy_bottom"),
    ("sy_bottom", "sx_left", "sy_right", "sy_top"),
    ("sx_right", "sx_top", "sx_bottom"),
]


@settings(max_examples=12, deadline=None)
@given(seed=st.integers(0, 10_000), m=st.integers(2, 8), n=st.integers(2, 8), sides=st.sampled_from(SIDE_SETS))
def test_march_with_every_rule_is_exactly_c1(seed, m, n, sides):
    rng, x, y = _grid(seed, m, n)
    seeds = Seeds.plan(m, n, frozenset(sides))
    space = NullSpace(x, y, seeds)
    z = rng.standard_normal((m + 1, n + 1))
    fixed = rng.standard_normal(len(space.kind))
    sx, sy, t = space.march(z, rng.standard_normal(space.size), fixed)
    lay = Layout(x, y)
    p = np.r_[z.ravel(), sx.ravel(), sy.ravel(), t[:m, :n].ravel()]
    scale = np.abs(p).max()
    assert np.abs(c1_rows(lay) @ p).max() < 1e-11 * scale  # (5), (6)
    assert np.abs((twist_map(lay) @ p[: 3 * lay.N])[3 * lay.N :] - p[3 * lay.N :]).max() < 1e-11 * scale  # (7)
    # every seed, free or fixed, is met exactly where the march put it
    for kind, arr in ((SX, sx), (SY, sy), (TW, t)):
        sel = space.kind == kind
        full = fixed.copy()
        np.testing.assert_array_equal(arr[space.fi[sel], space.fj[sel]][~seeds.free[sel]], full[sel][~seeds.free[sel]])


@pytest.mark.parametrize("sides", SIDE_SETS)
def test_free_seeds_span_the_constrained_c1_space(sides):
    """dim of the march's image = dim of {C¹, z = 0, prescribed values = 0}: nothing lost, nothing extra."""
    _, x, y = _grid(3, 6, 5)
    seeds = Seeds.plan(6, 5, frozenset(sides))
    space = NullSpace(x, y, seeds)
    B = _dense_march(space)
    lay = Layout(x, y)
    N = lay.N
    diagonal = np.hstack([twist_map(lay)[3 * N :].toarray(), -np.eye(lay.m * lay.n)])
    A = np.vstack([c1_rows(lay).toarray(), diagonal])[:, N:]
    rows = []
    for key in sides:
        deriv, side = key.split("_")
        nid = np.arange(N).reshape(7, 6)
        nodes = {"left": nid[0], "right": nid[6], "bottom": nid[:, 0], "top": nid[:, 5]}[side]
        for node in nodes:
            r = np.zeros(A.shape[1])
            r[node if deriv == "sx" else N + node] = 1.0
            rows.append(r)
    A = np.vstack([A] + rows) if rows else A
    assert np.linalg.matrix_rank(B) == space.size == A.shape[1] - np.linalg.matrix_rank(A)


@pytest.mark.parametrize("sides", SIDE_SETS)
@pytest.mark.parametrize("m, n", [(7, 6), (8, 2), (2, 5)])  # pairs of columns, an odd one, none
def test_adjoint_and_gram_are_the_transposes(sides, m, n):
    rng, x, y = _grid(5, m, n)
    space = NullSpace(x, y, Seeds.plan(m, n, frozenset(sides)))
    B = _dense_march(space)
    g = rng.standard_normal(B.shape[0])
    N = (m + 1) * (n + 1)
    gt = np.zeros((m + 1, n + 1))
    gt[:m, :n] = g[2 * N :].reshape(m, n)
    adj = space.adjoint(g[:N].reshape(m + 1, n + 1), g[N : 2 * N].reshape(m + 1, n + 1), gt)
    np.testing.assert_allclose(adj, B.T @ g, rtol=0, atol=1e-12 * np.abs(B.T @ g).max())
    hx, ky = _node_spacing(x), _node_spacing(y)
    w = np.r_[np.repeat(hx**2, n + 1), np.tile(ky**2, m + 1), np.outer(np.diff(x) ** 2, np.diff(y) ** 2).ravel()]
    q = rng.standard_normal(space.size)
    ref = B.T @ (w * (B @ q))
    np.testing.assert_allclose(space.gram(q), ref, rtol=0, atol=1e-12 * np.abs(ref).max())
    for _ in range(2):  # the buffered product, twice (buffers reused)
        q = rng.standard_normal(space.size)
        _, gsx, gsy, gt = space.hessian(space._zero, *space.march(space._zero, q))
        ref = space.adjoint(gsx, gsy, gt)
        np.testing.assert_allclose(space.reduced(q), ref, rtol=0, atol=1e-12 * np.abs(ref).max())


def test_transposition_is_a_symmetry_and_the_half_turn_is_not():
    """The half turn is no symmetry of the patches (each cell's twist sits at its lower-left node)."""
    rng, x, y = _grid(7, 7, 6)
    z = rng.standard_normal((8, 7))
    a, _ = interpolate(x, y, z, method="global", solver="direct")
    t, _ = interpolate(y, x, z.T.copy(), method="global", solver="direct")
    assert np.abs(a.sx - t.sy.T).max() < 1e-9 * np.abs(a.sx).max()
    h, _ = interpolate(-x[::-1], -y[::-1], z[::-1, ::-1].copy(), method="global", solver="direct")  # the half turn
    assert np.abs(a.sx + h.sx[::-1, ::-1]).max() > 1e-3 * np.abs(a.sx).max()


def _side_values(key, x, y):
    fx = lambda a, b: 2 * np.cos(2 * a + b) + 0.3 * b**2
    fy = lambda a, b: np.cos(2 * a + b) + 0.6 * a * b
    deriv, side = key.split("_")
    f = fx if deriv == "sx" else fy
    return {"left": f(x[0], y), "right": f(x[-1], y), "bottom": f(x, y[0]), "top": f(x, y[-1])}[side]


COMBOS = [
    ("sx_left",),
    ("sy_top",),
    ("sx_right", "sx_left"),
    ("sx_left", "sy_left"),
    ("sx_bottom", "sy_bottom", "sx_left", "sy_left"),
    ("sx_top", "sy_bottom"),
    ("sy_bottom", "sx_bottom", "sy_right"),  # both on the bottom, one on the right
    ("sy_left", "sy_right", "sx_bottom"),
    ("sx_bottom", "sx_top", "sy_left"),
]


@pytest.mark.parametrize("combo", COMBOS)
def test_iterative_slopes_agree_with_direct_and_are_met(combo):
    rng, x, y = _grid(11, 9, 7)
    X, Y = np.meshgrid(x, y, indexing="ij")
    z = np.sin(2 * X + Y) + 0.3 * X * Y**2 + 0.02 * rng.standard_normal(X.shape)
    slopes = {k: _side_values(k, x, y) for k in combo}
    plan(*_nodes(x, y, slopes))  # the march takes them
    it, _ = interpolate(x, y, z, method="global", slopes=slopes, solver="iterative", tol=1e-11)
    # the iterative solve meets slopes at the nodes only: compare with the direct solve of
    # the same problem (solver='direct' also prescribes the cross slope's edge midpoints)
    from trispline_core.fitting.direct import fit_direct

    d = fit_direct(x, y, z, prescribed=prescribed(x, y, slopes))
    for name in ("sx", "sy", "sxy"):
        ref = getattr(d, name)
        assert np.abs(getattr(it, name) - ref).max() < 1e-7 * np.abs(ref).max(), name
    s, report = interpolate(x, y, z, method="global", slopes=slopes, solver="iterative")
    for key in combo:
        deriv, side = key.split("_")
        nu = (1, 0) if deriv == "sx" else (0, 1)
        px, py = {"left": (x[0], y), "right": (x[-1], y), "bottom": (x, y[0]), "top": (x, y[-1])}[side]
        assert np.abs(s(px, py, nu=nu) - slopes[key]).max() < 1e-9
    assert set(report.slopes) == set(combo)


def _nodes(x, y, slopes):
    sxn, syn, _, _ = prescribed(x, y, slopes)
    return sxn, syn


@pytest.mark.parametrize(
    "combo",
    [
        ("sx_right", "sy_right"),
        ("sx_right", "sy_top"),
        ("sx_top", "sy_top"),
        ("sx_left", "sy_left", "sx_right", "sy_right"),
    ],
)
def test_iterative_refuses_what_its_march_cannot_take(combo):
    rng, x, y = _grid(12, 6, 6)
    X, Y = np.meshgrid(x, y, indexing="ij")
    z = np.sin(X + Y)
    slopes = {k: _side_values(k, x, y) for k in combo}
    with pytest.raises(
        UnsupportedSlopesError,
        match=r"solver='iterative' cannot honour these `slopes` \(.*\): "
        r".*use solver='direct'",
    ):
        interpolate(x, y, z, method="global", slopes=slopes, solver="iterative")
    d, _ = interpolate(x, y, z, method="global", slopes=slopes, solver="direct")  # the KKT system takes them
    for key in combo:
        deriv, side = key.split("_")
        arr = d.sx if deriv == "sx" else d.sy
        cut = {"left": arr[0], "right": arr[-1], "bottom": arr[:, 0], "top": arr[:, -1]}[side]
        assert np.abs(cut - slopes[key]).max() < 1e-9


def test_corner_conflicts_in_slopes_are_refused_on_the_iterative_path():
    _, x, y = _grid(13, 5, 4)
    z = np.zeros((6, 5))
    slopes = {"sx_left": np.zeros(5), "sx_bottom": np.ones(6)}
    with pytest.raises(ValueError, match="inconsistent `slopes` at a corner"):
        interpolate(x, y, z, method="global", slopes=slopes, solver="iterative")


def test_auto_routes_elongated_cells_and_failed_solves_to_the_direct_solve(monkeypatch):
    from trispline_core.fitting import cg, solvers

    x, y = np.linspace(0, 1, 41), np.linspace(0, 1, 161)  # 6601 nodes, cells 4:1
    X, Y = np.meshgrid(x, y, indexing="ij")
    z = np.sin(3 * X + 2 * Y)
    assert x.size * y.size >= solvers.ITERATIVE_FROM and make_problem(x, y, z).aspect > solvers.ASPECT_ITERATIVE
    _, report = interpolate(x, y, z, method="global")
    assert report.solver == "direct"
    xs = np.linspace(0, 1, 81)  # square cells, 6561 nodes
    zs = np.sin(3 * xs[:, None] + 2 * xs[None, :])
    assert interpolate(xs, xs, zs, method="global")[1].solver == "iterative"
    monkeypatch.setattr(cg, "MAXITER", 2)  # CG cannot converge now
    with pytest.raises(ConvergenceError, match="did not reach the relative residual"):
        interpolate(xs, xs, zs, method="global", solver="iterative")
    fit, report = interpolate(xs, xs, zs, method="global")  # 'auto' falls back
    assert report.solver == "direct" and "did not reach the relative residual" in report.fallback
    np.testing.assert_allclose(fit.z, zs, rtol=0, atol=1e-12)


def test_slopes_the_march_cannot_take_get_advice_that_fits_the_grid(monkeypatch):
    from trispline_core.fitting import solvers

    x = np.linspace(0, 1, 80)
    y = np.linspace(0, 1, 81)
    z = np.zeros((80, 81))
    slopes = {"sx_right": np.zeros(81), "sy_right": np.zeros(81)}
    with pytest.raises(
        ValueError,
        match=r"cannot honour these `slopes` \(sx_right, sy_right: both derivatives "
        r"on the right side\).*use solver='direct' \(up to",
    ):
        interpolate(x, y, z, method="global", slopes=slopes, solver="iterative")
    _, report = interpolate(x, y, z, method="global", slopes=slopes)  # 'auto' falls back
    assert report.solver == "direct" and "cannot honour these `slopes`" in report.fallback
    monkeypatch.setattr(solvers, "DIRECT_MAX_NODES", 5000)
    with pytest.raises(
        ValueError,
        match=r"the direct solve that takes them is limited to 5000 nodes and "
        r"this grid has 6480: prescribe both derivatives on the left and "
        r"bottom sides only",
    ):
        interpolate(x, y, z, method="global", slopes=slopes)


def test_tol_and_slope_callables_are_checked_on_every_path():
    _, x, y = _grid(14, 5, 4)
    z = np.zeros((6, 5))
    for solver in ("direct", "auto"):
        with pytest.raises(ValueError, match=r"`tol` must be a float in \(0, 1\), got 5.0"):
            interpolate(x, y, z, method="global", solver=solver, tol=5.0)
        with pytest.raises(TypeError, match=r"`tol` must be a float in \(0, 1\), got str"):
            interpolate(x, y, z, method="global", solver=solver, tol="x")
    with pytest.raises(
        ValueError,
        match=r"`slopes\['sx_left'\]` callable must return a scalar or shape "
        r"\(5,\) \(values at the side's nodes\), got shape \(3,\)",
    ):
        interpolate(x, y, z, method="global", slopes={"sx_left": lambda t: np.zeros(3)})


@pytest.mark.slow
def test_default_tolerance_does_not_cap_accuracy_above_the_space():
    """On 400² cells the old fixed tolerance (1e-7) stopped CG at 2.9× the space's own error
    (7.4e-9 against 2.6e-9, a sphere cap); the default now scales with the grid (issue 24 item 4)."""
    from trispline_core.fitting.cg import TOL, default_tol

    x = y = np.linspace(-0.7, 0.7, 401)
    cap = lambda a, b: np.sqrt(2.25 - a**2 - b**2)  # noqa: E731
    z = cap(x[:, None], y[None, :])
    rng = np.random.default_rng(0)
    a, b = rng.uniform(-0.7, 0.7, 50_000), rng.uniform(-0.7, 0.7, 50_000)
    errors = {}
    for tol in (None, 1e-11):
        s, report = interpolate(x, y, z, method="global", solver="iterative", tol=tol)
        errors[tol] = np.abs(s(a, b) - cap(a, b)).max()
    assert report.solver == "iterative"
    assert errors[None] <= 1.2 * errors[1e-11]
    assert default_tol(400) < TOL and default_tol(100) == TOL
