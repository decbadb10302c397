"""Symbolic proofs (sympy) of the paper's claims, from the very code that evaluates them.

* the ten basis functions give each patch the Hermite data of its three nodes
  and the twist at (i, j);
* the patch matrix MONOMIALS is the paper's patches, expanded;
* S is continuous for any node parameters;
* the gradient jumps across vertical, horizontal and diagonal edges vanish
  exactly under conditions (5), (6), (7) — and only then;
* the theorem's recursion follows from (5), (6), (7).
"""

from __future__ import annotations

import numpy as np
import pytest

sp = pytest.importorskip("sympy")

from trispline_core.scheme import basis as _basis  # noqa: E402
from trispline_core.scheme.patches import MONOMIAL_POWERS, MONOMIALS, patch_I, patch_II  # noqa: E402

u, v = sp.symbols("u v")


def node_symbols(name, rows=3, cols=3):
    return {(a, b): sp.Symbol(f"{name}_{a}{b}") for a in range(rows) for b in range(cols)}


F, SX, SY = node_symbols("f"), node_symbols("sx"), node_symbols("sy")
T = {(a, b): sp.Symbol(f"t_{a}{b}") for a in range(2) for b in range(2)}  # twist per cell
H = sp.symbols("h1 h2", positive=True)  # H[i] = width of cell column i
K = sp.symbols("k1 k2", positive=True)  # K[j] = height of cell row j
X0 = {0: 0, 1: H[0], 2: H[0] + H[1]}
Y0 = {0: 0, 1: K[0], 2: K[0] + K[1]}
x, y = sp.symbols("x y")


def shifted(d, i, j):
    return {(a, b): d[(i + a, j + b)] for a in range(2) for b in range(2)}


def cell_patches(i, j):
    """(S_I, S_II) of cell (i, j) of the 2×2 block as functions of global x, y."""
    h, k = H[i], K[j]
    uu = (x - X0[i]) / h
    vv = (y - Y0[j]) / k
    args = (shifted(F, i, j), shifted(SX, i, j), shifted(SY, i, j), T[(i, j)], h, k)
    return patch_I(uu, vv, *args), patch_II(uu, vv, *args)


def test_basis_functions_are_the_papers():
    s, t = sp.symbols("s t")
    expected = {
        "phi1": 1 - 3 * s**2 + 2 * s**3,
        "phi2": -3 * s**2 + 3 * t**2 + 2 * s**3 - 2 * t**3,
        "phi3": s**2 * (3 - 2 * s),
        "phi4": s * (1 - 2 * s + 2 * s * t - t**2),
        "phi5": s * (1 - s) ** 2,
        "phi6": s * (s - t) ** 2,
        "phi7": (s**2 - t**2) * (1 - t),
        "phi8": s**2 * (s - 1),
        "phi9": s**2 * (t - 1),
        "phi10": s * (1 - t) * (t - s),
    }
    for name, expr in expected.items():
        func = getattr(_basis, name)
        got = func(s) if func.__code__.co_argcount == 1 else func(s, t)
        assert sp.expand(got - expr) == 0, name


def test_partition_of_unity_shows_the_erratum():
    # φ1(v) + φ2(u, v) + φ3(u) = 1: the third node value multiplies φ3, as the erratum says
    assert sp.expand(_basis.phi1(v) + _basis.phi2(u, v) + _basis.phi3(u)) == 1


@pytest.mark.parametrize("tri", ["I", "II"])
def test_patch_hermite_data_at_its_nodes(tri):
    f, sx, sy = shifted(F, 0, 0), shifted(SX, 0, 0), shifted(SY, 0, 0)
    h, k, t = H[0], K[0], T[(0, 0)]
    patch = patch_I if tri == "I" else patch_II
    S = patch(x / h, y / k, f, sx, sy, t, h, k)
    nodes = [(0, 0), (0, 1), (1, 1)] if tri == "I" else [(0, 0), (1, 0), (1, 1)]
    for a, b in nodes:
        at = {x: a * h, y: b * k}
        assert sp.simplify(S.subs(at) - f[a, b]) == 0
        assert sp.simplify(sp.diff(S, x).subs(at) - sx[a, b]) == 0
        assert sp.simplify(sp.diff(S, y).subs(at) - sy[a, b]) == 0
    assert sp.simplify(sp.diff(S, x, y).subs({x: 0, y: 0}) - t) == 0


