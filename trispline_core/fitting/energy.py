"""Exact quadratic energy and C¹ conditions as sparse linear maps, and the helpers both solvers share.

Every quantity here is a linear function of the *parameter vector*

    p = (z, S10, S01, S11)   — z, ∂S/∂x, ∂S/∂y at the (m+1)(n+1) nodes (node
                               ``(i, j)`` at position ``i (n+1) + j``) and the
                               twist of each of the m n cells (cell ``(i, j)`` at
                               ``i n + j``),

because each triangle's cubic is ``MONOMIALS @ d`` with local data ``d`` read from
``p`` (see :mod:`trispline_core.scheme.patches`).  Derivatives of the cubic at a point of the reference
triangle are therefore fixed 10-vectors acting on ``d``, and the energy, the C¹
conditions become sparse matrices assembled in one vectorised pass (no Python
loop over cells).  Both global solvers (:mod:`.direct`, :mod:`.cg`) also share
:func:`node_spacing`, :func:`quadratic_part` and :func:`fill_twists` from here.

Energy (documented in :class:`~trispline_core.TriSpline`)::

    E(S) = Σ_T ∫∫_T |D³S|² dA  +  β Σ_e (1/ℓ_e) ∫_e |[D²S]|² ds,   β = BETA = 1

``|D³S|² = Sxxx² + 3 Sxxy² + 3 Sxyy² + Syyy²`` is constant on each triangle;
on a C¹ spline the jump of the Hessian across an edge with unit normal n is
``[S_nn] n nᵀ``, so ``|[D²S]|² = [S_nn]²``, a linear function along the edge:
``(1/ℓ)∫_e a² ds = (a0² + a0 a1 + a1²)/3 = ((a0 + a1)/2)² + (a0 − a1)²/12``.
Both parts are written as sums of squares, ``E = ‖G p‖²`` with :func:`energy_rows`.
E vanishes exactly when every patch is quadratic and the Hessian does not jump,
i.e. when S is one global quadratic.
"""

from __future__ import annotations

from math import comb, factorial, sqrt

import numpy as np
import scipy.sparse as sp

from ..scheme.patches import MONOMIAL_POWERS, MONOMIALS

__all__ = [
    "BETA",
    "Layout",
    "functional",
    "energy_rows",
    "curvature_rows",
    "c1_rows",
    "twist_map",
    "node_spacing",
    "quadratic_part",
    "seam_rows",
    "side_midpoint_rows",
    "SIDES",
    "twists_from_7",
    "fill_twists",
    "QUADRATIC_FLOOR",
]

#: Weight β of the Hessian-jump part of the energy (used by :func:`energy_rows` and by the
#: compiled kernels of :mod:`.energy_kernels`).
BETA = 1.0


