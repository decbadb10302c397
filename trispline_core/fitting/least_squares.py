"""Least squares plus λ·energy on evenly spaced knots, from a :class:`~.data_term.DataTerm`.

The spline grid (the knots) is the caller's: coarser than the data (a compact part within
a tolerance), finer (accuracy beyond the data's step), or the data's own.  The fit
minimises, over the node elements ``g`` of :mod:`.local_basis` (every one exactly C¹),

    J(g) = Σ_k w_k (S(x_k, y_k) − z_k)² + λ E(S)

with E the energy of :mod:`.energy` in grid units of the spline grid (the mean cell is
the unit square).  The data's weighted least-squares quadratic is split off first (E
vanishes on it), so quadratics are reproduced to rounding.  The normal equations

    (D + λ E) g = r − C a

(``D``, ``r``, ``C`` the data term's stencil sums, ``a`` the quadratic) are solved by a
sparse factorisation in nested-dissection order up to :data:`DIRECT_MAX_ELEMENTS` node
elements, and by conjugate gradients beyond, preconditioned with the DCT of the interior
operator plus a Galerkin coarse-grid correction and an exact solve where data are missing
(:class:`Preconditioner`), which follows the data wherever they are (dense, sparse or absent).
"""

from __future__ import annotations

import math
import threading
import time
from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np
import scipy.fft as fft
import scipy.sparse as sp

from ..errors import ConvergenceError, FitError
from .cg import SolverInfo
from .data_term import DataTerm, SplineGrid
from .energy import fill_twists, twists_from_7
from .local_basis import LocalBasis
from .ordering import grid_points, nested_dissection, spd_solver
from .smoothing import _chaikin, _fast_length, dct_symbol, interior_stencils
from .smoothing_operator import MARGIN, RADIUS, Operator, curvature_table, energy_matrix, energy_table

__all__ = [
    "LeastSquaresFit",
    "solve_least_squares",
    "gcv_least_squares",
    "void_energy",
    "DIRECT_MAX_ELEMENTS",
    "TOL",
    "MAXITER",
    "VOID_CURVATURE",
    "PROBES",
]


#: Up to this many node elements the normal equations are factorised (SuperLU, nested
#: dissection); beyond, preconditioned CG.  ``benchmarks/bench_compact.py`` measures both.
DIRECT_MAX_ELEMENTS = 40_000
#: Relative residual at which CG stops.
TOL = 1e-9
#: Most CG iterations before :class:`~trispline_core.ConvergenceError`.
MAXITER = 3000
#: Weight of the curvature energy E2 (:func:`.energy.curvature_rows`, grid units) in the cells
#: without data (:meth:`.data_term.DataTerm.void_cells`).  The third-derivative energy alone
#: extrapolates a wide void like a polynomial; with E2 there the void fills the way minimum
#: curvature does, while the fit where there are data is unchanged (those cells keep E alone).
#: Measured (``benchmarks/bench_compact.py --voids``): a 40 × 40 block of the 344 × 403 DEM
#: fills at 128 m RMS without it, and at about 47–50 m with 10 (1 to 100 all beat GMT's 60 m).
VOID_CURVATURE = 10.0

_CELL_E2: list = []


def _cell_curvature() -> np.ndarray:
    """The curvature energy of one cell on its 3 × 3 node elements (9 × 9, grid units); the same
    block for every cell of an evenly spaced grid."""
    if not _CELL_E2:
        from .energy import Layout, curvature_rows

        basis = LocalBasis(1, 1, False, False)
        lay = Layout(np.arange(2.0), np.arange(2.0))
        B = np.empty((lay.size, 9))
        e = np.zeros(9)
        for c in range(9):
            e[c] = 1.0
            z, sx, sy, t = basis.parameters(e)
            B[:, c] = np.r_[z.ravel(), sx.ravel(), sy.ravel(), t[:1, :1].ravel()]
            e[c] = 0.0
        GB = curvature_rows(lay) @ B
        _CELL_E2.append(GB.T @ GB)
    return _CELL_E2[0]


