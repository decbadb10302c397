"""The smoothing operator ``K = Zᵀ W Z + λ Bᵀ H B`` on the node elements of :mod:`.local_basis`.

Two implementations of the same matrix, in grid units:

* :class:`Operator` — exact and general: the basis map, the energy kernels of
  :mod:`.energy_kernels` (``H``) and the adjoint, one after the other.  It is the
  reference and builds the stencil table below.
* :class:`StencilOperator` — the fast path.  On a uniform grid the energy part
  of ``K`` is a 7 × 7 stencil in the interior; near the sides and corners it
  differs, but only by the distance to each side (up to :data:`MARGIN`).  So
  ``K``'s energy rows are a table ``TABLE[ca, cb, 7, 7]`` over the classes of
  node positions, measured once on a small grid with :class:`Operator`, and
  applied by one compiled loop; the data part ``Zᵀ W Z`` (a 2 × 2 stencil with
  the node weights) is applied beside it.  Both give the same numbers to
  rounding (``tests/core/fitting/test_smoothing.py``).

:func:`energy_matrix` assembles the same table as a sparse matrix (the coarse
grid of the preconditioner).
"""

from __future__ import annotations

import numba as nb
import numpy as np
import scipy.sparse as sp

from ..compiled import njit
from .energy_kernels import energy_apply
from .local_basis import LocalBasis

__all__ = [
    "Operator",
    "StencilOperator",
    "energy_table",
    "curvature_table",
    "energy_matrix",
    "value_map",
    "MARGIN",
    "RADIUS",
]

_JIT = dict(cache=True, nogil=True, error_model="numpy")

#: Half-width of the energy stencil of one node element (its support is 2 × 2 cells and
#: the Hessian jumps couple neighbouring cells).
RADIUS = 3
#: Rows at this distance from a side (in node elements) or more have the interior stencil.
MARGIN = 6
_SMALL = 2 * MARGIN + 1  # node elements per side of the grid the table is measured on


class Operator:
    """``K g = Zᵀ W Z g + λ Bᵀ H B g`` (exact, matrix-free, any size), ``g`` flat ``(m+2)(n+2)``."""

    def __init__(self, m: int, n: int, w: np.ndarray, lam: float, sides: bool = False, ridges: bool = False):
        self.basis = LocalBasis(m, n, sides, ridges)
        self.m, self.n = m, n
        self.w = w
        self.lam = float(lam)
        self.xg = np.arange(m + 1.0)
        self.yg = np.arange(n + 1.0)
        self._work = (np.empty((m, n, 2, 10)), np.empty((m, n, 2, 10)), np.empty((m, n, 6)))
        self._grad = tuple(np.empty((m + 1, n + 1)) for _ in range(4))

    def __call__(self, c: np.ndarray, data: bool = True) -> np.ndarray:
        out = np.empty(self.basis.size)
        z, sx, sy, t = self.basis.parameters(c)
        energy_apply(self.xg, self.yg, z, sx, sy, t, self._work, self._grad)
        gz, gsx, gsy, gt = self._grad
        gz *= self.lam
        gsx *= self.lam
        gsy *= self.lam
        gt *= self.lam
        if data:
            gz += self.w * z
        return self.basis.adjoint(gz, gsx, gsy, gt, out)

    def rhs(self, d: np.ndarray) -> np.ndarray:
        """``Zᵀ W d``."""
        out = np.empty(self.basis.size)
        zero = np.zeros_like(d)
        return self.basis.adjoint(self.w * d, zero, zero, zero, out)


_TABLE: list = []


def energy_table() -> np.ndarray:
    """``TABLE[ca, cb, RADIUS + p, RADIUS + q]``: the energy coupling of a node element of
    class ``(ca, cb)`` with its neighbour ``(p, q)`` steps away (see :func:`classes`)."""
    if not _TABLE:
        cells = _SMALL - 2
        op = Operator(cells, cells, np.zeros((cells + 1, cells + 1)), 1.0)
        size = _SMALL * _SMALL
        K = np.empty((size, size))
        e = np.zeros(size)
        for col in range(size):
            e[col] = 1.0
            K[:, col] = op(e, data=False)
            e[col] = 0.0
        K = K.reshape(_SMALL, _SMALL, _SMALL, _SMALL)
        r = RADIUS
        table = np.zeros((_SMALL, _SMALL, 2 * r + 1, 2 * r + 1))
        for a in range(_SMALL):
            for b in range(_SMALL):
                for p in range(-r, r + 1):
                    for q in range(-r, r + 1):
                        if 0 <= a + p < _SMALL and 0 <= b + q < _SMALL:
                            table[a, b, p + r, q + r] = K[a, b, a + p, b + q]
        _TABLE.append(table)
    return _TABLE[0]