def test_monomial_matrix_is_the_expanded_patches():
    f, sx, sy = shifted(F, 0, 0), shifted(SX, 0, 0), shifted(SY, 0, 0)
    h, k, t = H[0], K[0], T[(0, 0)]
    M = sp.Matrix(MONOMIALS.astype(int))
    s_, t_ = sp.symbols("s t")
    for tri, patch in (("I", patch_I), ("II", patch_II)):
        if tri == "I":
            d = [
                f[0, 0],
                f[0, 1],
                f[1, 1],
                h * sx[0, 0],
                h * sx[0, 1],
                h * sx[1, 1],
                k * sy[0, 0],
                k * sy[0, 1],
                k * sy[1, 1],
                h * k * t,
            ]
            literal = patch(s_, t_, f, sx, sy, t, h, k)  # (s, t) = (u, v)
        else:
            d = [
                f[0, 0],
                f[1, 0],
                f[1, 1],
                k * sy[0, 0],
                k * sy[1, 0],
                k * sy[1, 1],
                h * sx[0, 0],
                h * sx[1, 0],
                h * sx[1, 1],
                h * k * t,
            ]
            literal = patch(t_, s_, f, sx, sy, t, h, k)  # (s, t) = (v, u)
        coeffs = M * sp.Matrix(d)
        poly = sum(c * s_**a * t_**b for c, (a, b) in zip(coeffs, MONOMIAL_POWERS))
        assert sp.expand(poly - literal) == 0, tri


def _edge_jump(left, right, param_subs):
    return [sp.expand((sp.diff(left, w) - sp.diff(right, w)).subs(param_subs)) for w in (x, y)]


def test_continuity_for_any_parameters():
    I00, II00 = cell_patches(0, 0)
    I10, _ = cell_patches(1, 0)
    _, II01 = cell_patches(0, 1)
    tt = sp.Symbol("tt")
    # diagonal of cell (0, 0)
    assert sp.expand((I00 - II00).subs({x: tt * H[0], y: tt * K[0]})) == 0
    # vertical edge x = x_1 between II_{0,0} and I_{1,0}
    assert sp.expand((II00 - I10).subs({x: H[0], y: tt * K[0]})) == 0
    # horizontal edge y = y_1 between I_{0,0} and II_{0,1}
    assert sp.expand((I00 - II01).subs({y: K[0], x: tt * H[0]})) == 0


def residual_5(i, j):
    """(5) across x = x_i for the row j (cells (i−1, j) and (i, j))."""
    return 2 * (SY[i, j] - SY[i - 1, j]) / H[i - 1] - T[(i, j)] - T[(i - 1, j)]


def residual_6(i, j):
    return 2 * (SX[i, j] - SX[i, j - 1]) / K[j - 1] - T[(i, j - 1)] - T[(i, j)]


def residual_7(i, j):
    h, k = H[i], K[j]
    return (
        3 * (F[i + 1, j + 1] - F[i, j + 1] + F[i, j] - F[i + 1, j]) / (h * k)
        + (SX[i + 1, j] - SX[i + 1, j + 1]) / k
        + (SY[i, j + 1] - SY[i + 1, j + 1]) / h
        - T[(i, j)]
    )


def _vanishes_only_under(jumps, residual, unknown):
    """Every jump is zero once ``residual = 0`` is solved for ``unknown``, and not before."""
    solved = sp.solve(sp.Eq(residual, 0), unknown)[0]
    assert any(j != 0 for j in jumps)
    for j in jumps:
        assert sp.simplify(j.subs(unknown, solved)) == 0


def test_vertical_edge_jump_vanishes_exactly_under_5():
    _, II00 = cell_patches(0, 0)
    I10, _ = cell_patches(1, 0)
    tt = sp.Symbol("tt")
    jumps = _edge_jump(II00, I10, {})
    jumps = [sp.expand(j.subs({x: H[0], y: tt * K[0]})) for j in jumps]
    _vanishes_only_under(jumps, residual_5(1, 0), SY[1, 0])


