"""The data term of a least-squares fit on a spline grid: its normal equations, summed over points.

A fit on evenly spaced knots ``X = X_0 + H a``, ``Y = Y_0 + K b`` (the spline grid, which
need not be the data's) minimises ``Σ_k w_k (S(x_k, y_k) − z_k)² + λ E(S)`` over the node
elements ``g`` of :mod:`.local_basis`.  A point in cell ``(i, j)`` at local coordinates
``(s, t)`` has the value ``S = Σ c_ab g(i+a, j+b)`` over the 3 × 3 node elements ``a, b ∈
{0, 1, 2}`` around its cell (:func:`point_coefficients`: the paper's ten basis functions
times the local basis' node maps), so the data term is a quadratic in ``g`` whose Hessian
is a 5 × 5 stencil per node element:

    D[a, b, 2 + p, 2 + q] = Σ_k w_k c_k(a, b) c_k(a + p, b + q),     r[a, b] = Σ_k w_k z_k c_k(a, b)

:class:`DataTerm` holds these sums and the moments of the data's least-squares quadratic
(split off first, so that quadratics are reproduced to rounding: the energy vanishes on
them).  Every field is a sum over points, so data arrive in chunks
(:meth:`DataTerm.add`), and two data terms of disjoint points add (``a + b``): the
reduction a map-reduce engine (dask) needs.  One compiled pass per chunk, about 100
flops per point, memory independent of the number of points.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba as nb
import numpy as np

from ..compiled import njit
from ..scheme.basis import phi1, phi2, phi3, phi4, phi5, phi6, phi7, phi8, phi9, phi10

__all__ = ["DataTerm", "point_coefficients", "SplineGrid"]

_JIT = dict(cache=True, nogil=True, error_model="numpy")

_phi = [njit(inline="always", **_JIT)(f) for f in (phi1, phi2, phi3, phi4, phi5, phi6, phi7, phi8, phi9, phi10)]
_p1, _p2, _p3, _p4, _p5, _p6, _p7, _p8, _p9, _p10 = _phi


@dataclass(frozen=True)
class SplineGrid:
    """Evenly spaced knots: ``m × n`` cells of size ``h × k`` from ``(x0, y0)`` to ``(x1, y1)``.

    ``x1``, ``y1`` (default ``x0 + h m``, ``y0 + k n``) are the last knots exactly as given
    (:meth:`from_axes` keeps the axes' own ends, so that a spline fitted on knots that end at the
    data's last node contains that node, whatever ``x0 + h m`` rounds to).
    """

    x0: float
    y0: float
    h: float
    k: float
    m: int
    n: int
    x1: float | None = None
    y1: float | None = None

    @classmethod
    def from_axes(cls, x: np.ndarray, y: np.ndarray) -> SplineGrid:
        m, n = len(x) - 1, len(y) - 1
        x0, x1, y0, y1 = float(x[0]), float(x[-1]), float(y[0]), float(y[-1])
        return cls(x0, y0, (x1 - x0) / m, (y1 - y0) / n, m, n, x1, y1)

    @property
    def x(self) -> np.ndarray:
        x = self.x0 + self.h * np.arange(self.m + 1.0)
        x[-1] = self.x0 + self.h * self.m if self.x1 is None else self.x1
        return x

    @property
    def y(self) -> np.ndarray:
        y = self.y0 + self.k * np.arange(self.n + 1.0)
        y[-1] = self.y0 + self.k * self.n if self.y1 is None else self.y1
        return y

    @property
    def shape_g(self) -> tuple[int, int]:
        return self.m + 2, self.n + 2


@njit(inline="always", **_JIT)
def _coefficients(s, t, G):
    """``G[a, b]``: the value at local ``(s, t)`` of node element ``(i + a, j + b)`` (3 × 3)."""
    # node parameters' coefficients per node (P, Q) of the cell: value, h S10, k S01; and the twist
    z00 = z01 = z10 = z11 = 0.0
    a00 = a01 = a10 = a11 = 0.0
    b00 = b01 = b10 = b11 = 0.0
    if t >= s:  # triangle I: nodes (0,0), (0,1), (1,1)
        z00 = _p1(t)
        z01 = _p2(s, t)
        z11 = _p3(s)
        a00 = _p4(s, t)
        a01 = _p6(s, t)
        a11 = _p8(s)
        b00 = _p5(t)
        b01 = _p7(s, t)
        b11 = _p9(s, t)
        tw = _p10(s, t)
    else:  # triangle II: nodes (0,0), (1,0), (1,1)
        z00 = _p1(s)
        z10 = _p2(t, s)
        z11 = _p3(t)
        a00 = _p5(s)
        a10 = _p7(t, s)
        a11 = _p9(t, s)
        b00 = _p4(t, s)
        b10 = _p6(t, s)
        b11 = _p8(t)
        tw = _p10(t, s)
    for a in range(3):
        for b in range(3):
            G[a, b] = 0.0
    zs = ((z00, a00, b00), (z01, a01, b01), (z10, a10, b10), (z11, a11, b11))
    for node in range(4):
        P = node // 2
        Q = node % 2
        cz, ca, cb = zs[node]
        # z = (g00 + g11)/3 + (g10 + g01)/6;  h S10 = (g10 + g11 − g00 − g01)/2;  k S01 = (g01 + g11 − g00 − g10)/2
        G[P, Q] += cz / 3.0 - 0.5 * ca - 0.5 * cb
        G[P + 1, Q + 1] += cz / 3.0 + 0.5 * ca + 0.5 * cb
        G[P + 1, Q] += cz / 6.0 + 0.5 * ca - 0.5 * cb
        G[P, Q + 1] += cz / 6.0 - 0.5 * ca + 0.5 * cb
    # the cell's twist h k S11 = g00 − g10 − g01 + g11
    G[0, 0] += tw
    G[1, 1] += tw
    G[1, 0] -= tw
    G[0, 1] -= tw


@njit(**_JIT)
def _locate(u, v, m, n, out_i, out_j, out_s, out_t):
    for p in range(u.shape[0]):
        i = int(np.floor(u[p]))
        j = int(np.floor(v[p]))
        i = min(max(i, 0), m - 1)
        j = min(max(j, 0), n - 1)
        out_i[p] = i
        out_j[p] = j
        out_s[p] = u[p] - i
        out_t[p] = v[p] - j


#: A point this close (in cell units) to a cell's side counts for the cell beyond it too.
_ON_SIDE = 1e-9


@njit(parallel=True, **_JIT)
def _accumulate(u, v, z, w, m, n, D, r, C, Mbb, Mbz, szz, sw, cells, nthreads):
    """Add the points' sums into per-thread buffers (first axis) of every output."""
    npts = u.shape[0]
    d = z.shape[1]
    chunk = (npts + nthreads - 1) // nthreads
    for th in nb.prange(nthreads):
        G = np.empty((3, 3))
        b = np.empty(6)
        lo = th * chunk
        hi = min(npts, lo + chunk)
        for p in range(lo, hi):
            wp = w[p]
            if wp == 0.0:
                continue
            i = int(np.floor(u[p]))
            j = int(np.floor(v[p]))
            i = min(max(i, 0), m - 1)
            j = min(max(j, 0), n - 1)
            s = u[p] - i
            t = v[p] - j
            _coefficients(s, t, G)
            # the cells whose closure holds the point (a point on a side or a node serves each)
            i0 = i - 1 if (s < _ON_SIDE and i > 0) else i
            i1 = i + 1 if (s > 1.0 - _ON_SIDE and i < m - 1) else i
            j0 = j - 1 if (t < _ON_SIDE and j > 0) else j
            j1 = j + 1 if (t > 1.0 - _ON_SIDE and j < n - 1) else j
            for ci in range(i0, i1 + 1):
                for cj in range(j0, j1 + 1):
                    cells[th, ci, cj] += 1.0
            # monomials of the quadratic, in [-1, 1] over the grid
            uu = 2.0 * u[p] / m - 1.0
            vv = 2.0 * v[p] / n - 1.0
            b[0] = 1.0
            b[1] = uu
            b[2] = vv
            b[3] = uu * uu
            b[4] = uu * vv
            b[5] = vv * vv
            for a0 in range(3):
                for b0 in range(3):
                    ga = wp * G[a0, b0]
                    if ga == 0.0:
                        continue
                    for a1 in range(3):
                        for b1 in range(3):
                            D[th, i + a0, j + b0, 2 + a1 - a0, 2 + b1 - b0] += ga * G[a1, b1]
                    for c in range(d):
                        r[th, i + a0, j + b0, c] += ga * z[p, c]
                    for q in range(6):
                        C[th, i + a0, j + b0, q] += ga * b[q]
            for q0 in range(6):
                for q1 in range(6):
                    Mbb[th, q0, q1] += wp * b[q0] * b[q1]
                for c in range(d):
                    Mbz[th, q0, c] += wp * b[q0] * z[p, c]
            for c in range(d):
                szz[th, c] += wp * z[p, c] * z[p, c]
            sw[th, 0] += wp
            sw[th, 1] += 1.0


def point_coefficients(s: float, t: float) -> np.ndarray:
    """The 3 × 3 values at local ``(s, t)`` of a cell of the node elements around it (``G[a, b]``
    for element ``(i + a, j + b)``), in grid units."""
    G = np.empty((3, 3))
    _coefficients(float(s), float(t), G)
    return G


class DataTerm:
    """The normal equations of ``Σ w (S − z)²`` on a :class:`SplineGrid`, summed over points.

    Fields (sums over the points added so far, ``g`` the ``(m+2) × (n+2)`` node elements):
    ``D`` ``(m+2, n+2, 5, 5)`` the Hessian stencil, ``r`` ``(m+2, n+2, d)`` the right-hand side,
    ``C`` ``(m+2, n+2, 6)`` the node elements against the six monomials of the quadratic,
    ``Mbb`` (6, 6) and ``Mbz`` (6, d) the quadratic's normal equations, ``szz`` (d,) the
    weighted sum of squares, ``weight`` the sum of weights, ``count`` the points with
    weight > 0 and ``cells`` (m, n) the points with weight > 0 in each cell's closure (a point
    on a side or at a node counts for every cell it touches).  ``d`` is 1 for scalar data.
    """

    def __init__(self, grid: SplineGrid, dims: int = 1):
        self.grid = grid
        self.dims = dims
        M, N = grid.shape_g
        self.D = np.zeros((M, N, 5, 5))
        self.r = np.zeros((M, N, dims))
        self.C = np.zeros((M, N, 6))
        self.Mbb = np.zeros((6, 6))
        self.Mbz = np.zeros((6, dims))
        self.szz = np.zeros(dims)
        self.weight = 0.0
        self.count = 0
        self.cells = np.zeros((grid.m, grid.n))

    def add(self, x, y, z, w=None) -> DataTerm:
        """Add points ``(x, y)`` (1-D, inside the grid up to rounding) with values ``z`` ((N,) or
        (N, d)) and weights ``w`` (None: 1); returns self."""
        g = self.grid
        u = (np.asarray(x, dtype=float) - g.x0) / g.h
        v = (np.asarray(y, dtype=float) - g.y0) / g.k
        zz = np.asarray(z, dtype=float)
        zz = zz.reshape(zz.shape[0], -1) if zz.ndim > 1 else zz[:, None]
        ww = np.ones(u.shape[0]) if w is None else np.asarray(w, dtype=float)
        threads = max(1, min(nb.get_num_threads(), (u.shape[0] + 99_999) // 100_000))
        M, N = g.shape_g
        bufs = [
            np.zeros((threads,) + shape)
            for shape in (
                (M, N, 5, 5),
                (M, N, self.dims),
                (M, N, 6),
                (6, 6),
                (6, self.dims),
                (self.dims,),
                (2,),
                (g.m, g.n),
            )
        ]
        _accumulate(
            np.ascontiguousarray(u),
            np.ascontiguousarray(v),
            np.ascontiguousarray(zz),
            np.ascontiguousarray(ww),
            g.m,
            g.n,
            *bufs,
            threads,
        )
        D, r, C, Mbb, Mbz, szz, sw, cells = (b.sum(axis=0) for b in bufs)
        self.cells += cells
        self.D += D
        self.r += r
        self.C += C
        self.Mbb += Mbb
        self.Mbz += Mbz
        self.szz += szz
        self.weight += float(sw[0])
        self.count += int(round(sw[1]))
        return self

    def scaled(self, factor: float) -> DataTerm:
        """The same points with every weight multiplied by ``factor`` (each sum but the counts is linear in
        the weights)."""
        out = DataTerm(self.grid, self.dims)
        for name in ("D", "r", "C", "Mbb", "Mbz", "szz"):
            setattr(out, name, getattr(self, name) * factor)
        out.weight = self.weight * factor
        out.count, out.cells = self.count, self.cells.copy()
        return out

    def void_cells(self) -> np.ndarray:
        """Cells with no data in them or in the cells around them (the 3 × 3 block), (m, n) bool:
        where the curvature term of :mod:`.least_squares` acts."""
        empty = self.cells == 0
        padded = np.pad(empty, 1, constant_values=True)
        m, n = empty.shape
        out = np.ones_like(empty)
        for a in range(3):
            for b in range(3):
                out &= padded[a : a + m, b : b + n]
        return out

    def __add__(self, other: DataTerm) -> DataTerm:
        if other.grid != self.grid or other.dims != self.dims:
            raise ValueError("data terms of different spline grids or value sizes do not add")
        out = DataTerm(self.grid, self.dims)
        for name in ("D", "r", "C", "Mbb", "Mbz", "szz", "cells"):
            setattr(out, name, getattr(self, name) + getattr(other, name))
        out.weight = self.weight + other.weight
        out.count = self.count + other.count
        return out