def _table_of(K: np.ndarray) -> np.ndarray:
    """The stencil table of a matrix ``K`` on the node elements of the small grid (``_SMALL²``)."""
    K = K.reshape(_SMALL, _SMALL, _SMALL, _SMALL)
    r = RADIUS
    table = np.zeros((_SMALL, _SMALL, 2 * r + 1, 2 * r + 1))
    for a in range(_SMALL):
        for b in range(_SMALL):
            for p in range(-r, r + 1):
                for q in range(-r, r + 1):
                    if 0 <= a + p < _SMALL and 0 <= b + q < _SMALL:
                        table[a, b, p + r, q + r] = K[a, b, a + p, b + q]
    return table


_CURVATURE: list = []


def curvature_table() -> np.ndarray:
    """The stencil table (as :func:`energy_table`) of the curvature energy E2 of
    :func:`.energy.curvature_rows` on the node elements, in grid units."""
    if not _CURVATURE:
        from .energy import Layout, curvature_rows

        cells = _SMALL - 2
        basis = LocalBasis(cells, cells, False, False)
        size = _SMALL * _SMALL
        lay = Layout(np.arange(cells + 1.0), np.arange(cells + 1.0))
        B = np.empty((lay.size, size))
        e = np.zeros(size)
        for col in range(size):
            e[col] = 1.0
            z, sx, sy, t = basis.parameters(e)
            B[:, col] = np.r_[z.ravel(), sx.ravel(), sy.ravel(), t[:cells, :cells].ravel()]
            e[col] = 0.0
        GB = curvature_rows(lay) @ B
        _CURVATURE.append(_table_of(GB.T @ GB))
    return _CURVATURE[0]


def classes(size: int) -> np.ndarray:
    """The table row of each of ``size`` node elements along an axis (``size >= 2 MARGIN + 1``)."""
    a = np.arange(size)
    return np.where(a < MARGIN, a, np.where(a >= size - MARGIN, a - (size - _SMALL), MARGIN))


@njit(inline="always", **_JIT)
def _data_part(wz, a, b, M, N):
    """``(Zᵀ W z)`` at node element ``(a, b)``: it is corner (p, q) of node (a − p, b − q)."""
    d = 0.0
    for p in range(2):
        i = a - p
        if i < 0 or i >= M - 1:
            continue
        for q in range(2):
            j = b - q
            if j < 0 or j >= N - 1:
                continue
            d += wz[i, j] / 3.0 if p == q else wz[i, j] / 6.0
    return d


@njit(inline="always", **_JIT)
def _edge_node(g, table, ia, ib, a, b, r, M, N, lam, wz):
    """``(K g)`` at a node element within :data:`MARGIN` of a side: its row of the table,
    neighbours outside the grid left out."""
    acc = 0.0
    for p in range(-r, r + 1):
        aa = a + p
        if aa < 0 or aa >= M:
            continue
        for q in range(-r, r + 1):
            bb = b + q
            if bb < 0 or bb >= N:
                continue
            acc += table[ia, ib, p + r, q + r] * g[aa, bb]
    return lam * acc + _data_part(wz, a, b, M, N)


@njit(inline="always", **_JIT)
def _interior(lam, acc, wz, a, b):
    """``(K g)`` at an interior node element from its energy sum ``acc`` (no bounds to check;
    the data part's two terms added one after the other, as the edge rows' rule adds them)."""
    return lam * acc + (wz[a, b] + wz[a - 1, b - 1]) / 3.0 + (wz[a - 1, b] + wz[a, b - 1]) / 6.0