def void_energy(voids: np.ndarray, weight: float) -> sp.csr_matrix | None:
    """``weight`` times the curvature energy of the cells marked in ``voids`` (m, n), on the
    node elements (sparse), or None when no cell is marked."""
    if weight == 0 or not voids.any():
        return None
    m, n = voids.shape
    N = n + 2
    blk = _cell_curvature()
    I, J = np.nonzero(voids)
    loc = [(a, b) for a in range(3) for b in range(3)]
    rows, cols, vals = [], [], []
    for p, (a, b) in enumerate(loc):
        for q, (c, d) in enumerate(loc):
            if blk[p, q] != 0.0:
                rows.append((I + a) * N + (J + b))
                cols.append((I + c) * N + (J + d))
                vals.append(np.full(I.size, weight * blk[p, q]))
    size = (m + 2) * N
    return sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(size, size))


@dataclass
class LeastSquaresFit:
    """Node parameters of a least-squares fit on a spline grid, and what the solve did."""

    x: np.ndarray
    y: np.ndarray
    z: np.ndarray
    sx: np.ndarray
    sy: np.ndarray
    sxy: np.ndarray
    info: SolverInfo
    objective: float
    """Σ w (S − z)² at the data (the data term of J, from the normal equations)."""


def _table(curvature: float) -> np.ndarray:
    """The stencil table of ``E + curvature · E2`` on the node elements."""
    return energy_table() if curvature == 0 else energy_table() + curvature * curvature_table()


_SHARED = threading.local()


@contextmanager
def shared_energy():
    """Within it, :func:`_energy` builds the energy of each spline grid once: the solves of one
    fit (GCV, the refill of the voids, held-out blocks, the fit) share it.  Outside, nothing is
    kept (the matrix of a big grid is large)."""
    outer = getattr(_SHARED, "cache", None)
    if outer is None:
        _SHARED.cache = {}
    try:
        yield
    finally:
        if outer is None:
            _SHARED.cache = None


def _energy(m: int, n: int, curvature: float = 0.0) -> sp.csr_matrix:
    """The energy's Hessian ``E + curvature · E2`` on the node elements (grid units), sparse
    (shared within :func:`shared_energy`)."""
    cache = getattr(_SHARED, "cache", None)
    if cache is None:
        return _build_energy(m, n, curvature)
    key = (m, n, float(curvature))
    if key not in cache:
        cache[key] = _build_energy(m, n, curvature)
    return cache[key]


def _build_energy(m: int, n: int, curvature: float) -> sp.csr_matrix:
    if min(m, n) + 2 >= 2 * MARGIN + 1:
        return energy_matrix(m, n, _table(curvature))
    if curvature:
        raise ValueError("a curvature term needs at least 11 cells per axis of the spline grid")
    op = Operator(m, n, np.zeros((m + 1, n + 1)), 1.0)
    size = (m + 2) * (n + 2)
    cols = []
    e = np.zeros(size)
    for c in range(size):
        e[c] = 1.0
        cols.append(op(e, data=False))
        e[c] = 0.0
    K = np.array(cols).T
    K[np.abs(K) < 1e-14 * np.abs(K).max()] = 0.0
    return sp.csr_matrix(0.5 * (K + K.T))


def _data_matrix(D: np.ndarray) -> sp.csr_matrix:
    """The stencil sums ``D[a, b, 2 + p, 2 + q]`` as a sparse matrix on the flat node elements."""
    M, N = D.shape[:2]
    A, B = np.meshgrid(np.arange(M), np.arange(N), indexing="ij")
    rows, cols, vals = [], [], []
    for p in range(-2, 3):
        for q in range(-2, 3):
            ok = (A + p >= 0) & (A + p < M) & (B + q >= 0) & (B + q < N)
            v = D[:, :, 2 + p, 2 + q][ok]
            keep = v != 0
            rows.append((A[ok] * N + B[ok])[keep])
            cols.append(((A[ok] + p) * N + B[ok] + q)[keep])
            vals.append(v[keep])
    return sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(M * N, M * N))


#: Node elements whose data weight is below this fraction of the median element's are *weak*
#: (in or beside a void); with :data:`WEAK_MARGIN` elements around them they are solved exactly
#: inside the preconditioner (:class:`Preconditioner`).
WEAK_FRACTION = 0.25
#: Elements added around the weak ones, each way (the energy stencil's radius and one more).
WEAK_MARGIN = RADIUS + 1
#: The exact solve on the weak elements is built up to this many of them (beyond, it is left out).
WEAK_MAX_ELEMENTS = 60_000