def test_horizontal_edge_jump_vanishes_exactly_under_6():
    I00, _ = cell_patches(0, 0)
    _, II01 = cell_patches(0, 1)
    tt = sp.Symbol("tt")
    jumps = [sp.expand(j.subs({y: K[0], x: tt * H[0]})) for j in _edge_jump(I00, II01, {})]
    _vanishes_only_under(jumps, residual_6(0, 1), SX[0, 1])


def test_diagonal_jump_is_2t_t_minus_1_times_residual_7():
    I00, II00 = cell_patches(0, 0)
    tt = sp.Symbol("tt")
    jumps = [sp.expand(j.subs({x: tt * H[0], y: tt * K[0]})) for j in _edge_jump(I00, II00, {})]
    r = residual_7(0, 0)
    # the jump of the gradient along the diagonal is 2 t (t − 1) · residual, times ±k resp. ±h
    ratios = [sp.simplify(j / (2 * tt * (tt - 1) * r)) for j in jumps]
    assert all(sp.diff(q, tt) == 0 for q in ratios)  # constant along the edge
    assert {sp.simplify(q * q) for q in ratios} == {K[0] ** 2, H[0] ** 2}
    _vanishes_only_under(jumps, r, T[(0, 0)])


def test_recursion_follows_from_5_6_7():
    # (7) on cell (i−1, j−1) = (0, 0), with S01(1,1) from (5) and S10(1,1) from (6), solved for S11(1, 1)
    s01 = sp.solve(sp.Eq(residual_5(1, 1), 0), SY[1, 1])[0]
    s10 = sp.solve(sp.Eq(residual_6(1, 1), 0), SX[1, 1])[0]
    eq7 = residual_7(0, 0).subs({SY[1, 1]: s01, SX[1, 1]: s10})
    twist = sp.solve(sp.Eq(eq7, 0), T[(1, 1)])[0]
    theorem = 3 * (F[1, 1] - F[0, 1] + F[0, 0] - F[1, 0]) / (H[0] * K[0]) - T[(0, 0)] - T[(1, 0)] / 2 - T[(0, 1)] / 2
    assert sp.simplify(twist - theorem) == 0


def test_bernstein_matrix_reproduces_the_monomials():
    from math import factorial

    from trispline_core.scheme.patches import BB_INDICES, BERNSTEIN

    s_, t_ = sp.symbols("s t")
    lam = (1 - t_, t_ - s_, s_)
    for col, (a, b) in enumerate(MONOMIAL_POWERS):
        ords = BERNSTEIN[:, col]
        bb = sum(
            sp.nsimplify(o)
            * factorial(3)
            / (factorial(p) * factorial(q) * factorial(r))
            * lam[0] ** p
            * lam[1] ** q
            * lam[2] ** r
            for o, (p, q, r) in zip(ords, BB_INDICES)
        )
        assert sp.expand(bb - s_**a * t_**b) == 0
    assert np.isfinite(BERNSTEIN).all()


@pytest.mark.parametrize("ns,nt", [(0, 0), (1, 0), (0, 1), (2, 0), (1, 1), (0, 2)])
def test_compiled_evaluation_formulas_are_the_patch_derivatives(ns, nt):
    """The numba kernel's hand-written basis derivatives, run on sympy symbols."""
    from trispline_core.evaluator import kernels as _kernels

    s_, t_ = sp.symbols("s t")
    d = sp.symbols("F0 F1 F2 A0 A1 A2 B0 B1 B2 C")
    literal = patch_I(
        s_,
        t_,
        {(0, 0): d[0], (0, 1): d[1], (1, 1): d[2]},
        {(0, 0): d[3], (0, 1): d[4], (1, 1): d[5]},
        {(0, 0): d[6], (0, 1): d[7], (1, 1): d[8]},
        d[9],
        1,
        1,
    )
    want = (
        sp.diff(literal, s_, ns, t_, nt)
        if ns and nt
        else (sp.diff(literal, s_, ns) if ns else (sp.diff(literal, t_, nt) if nt else literal))
    )
    got = _kernels._derivative.py_func(ns, nt, s_, t_, 1, 1, *d)
    assert sp.expand(got - want) == 0