@njit(parallel=True, **_JIT)
def _apply(g, table, ca, cb, lam, w, wz, out):
    """``out = K g`` by the stencil table.

    In the interior, four neighbouring node elements are summed at once: four independent
    chains of the same 49 products in the same order (each sum's rounding is the single
    node's, so the bits are the one-at-a-time loop's), which the processor overlaps where
    one chain would wait on its own additions (docs/measurements.md has the times).
    """
    M, N = g.shape
    r = (table.shape[2] - 1) // 2
    inner = table.shape[0] // 2
    width = 2 * r + 1
    for i in nb.prange(M - 1):
        for j in range(N - 1):
            wz[i, j] = w[i, j] * ((g[i, j] + g[i + 1, j + 1]) / 3.0 + (g[i + 1, j] + g[i, j + 1]) / 6.0)
    st = table[inner, inner]
    for a in nb.prange(M):
        ia = ca[a]
        if a < inner or a >= M - inner:
            for b in range(N):
                out[a, b] = _edge_node(g, table, ia, cb[b], a, b, r, M, N, lam, wz)
            continue
        for b in range(inner):
            out[a, b] = _edge_node(g, table, ia, cb[b], a, b, r, M, N, lam, wz)
        for b in range(N - inner, N):
            out[a, b] = _edge_node(g, table, ia, cb[b], a, b, r, M, N, lam, wz)
        b = inner
        while b + 4 <= N - inner:  # the interior stencil, four node elements at a time
            acc0 = 0.0
            acc1 = 0.0
            acc2 = 0.0
            acc3 = 0.0
            for p in range(width):
                row = g[a + p - r]
                for q in range(width):
                    c = st[p, q]
                    o = b + q - r
                    acc0 += c * row[o]
                    acc1 += c * row[o + 1]
                    acc2 += c * row[o + 2]
                    acc3 += c * row[o + 3]
            out[a, b] = _interior(lam, acc0, wz, a, b)
            out[a, b + 1] = _interior(lam, acc1, wz, a, b + 1)
            out[a, b + 2] = _interior(lam, acc2, wz, a, b + 2)
            out[a, b + 3] = _interior(lam, acc3, wz, a, b + 3)
            b += 4
        while b < N - inner:
            acc = 0.0
            for p in range(width):
                for q in range(width):
                    acc += st[p, q] * g[a + p - r, b + q - r]
            out[a, b] = _interior(lam, acc, wz, a, b)
            b += 1


class StencilOperator:
    """The same ``K`` as :class:`Operator`, by the stencil table (grids of at least
    ``2 MARGIN − 1`` cells per axis)."""

    def __init__(self, m: int, n: int, w: np.ndarray, lam: float):
        if min(m, n) + 2 < _SMALL:
            raise ValueError(f"StencilOperator needs at least {_SMALL - 2} cells per axis, got {m}×{n}")
        self.m, self.n = m, n
        self.shape = (m + 2, n + 2)
        self.size = (m + 2) * (n + 2)
        self.w = np.ascontiguousarray(w, dtype=float)
        self.lam = float(lam)
        self.table = energy_table()
        self.ca, self.cb = classes(m + 2), classes(n + 2)
        self._wz = np.empty((m + 1, n + 1))
        self.basis = LocalBasis(m, n, False, False)

    def __call__(self, c: np.ndarray) -> np.ndarray:
        out = np.empty(self.shape)
        _apply(c.reshape(self.shape), self.table, self.ca, self.cb, self.lam, self.w, self._wz, out)
        return out.ravel()

    def rhs(self, d: np.ndarray) -> np.ndarray:
        """``Zᵀ W d``."""
        wd = self.w * d
        out = np.zeros(self.shape)
        out[:-1, :-1] += wd / 3.0
        out[1:, 1:] += wd / 3.0
        out[1:, :-1] += wd / 6.0
        out[:-1, 1:] += wd / 6.0
        return out.ravel()


def value_map(m: int, n: int) -> sp.csr_matrix:
    """``Z``: node values ``(m+1)(n+1)`` of the node elements ``(m+2)(n+2)`` (sparse)."""
    a, b = np.meshgrid(np.arange(m + 1), np.arange(n + 1), indexing="ij")
    node = (a * (n + 1) + b).ravel()
    gid = np.arange((m + 2) * (n + 2)).reshape(m + 2, n + 2)
    coef = {(0, 0): 1 / 3, (1, 1): 1 / 3, (1, 0): 1 / 6, (0, 1): 1 / 6}
    rows = np.concatenate([node] * 4)
    cols = np.concatenate([gid[a + p, b + q].ravel() for p, q in coef])
    vals = np.concatenate([np.full(node.size, v) for v in coef.values()])
    return sp.csr_matrix((vals, (rows, cols)), shape=((m + 1) * (n + 1), (m + 2) * (n + 2)))


def energy_matrix(m: int, n: int, table: np.ndarray | None = None) -> sp.csr_matrix:
    """The energy part ``Bᵀ H B`` of ``K`` as a sparse matrix, from the stencil table (or from
    ``table``, e.g. :func:`curvature_table`)."""
    table = energy_table() if table is None else table
    M, N = m + 2, n + 2
    ca, cb = classes(M), classes(N)
    A, B = np.meshgrid(np.arange(M), np.arange(N), indexing="ij")
    rows, cols, vals = [], [], []
    r = RADIUS
    for p in range(-r, r + 1):
        for q in range(-r, r + 1):
            ok = (A + p >= 0) & (A + p < M) & (B + q >= 0) & (B + q < N)
            v = table[ca[A[ok]], cb[B[ok]], p + r, q + r]
            keep = v != 0
            rows.append((A[ok] * N + B[ok])[keep])
            cols.append(((A[ok] + p) * N + B[ok] + q)[keep])
            vals.append(v[keep])
    return sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(M * N, M * N))