class Preconditioner:
    """DCT-II of the interior operator, a Galerkin coarse-grid correction and an exact solve
    on the weak elements (additive).

    The DCT diagonalises the part of the mean interior stencil (data and energy) that is
    even in both axes; the coarse problem ``Pᵀ K P`` (``P`` the node elements' refinement
    by Chaikin's rule, ``2**levels`` times) carries what the mean misses: boundary layers,
    and data that are dense in one place and absent in another.  Where the data are absent
    (a void) the operator is λ·energy alone, which the mean data term overstates by orders of
    magnitude; there ``K`` restricted to the weak elements and a margin around them is
    factorised and its solve added (one-level additive Schwarz).  On the DEM with a 40 × 40
    void this takes CG from 202 iterations to 42 at λ = 1e-3, and from no convergence in 3 000
    to 291 at λ = 1e-6, about what the grid takes without the void
    (``python benchmarks/bench_compact.py --voids`` times the whole fit).
    """

    def __init__(
        self, K: sp.csr_matrix, D: np.ndarray, lam: float, m: int, n: int, levels: int, curvature: float = 0.0
    ):
        self.shape = M, N = m + 2, n + 2
        self.pad = _fast_length(M), _fast_length(N)
        _, se = interior_stencils()
        if curvature:
            se = se.copy()
            se[4 - RADIUS : 5 + RADIUS, 4 - RADIUS : 5 + RADIUS] += curvature * curvature_table()[MARGIN, MARGIN]
        inner = D[2:-2, 2:-2] if min(M, N) > 8 else D
        sd = np.zeros((9, 9))
        sd[2:7, 2:7] = inner.reshape(-1, 5, 5).mean(axis=0)
        sym = dct_symbol(sd, *self.pad) + lam * dct_symbol(se, *self.pad)
        floor = 1e-12 * float(sym.max())
        self.inv = (1.0 / np.maximum(sym, floor)).astype(np.float32)
        self.coarse = None
        while levels > 0 and min(m, n) < 4 * 2**levels:
            levels -= 1
        if levels > 0:
            c = 2**levels
            mc, nc = -(-m // c), -(-n // c)
            Px, Py = _chaikin(mc, levels, M), _chaikin(nc, levels, N)
            P = sp.kron(Px, Py, format="csr")
            Kc = (P.T @ K @ P).tocsr()
            self.coarse_solve = spd_solver(Kc, nested_dissection(Kc.indptr, Kc.indices, grid_points(mc + 2, nc + 2)))
            self.Px, self.Py = Px, Py
            self.PxT, self.PyT = Px.T.tocsr(), Py.T.tocsr()
            self.cshape = (mc + 2, nc + 2)
            self.coarse = c
        self._buf = np.zeros(self.pad, dtype=np.float32)
        self.weak, self.weak_lu = _weak_solve(K, D)

    def __call__(self, r: np.ndarray) -> np.ndarray:
        M, N = self.shape
        buf = self._buf
        buf[:M, :N] = r.reshape(M, N)
        spec = fft.dctn(buf, norm="ortho", workers=-1)
        spec *= self.inv
        out = fft.idctn(spec, norm="ortho", workers=-1)[:M, :N].astype(np.float64).ravel()
        if self.coarse:
            rc = (self.PyT @ (self.PxT @ r.reshape(M, N)).T).T.ravel()
            sol = self.coarse_solve(rc)
            out += (self.Py @ (self.Px @ sol.reshape(self.cshape)).T).T.ravel()
        if self.weak_lu is not None:
            out[self.weak] += self.weak_lu(r[self.weak])
        return out


def _weak_solve(K: sp.csr_matrix, D: np.ndarray):
    """``(indices, solve)`` of ``K`` restricted to the weak node elements and their margin (see
    :class:`Preconditioner`), or ``(None, None)`` when there are none or too many."""
    from scipy.ndimage import binary_dilation

    d = D[:, :, 2, 2]
    weak = d < WEAK_FRACTION * float(np.median(d))
    if not weak.any():
        return None, None
    weak = binary_dilation(weak, iterations=WEAK_MARGIN)
    S = np.flatnonzero(weak.ravel())
    if S.size > WEAK_MAX_ELEMENTS:
        return None, None
    Ks = K[S][:, S].tocsr()
    A, B = np.unravel_index(S, d.shape)
    try:
        return S, spd_solver(Ks, nested_dissection(Ks.indptr, Ks.indices, np.c_[A, B].astype(float)))
    except RuntimeError:  # singular (λ = 0 where there are no data): CG without it says so
        return None, None


def _pcg(apply, b, prec, tol, maxiter):
    """Preconditioned CG from zero on each column of ``b`` (N, d): ``(x, iterations, worst residual)``."""
    x = np.zeros_like(b)
    worst_it, worst_res = 0, 0.0
    for c in range(b.shape[1]):
        bc = b[:, c]
        bn = float(np.linalg.norm(bc))
        if bn == 0.0:
            continue
        xc = np.zeros_like(bc)
        r = bc.copy()
        z = prec(r)
        p = z.copy()
        rz = float(r @ z)
        it, rel = 0, 1.0
        for it in range(1, maxiter + 1):
            Ap = apply(p)
            alpha = rz / float(p @ Ap)
            xc += alpha * p
            r -= alpha * Ap
            rel = float(np.linalg.norm(r)) / bn
            if rel <= tol:
                break
            z = prec(r)
            rz_new = float(r @ z)
            p = z + (rz_new / rz) * p
            rz = rz_new
        x[:, c] = xc
        worst_it, worst_res = max(worst_it, it), max(worst_res, rel)
    return x, worst_it, worst_res


def _quadratic(term: DataTerm) -> np.ndarray:
    """Coefficients (6, d) of the data's weighted least-squares quadratic, or FitError when the
    points do not determine one (all on a line or a conic)."""
    Mbb = term.Mbb
    scale = np.sqrt(np.maximum(np.diag(Mbb), 1e-300))
    Ms = Mbb / np.outer(scale, scale)
    w = np.linalg.eigvalsh(Ms)
    if term.count < 6 or w[0] <= 1e-10 * w[-1]:
        raise FitError(
            f"the data do not determine a quadratic ({term.count} points with weight > 0, lying on a "
            "line or a conic): the fit is not unique; give points that spread over the area in both "
            "directions (at least 6, not on one curve of degree 2)"
        )
    return np.linalg.solve(Ms, term.Mbz / scale[:, None]) / scale[:, None]


def _quadratic_parameters(grid: SplineGrid, a: np.ndarray):
    """Node parameters in grid units ``(z, h S10, k S01)`` of the quadratic with coefficients ``a`` (6,)."""
    m, n = grid.m, grid.n
    U, V = np.meshgrid(2.0 * np.arange(m + 1) / m - 1.0, 2.0 * np.arange(n + 1) / n - 1.0, indexing="ij")
    z = a[0] + a[1] * U + a[2] * V + a[3] * U * U + a[4] * U * V + a[5] * V * V
    su = (a[1] + 2 * a[3] * U + a[4] * V) * (2.0 / m)
    sv = (a[2] + a[4] * U + 2 * a[5] * V) * (2.0 / n)
    return z, su, sv


def _singular(exc: RuntimeError) -> FitError:
    return FitError(
        f"the least-squares system is singular ({exc}): the data leave part of the spline "
        "grid undetermined and λ = 0; give smoothing > 0"
    )


def solve_least_squares(
    term: DataTerm,
    lam: float,
    *,
    tol: float = TOL,
    solver: str = "auto",
    maxiter: int = MAXITER,
    curvature: float = 0.0,
    void_curvature: float = VOID_CURVATURE,
) -> LeastSquaresFit:
    """The fit of :mod:`this module <.least_squares>` for ``λ = lam`` >= 0 (λ = 0 needs data that
    determine every node element; λ = ∞ is the data's least-squares quadratic)."""
    start = time.perf_counter()
    grid = term.grid
    m, n = grid.m, grid.n
    M, N = grid.shape_g
    a = _quadratic(term)  # (6, d)
    rhs = (term.r - np.einsum("abq,qd->abd", term.C, a)).reshape(M * N, -1)
    scale = float(np.abs(rhs).max())
    D = term.D
    E = _energy(m, n, curvature)
    Ev = void_energy(term.void_cells(), void_curvature) if min(m, n) >= 2 else None
    if Ev is not None:
        E = E + Ev
    Dm = _data_matrix(D)
    g = np.zeros_like(rhs)
    it, res = 0, 0.0
    which = "direct" if (solver == "direct" or (solver == "auto" and M * N <= DIRECT_MAX_ELEMENTS)) else "iterative"
    if scale > 0 and np.isfinite(lam):  # λ = ∞: the least-squares quadratic alone
        K = (Dm + lam * E).tocsr()
        if which == "direct":
            try:
                solve = spd_solver(K, nested_dissection(K.indptr, K.indices, grid_points(M, N)))
            except RuntimeError as exc:
                raise _singular(exc) from None
            g = solve(rhs)
            for _ in range(2):  # iterative refinement
                g += solve(rhs - K @ g)
            res = float(np.linalg.norm(rhs - K @ g) / max(np.linalg.norm(rhs), 1e-300))
        else:
            try:
                prec = Preconditioner(K, D, lam, m, n, levels=2, curvature=curvature)
            except RuntimeError as exc:  # the coarse problem's factorisation
                raise _singular(exc) from None
            g, it, res = _pcg(K.dot, rhs / scale, prec, tol, maxiter)
            g *= scale
            if res > tol:
                raise ConvergenceError(
                    f"the least-squares solve did not converge: relative residual {res:.2g} "
                    f"after {it} conjugate-gradient iterations on {m}×{n} cells (λ = {lam:.3g}); "
                    "a larger smoothing converges faster"
                )
    basis = LocalBasis(m, n, sides=False, ridges=False)
    dims = rhs.shape[1]
    u, v = np.arange(m + 1.0), np.arange(n + 1.0)
    parts = []
    objective = 0.0
    for c in range(dims):
        zr, su, sv, tw = basis.parameters(np.ascontiguousarray(g[:, c]))
        z0, su0, sv0 = _quadratic_parameters(grid, a[:, c])
        z = z0 + zr
        sx = (su0 + su) / grid.h
        sy = (sv0 + sv) / grid.k
        cell = (tw[:m, :n] + twists_from_7(u, v, z0, su0, sv0)) / (grid.h * grid.k)
        sxy = fill_twists(grid.x, grid.y, cell, sx, sy)
        parts.append((z, sx, sy, sxy))
        # Σ w (S − z)² = Σ w (z − q)² − 2 gᵀ r' + gᵀ D g  (the remainder's sums)
        rem = term.szz[c] - 2 * a[:, c] @ term.Mbz[:, c] + a[:, c] @ term.Mbb @ a[:, c]
        Dg = Dm @ g[:, c]
        objective += float(rem - 2 * g[:, c] @ rhs[:, c] + g[:, c] @ Dg)
    stack = (lambda i: parts[0][i]) if dims == 1 else (lambda i: np.stack([p[i] for p in parts], axis=-1))
    info = SolverInfo(
        which, int(it), float(res), float(tol if which == "iterative" else 0.0), M * N, time.perf_counter() - start
    )
    return LeastSquaresFit(grid.x, grid.y, stack(0), stack(1), stack(2), stack(3), info, max(objective, 0.0))


# --------------------------------------------------------------------------- GCV

#: Hutchinson probes of the trace of the influence matrix (GCV with ``smoothing='auto'``).
PROBES = 16
#: The GCV scan: λ from 10**LOG_LAMBDA[0] to 10**LOG_LAMBDA[1] (grid units of the spline grid).
LOG_LAMBDA = (-8.0, 8.0)


#: Up to this many node elements GCV is exact (a dense generalised eigendecomposition of the
#: data term and the energy, after which every λ costs O(size)).
DENSE_GCV_ELEMENTS = 1_600


def _minimise(score, lo: float, hi: float, step: float = 1.0, golden_steps: int = 10) -> tuple[float, float]:
    """``(log λ, score)`` at the minimum of ``score(log λ)``: a scan, then golden section around the best."""
    grid = np.arange(lo, hi + 1e-9, step)
    values = [score(g) for g in grid]
    best = int(np.argmin(values))
    a, c = grid[max(best - 1, 0)], grid[min(best + 1, len(grid) - 1)]
    golden = (math.sqrt(5) - 1) / 2
    p1, p2 = c - golden * (c - a), a + golden * (c - a)
    f1, f2 = score(p1), score(p2)
    for _ in range(golden_steps):
        if f1 < f2:
            c, p2, f2 = p2, p1, f1
            p1 = c - golden * (c - a)
            f1 = score(p1)
        else:
            a, p1, f1 = p1, p2, f2
            p2 = a + golden * (c - a)
            f2 = score(p2)
    value, loglam = min((values[best], grid[best]), (f1, p1), (f2, p2))
    return float(loglam), float(value)


def gcv_least_squares(
    term: DataTerm,
    *,
    solver: str = "auto",
    tol: float = TOL,
    lo: float | None = None,
    hi: float | None = None,
    curvature: float = 0.0,
    void_curvature: float = VOID_CURVATURE,
    method: str = "auto",
) -> tuple[float, float]:
    """``(λ, score)`` minimising GCV(λ) = n Σ w (S − z)² / (n − tr H_λ)² of the fit on ``term``.

    ``n`` is the number of points with weight > 0 and ``tr H_λ = tr((D + λE)⁻¹ D)`` the
    degrees of freedom of the fit.  Two ways, by size (``method='auto'``):

    * ``'dense'`` (up to :data:`DENSE_GCV_ELEMENTS` node elements): exact; one generalised
      eigendecomposition of ``(E, D + E)`` gives the residual and the trace for every λ;
    * ``'probes'``: one factorisation per λ, the trace by :data:`PROBES` Rademacher probes (the
      same for every λ, so the score is smooth in λ).  Big grids choose λ on tiles of themselves
      (:func:`.scattered.gcv_on_tiles`) rather than factorising the whole for every λ.
    """
    grid = term.grid
    M, N = grid.shape_g
    size = M * N
    n_data = float(term.count)
    a = _quadratic(term)
    rhs = (term.r - np.einsum("abq,qd->abd", term.C, a)).reshape(size, -1)
    rem = float(
        sum(term.szz[c] - 2 * a[:, c] @ term.Mbz[:, c] + a[:, c] @ term.Mbb @ a[:, c] for c in range(rhs.shape[1]))
    )
    lo = LOG_LAMBDA[0] if lo is None else lo
    hi = LOG_LAMBDA[1] if hi is None else hi
    if method == "auto":
        method = "dense" if size <= DENSE_GCV_ELEMENTS else "probes"

    def gcv(rss, tr):
        return n_data * max(rss, 0.0) / max(n_data - tr, 1e-9 * n_data) ** 2

    Dm = _data_matrix(term.D)
    E = _energy(grid.m, grid.n, curvature)
    Ev = void_energy(term.void_cells(), void_curvature)
    if Ev is not None:
        E = E + Ev
    if method == "dense":
        from scipy.linalg import eigh

        Dd, Ed = Dm.toarray(), E.toarray()
        gam, V = eigh(Ed, Dd + Ed)  # Vᵀ(D + E)V = I, VᵀEV = diag(γ), VᵀDV = I − diag(γ)
        gam = np.clip(gam, 0.0, 1.0)
        b2 = np.sum((V.T @ rhs) ** 2, axis=1)

        def score(loglam):
            lam = 10.0**loglam
            den = (1.0 - gam) + lam * gam
            rss = rem - float(np.sum(b2 * (2.0 / den - (1.0 - gam) / den**2)))
            return gcv(rss, 6.0 + float(np.sum((1.0 - gam) / den)))
    else:
        rng = np.random.default_rng(0)
        probes = rng.choice([-1.0, 1.0], size=(size, PROBES))
        Dp = Dm @ probes
        perm = None

        def score(loglam):
            nonlocal perm
            K = (Dm + 10.0**loglam * E).tocsr()
            if perm is None:
                perm = nested_dissection(K.indptr, K.indices, grid_points(M, N))
            inv = spd_solver(K, perm)

            g = inv(rhs)
            rss = rem - 2 * float(np.sum(g * rhs)) + float(np.sum(g * (Dm @ g)))
            return gcv(rss, 6.0 + float(np.mean(np.sum(probes * inv(Dp), axis=0))))

    cache: dict[float, float] = {}

    def cached(loglam):
        key = round(loglam, 6)
        if key not in cache:
            cache[key] = score(loglam)
        return cache[key]

    loglam, value = _minimise(cached, lo, hi, step=1.0 if method != "probes" else 2.0)
    return float(10.0**loglam), float(value)