def functional(ds: int, dt: int, s: float, t: float) -> np.ndarray:
    """``∂^(ds+dt) P / ∂s^ds ∂t^dt`` at ``(s, t)`` as a 10-vector acting on the local data."""
    out = np.zeros(10)
    for r, (a, b) in enumerate(MONOMIAL_POWERS):
        if a >= ds and b >= dt:
            out[r] = (
                (factorial(a) // factorial(a - ds))
                * (factorial(b) // factorial(b - dt))
                * s ** (a - ds)
                * t ** (b - dt)
            )
    return out @ MONOMIALS


class Layout:
    """Indices of every triangle's local data in ``p`` and their scale factors.

    ``idx[i, j, tri, r]`` is the position in ``p`` of local datum ``r`` of triangle
    ``tri`` (0 = I, 1 = II) of cell ``(i, j)``; ``scl`` the factor (``h``, ``k``,
    ``h k`` or 1) that turns the parameter into the datum.  Triangles are also
    numbered flat: ``(i n + j) 2 + tri``.
    """

    def __init__(self, x: np.ndarray, y: np.ndarray, periodic: tuple[bool, bool] = (False, False)):
        self.x, self.y = x, y
        #: Closed directions: the last node row (column) is the first one again, and the seam
        #: ``x = x_0 = x_m`` (``y = y_0 = y_n``) is an interior edge line (:func:`seam_rows`).
        self.periodic = (bool(periodic[0]), bool(periodic[1]))
        m, n = self.m, self.n = len(x) - 1, len(y) - 1
        self.N = N = (m + 1) * (n + 1)
        self.size = 3 * N + m * n
        self.h = np.diff(x)
        self.k = np.diff(y)
        nid = np.arange(N).reshape(m + 1, n + 1)
        h = np.broadcast_to(self.h[:, None], (m, n))
        k = np.broadcast_to(self.k[None, :], (m, n))
        idx = np.empty((m, n, 2, 10), dtype=np.int64)
        scl = np.empty((m, n, 2, 10))
        c00, c01, c10, c11 = nid[:-1, :-1], nid[:-1, 1:], nid[1:, :-1], nid[1:, 1:]
        for tri, corner in ((0, c01), (1, c10)):
            a_off, a_len, b_off, b_len = (N, h, 2 * N, k) if tri == 0 else (2 * N, k, N, h)
            for r, node in enumerate((c00, corner, c11)):
                idx[:, :, tri, r] = node
                scl[:, :, tri, r] = 1.0
                idx[:, :, tri, 3 + r] = a_off + node
                scl[:, :, tri, 3 + r] = a_len
                idx[:, :, tri, 6 + r] = b_off + node
                scl[:, :, tri, 6 + r] = b_len
            idx[:, :, tri, 9] = 3 * N + np.arange(m * n).reshape(m, n)
            scl[:, :, tri, 9] = h * k
        self.idx = idx.reshape(-1, 10)
        self.scl = scl.reshape(-1, 10)

    def tri(self, i, j, tri: int) -> np.ndarray:
        """Flat triangle numbers of triangle ``tri`` in cells ``(i, j)`` (arrays)."""
        return (np.asarray(i) * self.n + np.asarray(j)) * 2 + tri


class _Rows:
    """Accumulates COO entries ``row -> Σ factor · w · scl`` over local data."""

    def __init__(self, layout: Layout):
        self.lay = layout
        self.rows, self.cols, self.vals = [], [], []
        self.count = 0

    def new(self, r: int) -> np.ndarray:
        out = np.arange(self.count, self.count + r)
        self.count += r
        return out

    def add(self, rows, tris, w, factor):
        rows, tris = np.ravel(rows), np.ravel(tris)
        factor = np.asarray(factor, dtype=float).ravel()
        factor = np.broadcast_to(factor, rows.shape) if factor.size == 1 else factor
        self.rows.append(np.repeat(rows, 10))
        self.cols.append(self.lay.idx[tris].ravel())
        self.vals.append((factor[:, None] * w[None, :] * self.lay.scl[tris]).ravel())

    def matrix(self) -> sp.csr_matrix:
        if not self.rows:
            return sp.csr_matrix((self.count, self.lay.size))
        return sp.csr_matrix(
            (np.concatenate(self.vals), (np.concatenate(self.rows), np.concatenate(self.cols))),
            shape=(self.count, self.lay.size),
        )


def _derivative(acc: _Rows, rows, tris, tri: int, nx: int, ny: int, s: float, t: float, h, k, coef=1.0):
    """Add ``coef · ∂^(nx+ny) S/∂x^nx ∂y^ny`` of triangle type ``tri`` at local ``(s, t)``."""
    ds, dt = (nx, ny) if tri == 0 else (ny, nx)
    acc.add(rows, tris, functional(ds, dt, s, t), coef / (h**nx * k**ny))


def energy_rows(layout: Layout) -> sp.csr_matrix:
    """``G`` with ``E(S) = ‖G p‖²`` (exact on C¹ parameter vectors; see module docstring)."""
    lay, m, n = layout, layout.m, layout.n
    acc = _Rows(lay)
    I, J = np.meshgrid(np.arange(m), np.arange(n), indexing="ij")
    H, K = lay.h[I], lay.k[J]
    # third derivatives, constant per triangle; area h k / 2
    for tri in (0, 1):
        tris = lay.tri(I, J, tri)
        for nx in range(4):
            rows = acc.new(m * n)
            _derivative(acc, rows, tris, tri, nx, 3 - nx, 0.0, 0.0, H, K, np.sqrt(0.5 * H * K * comb(3, nx)))

    def jump(pairs, w0, w1):
        """Rows √β (a0 + a1)/2 and √β (a0 − a1)/√12 for one family of edges."""
        for coef, c0, c1 in ((0.5, 1.0, 1.0), (1 / sqrt(12.0), 1.0, -1.0)):
            rows = acc.new(pairs)
            for sign, tris, tri, nx, ny, s0, s1, h, k, f in w0 + w1:
                for (s, t), c in ((s0, c0), (s1, c1)):
                    _derivative(acc, rows, tris, tri, nx, ny, s, t, h, k, sqrt(BETA) * coef * c * sign * f)

    # vertical interior edges x = x_i (i = 1…m−1): I_{i,j} (right) minus II_{i−1,j} (left), [Sxx]
    if m > 1:
        I2, J2 = np.meshgrid(np.arange(1, m), np.arange(n), indexing="ij")
        right, left = lay.tri(I2, J2, 0), lay.tri(I2 - 1, J2, 1)
        hr, hl, kk = lay.h[I2], lay.h[I2 - 1], lay.k[J2]
        jump(
            right.size,
            [(1, right, 0, 2, 0, (0, 0), (0, 1), hr, kk, 1.0)],
            [(-1, left, 1, 2, 0, (0, 1), (1, 1), hl, kk, 1.0)],
        )
    # horizontal interior edges y = y_j (j = 1…n−1): II_{i,j} (above) minus I_{i,j−1} (below), [Syy]
    if n > 1:
        I2, J2 = np.meshgrid(np.arange(m), np.arange(1, n), indexing="ij")
        above, below = lay.tri(I2, J2, 1), lay.tri(I2, J2 - 1, 0)
        hh, ka, kb = lay.h[I2], lay.k[J2], lay.k[J2 - 1]
        jump(
            above.size,
            [(1, above, 1, 0, 2, (0, 0), (0, 1), hh, ka, 1.0)],
            [(-1, below, 0, 0, 2, (0, 1), (1, 1), hh, kb, 1.0)],
        )
    # seams of closed directions: x = x_0 = x_m between I_{0,j} (right) and II_{m−1,j} (left), and
    # y = y_0 = y_n between II_{i,0} (above) and I_{i,n−1} (below); the same rows as interior edges
    if lay.periodic[0]:
        J2 = np.arange(n)
        right, left = lay.tri(0, J2, 0), lay.tri(m - 1, J2, 1)
        jump(
            n,
            [(1, right, 0, 2, 0, (0, 0), (0, 1), lay.h[0], lay.k, 1.0)],
            [(-1, left, 1, 2, 0, (0, 1), (1, 1), lay.h[m - 1], lay.k, 1.0)],
        )
    if lay.periodic[1]:
        I2 = np.arange(m)
        above, below = lay.tri(I2, 0, 1), lay.tri(I2, n - 1, 0)
        jump(
            m,
            [(1, above, 1, 0, 2, (0, 0), (0, 1), lay.h, lay.k[0], 1.0)],
            [(-1, below, 0, 0, 2, (0, 1), (1, 1), lay.h, lay.k[n - 1], 1.0)],
        )
    # diagonals: I minus II, [S_nn] with n ⟂ (h, k): S_nn = (k² Sxx − 2 h k Sxy + h² Syy) / ℓ²
    l2 = H**2 + K**2
    terms = []
    for sign, tri in ((1, 0), (-1, 1)):
        tris = lay.tri(I, J, tri)
        for nx, ny, f in ((2, 0, K**2 / l2), (1, 1, -2 * H * K / l2), (0, 2, H**2 / l2)):
            terms.append((sign, tris, tri, nx, ny, (0, 0), (1, 1), H, K, f))
    jump(m * n, terms[:3], terms[3:])
    return acc.matrix()


def curvature_rows(layout: Layout) -> sp.csr_matrix:
    """``G2`` with ``E2(S) = ‖G2 p‖² = Σ_T ∫∫_T (Sxx² + 2 Sxy² + Syy²) dA``, the thin-plate energy.

    On each triangle the second derivatives of the cubic are linear, so their squares are
    integrated exactly by the rule of the three edge midpoints (weights ``area / 3``).  E2
    vanishes exactly on planes; beside the energy E it is the curvature term of
    :func:`~trispline_core.smooth` (``tension``), which fills wide voids the way minimum
    curvature does.
    """
    lay, m, n = layout, layout.m, layout.n
    acc = _Rows(lay)
    I, J = np.meshgrid(np.arange(m), np.arange(n), indexing="ij")
    H, K = lay.h[I], lay.k[J]
    for tri in (0, 1):
        tris = lay.tri(I, J, tri)
        for s, t in ((0.0, 0.5), (0.5, 1.0), (0.5, 0.5)):  # edge midpoints of (0,0), (0,1), (1,1)
            for nx, ny, c in ((2, 0, 1.0), (1, 1, 2.0), (0, 2, 1.0)):
                rows = acc.new(m * n)
                _derivative(acc, rows, tris, tri, nx, ny, s, t, H, K, np.sqrt(0.5 * H * K / 3.0 * c))
    return acc.matrix()


def c1_rows(layout: Layout) -> sp.csr_matrix:
    """One row per interior vertical and horizontal edge: the jump of the cross
    derivative at the edge midpoint, times the edge length (units of z).

    With the patches' shared node gradients the cross derivative is a quadratic
    along the edge that already agrees at both ends, so this row is zero iff S is
    C¹ across the edge (paper's conditions (5) and (6)).  The diagonals are
    handled by :func:`twist_map` (condition (7)).
    """
    lay, m, n = layout, layout.m, layout.n
    acc = _Rows(lay)
    if m > 1:
        I2, J2 = np.meshgrid(np.arange(1, m), np.arange(n), indexing="ij")
        rows = acc.new(I2.size)
        kk = lay.k[J2]
        _derivative(acc, rows, lay.tri(I2, J2, 0), 0, 1, 0, 0.0, 0.5, lay.h[I2], kk, kk)
        _derivative(acc, rows, lay.tri(I2 - 1, J2, 1), 1, 1, 0, 0.5, 1.0, lay.h[I2 - 1], kk, -kk)
    if n > 1:
        I2, J2 = np.meshgrid(np.arange(m), np.arange(1, n), indexing="ij")
        rows = acc.new(I2.size)
        hh = lay.h[I2]
        _derivative(acc, rows, lay.tri(I2, J2, 1), 1, 0, 1, 0.0, 0.5, hh, lay.k[J2], hh)
        _derivative(acc, rows, lay.tri(I2, J2 - 1, 0), 0, 0, 1, 0.5, 1.0, hh, lay.k[J2 - 1], -hh)
    if lay.periodic[0]:  # the seam x = x_0 = x_m: I_{0,j} against II_{m−1,j}
        J2 = np.arange(n)
        rows = acc.new(n)
        _derivative(acc, rows, lay.tri(0, J2, 0), 0, 1, 0, 0.0, 0.5, lay.h[0], lay.k, lay.k)
        _derivative(acc, rows, lay.tri(m - 1, J2, 1), 1, 1, 0, 0.5, 1.0, lay.h[m - 1], lay.k, -lay.k)
    if lay.periodic[1]:  # the seam y = y_0 = y_n: II_{i,0} against I_{i,n−1}
        I2 = np.arange(m)
        rows = acc.new(m)
        _derivative(acc, rows, lay.tri(I2, 0, 1), 1, 0, 1, 0.0, 0.5, lay.h, lay.k[0], lay.h)
        _derivative(acc, rows, lay.tri(I2, n - 1, 0), 0, 0, 1, 0.5, 1.0, lay.h, lay.k[n - 1], -lay.h)
    return acc.matrix()


#: Sides of the grid and, for each, the derivative across it and the triangle that carries it.
SIDES = ("left", "right", "bottom", "top")


def side_midpoint_rows(layout: Layout, side: str) -> sp.csr_matrix:
    """Rows giving the cross derivative (∂S/∂x on left/right, ∂S/∂y on bottom/top) at the
    midpoint of every edge of ``side``, acting on ``p`` (units of z per unit x or y).

    At the nodes it is the node parameter; between them it is, on each edge, a quadratic
    whose middle these rows read (triangle I_{0,j} on the left, II_{m−1,j} on the right,
    II_{i,0} at the bottom, I_{i,n−1} at the top).
    """
    lay, m, n = layout, layout.m, layout.n
    acc = _Rows(lay)
    if side in ("left", "right"):
        J = np.arange(n)
        rows = acc.new(n)
        if side == "left":
            _derivative(acc, rows, lay.tri(0, J, 0), 0, 1, 0, 0.0, 0.5, lay.h[0], lay.k, 1.0)
        else:
            _derivative(acc, rows, lay.tri(m - 1, J, 1), 1, 1, 0, 0.5, 1.0, lay.h[m - 1], lay.k, 1.0)
    else:
        I = np.arange(m)
        rows = acc.new(m)
        if side == "bottom":
            _derivative(acc, rows, lay.tri(I, 0, 1), 1, 0, 1, 0.0, 0.5, lay.h, lay.k[0], 1.0)
        else:
            _derivative(acc, rows, lay.tri(I, n - 1, 0), 0, 0, 1, 0.5, 1.0, lay.h, lay.k[n - 1], 1.0)
    return acc.matrix()


def seam_rows(layout: Layout) -> sp.csr_matrix:
    """Rows ``P q = 0`` (``q = (z, S10, S01)``) that make the nodes of a closed direction's
    last row (column) the first one's: node ``(i, j)`` equals node ``(i mod m, j mod n)``
    in every parameter, one row per parameter of every repeated node (none twice).

    With them and the seam rows of :func:`c1_rows`, S is C¹ across the seam.
    """
    lay, m, n, N = layout, layout.m, layout.n, layout.N
    I, J = np.meshgrid(np.arange(m + 1), np.arange(n + 1), indexing="ij")
    ci = I % m if lay.periodic[0] else I
    cj = J % n if lay.periodic[1] else J
    repeated = ((ci != I) | (cj != J)).ravel()
    own = np.flatnonzero(repeated)
    canon = (ci * (n + 1) + cj).ravel()[repeated]
    rows = np.arange(3 * own.size)
    cols_own = np.concatenate([own + r * N for r in range(3)])
    cols_can = np.concatenate([canon + r * N for r in range(3)])
    return sp.csr_matrix(
        (np.r_[np.ones(rows.size), -np.ones(rows.size)], (np.r_[rows, rows], np.r_[cols_own, cols_can])),
        shape=(rows.size, 3 * N),
    )


def twist_map(layout: Layout) -> sp.csr_matrix:
    """``T`` with ``p = T q``, ``q = (z, S10, S01)``: the cell twists from condition (7),

    ``S11(i,j) = 3 (f_{i+1,j+1} − f_{i,j+1} + f_ij − f_{i+1,j}) / (h k)
    + (S10(i+1,j) − S10(i+1,j+1)) / k + (S01(i,j+1) − S01(i+1,j+1)) / h``,

    which makes S C¹ across every diagonal (the gradient jump there is
    ``2τ(τ−1)`` times the residual of (7)).
    """
    lay, m, n, N = layout, layout.m, layout.n, layout.N
    nid = np.arange(N).reshape(m + 1, n + 1)
    h = np.broadcast_to(lay.h[:, None], (m, n)).ravel()
    k = np.broadcast_to(lay.k[None, :], (m, n)).ravel()
    c00, c01, c10, c11 = (a.ravel() for a in (nid[:-1, :-1], nid[:-1, 1:], nid[1:, :-1], nid[1:, 1:]))
    cols = np.stack([c11, c01, c00, c10, N + c10, N + c11, 2 * N + c01, 2 * N + c11], axis=1)
    hk = 3 / (h * k)
    vals = np.stack([hk, -hk, hk, -hk, 1 / k, -1 / k, 1 / h, -1 / h], axis=1)
    rows = np.repeat(np.arange(m * n), 8)
    twist = sp.csr_matrix((vals.ravel(), (rows, cols.ravel())), shape=(m * n, 3 * N))
    return sp.vstack([sp.identity(3 * N, format="csr"), twist], format="csr")


def node_spacing(t: np.ndarray) -> np.ndarray:
    """Per-node step of an axis: the mean of the steps on either side (the end steps at the ends)."""
    d = np.diff(t)
    return 0.5 * (np.r_[d[0], d] + np.r_[d, d[-1]])


#: Data this close to their least-squares quadratic (relative to their size) are that quadratic.
QUADRATIC_FLOOR = 1e-13


def quadratic_part(
    x: np.ndarray,
    y: np.ndarray,
    data: np.ndarray,
    weights: np.ndarray | None = None,
    periodic: tuple[bool, bool] = (False, False),
) -> np.ndarray:
    """``q = (z, S10, S01)`` of the least-squares quadratic through the nodes' data.

    E vanishes on it, so both solvers split it off and add it back exactly.  A closed
    direction keeps only the quadratics constant along it (the others are not closed).
    """
    cx, lx = 0.5 * (x[0] + x[-1]), 0.5 * (x[-1] - x[0])
    cy, ly = 0.5 * (y[0] + y[-1]), 0.5 * (y[-1] - y[0])
    u = (x - cx) / lx
    v = (y - cy) / ly
    U, V = np.meshgrid(u, v, indexing="ij")
    U, V = U.ravel(), V.ravel()
    B = np.stack([np.ones_like(U), U, V, U * U, U * V, V * V], axis=1)
    closed = [1, 3, 4] * periodic[0] + [2, 4, 5] * periodic[1]
    B[:, closed] = 0.0  # lstsq gives those coefficients 0
    if weights is None:
        a = np.linalg.lstsq(B, data.ravel(), rcond=None)[0]
    else:  # weighted (zero weights: voids, whatever their value)
        sw = np.sqrt(weights.ravel())
        a = np.linalg.lstsq(B * sw[:, None], np.where(sw > 0, data.ravel(), 0.0) * sw, rcond=None)[0]
    z0 = B @ a
    sx0 = (a[1] + 2 * a[3] * U + a[4] * V) / lx
    sy0 = (a[2] + a[4] * U + 2 * a[5] * V) / ly
    return np.r_[z0, sx0, sy0]


def twists_from_7(x, y, z, sx, sy) -> np.ndarray:
    """Cell twists by condition (7) (see :func:`twist_map`), from node arrays."""
    h = np.diff(x)[:, None]
    k = np.diff(y)[None, :]
    return (
        3 * (z[1:, 1:] - z[:-1, 1:] + z[:-1, :-1] - z[1:, :-1]) / (h * k)
        + (sx[1:, :-1] - sx[1:, 1:]) / k
        + (sy[:-1, 1:] - sy[1:, 1:]) / h
    )


def fill_twists(x: np.ndarray, y: np.ndarray, cell: np.ndarray, sx: np.ndarray, sy: np.ndarray) -> np.ndarray:
    """Twists at all nodes: cells' own, then (5) extended to the last column and (6) to the last row.

    ``S11(m, j) = 2 (S01(m,j) − S01(m−1,j)) / h_m − S11(m−1, j)`` and
    ``S11(i, n) = 2 (S10(i,n) − S10(i,n−1)) / k_n − S11(i, n−1)``; the corner takes the
    mean of the two ways.  Both are exact for cubics.
    """
    m, n = cell.shape
    h, k = x[-1] - x[-2], y[-1] - y[-2]
    sxy = np.empty((m + 1, n + 1))
    sxy[:m, :n] = cell
    sxy[m, :n] = 2 * (sy[m, :n] - sy[m - 1, :n]) / h - cell[m - 1, :]
    sxy[:m, n] = 2 * (sx[:m, n] - sx[:m, n - 1]) / k - cell[:, n - 1]
    via5 = 2 * (sy[m, n] - sy[m - 1, n]) / h - sxy[m - 1, n]
    via6 = 2 * (sx[m, n] - sx[m, n - 1]) / k - sxy[m, n - 1]
    sxy[m, n] = 0.5 * (via5 + via6)
    return sxy
