"""Smoothing at scale on uniform grids: the energy over the local basis, by preconditioned CG.

The smoothing spline minimises, over the paper's C¹ space,

    J(S) = Σ w_ij (S(x_i, y_j) − z_ij)² + λ E(S)

with the weights normalised to mean 1 over the nodes that carry data and E the
energy of :mod:`.energy` measured in grid units (the mean cell is the unit
square).  Both parts scale alike under z → c z, and neither moves under
x → a x, y → b y, so λ is a pure number: λ = 1 weighs the energy of a bump one
cell wide like one node's squared residual (Garcia's ``s`` in DCT-PLS is the
same kind of number).

On a uniform grid (each axis evenly spaced) the space has the locally supported
basis of :mod:`.local_basis`, so ``J`` is a sparse quadratic in ``c`` whose
Hessian ``K = Zᵀ W Z + λ Bᵀ H B`` is applied matrix-free in O(N) (``Z``: node
values of the basis, ``H``: the energy kernels of :mod:`.energy_kernels`).
Preconditioner: on the node elements, the operator's interior stencil is
diagonal in the 2-D DCT-II basis (its part even in both axes; the diagonal
direction of the cells makes a small odd-odd part that the DCT cannot carry),
plus a coarse-grid correction for the boundary layers that the DCT's
reflection misses; the side elements and ridges get their diagonal.

``'auto'``: λ minimises the GCV score of the DCT model of the same operator,
``N ‖(1 − μ) d̂‖² / (N − Σ μ)²`` with ``μ = q̂² / (q̂² + λ ê)`` (``q̂²``, ``ê`` the
data and energy symbols, ``d̂`` the DCT of the data less its least-squares
quadratic); its cost is a few FFTs.  The model ignores the boundary rows, so
it is exact for the interior and close on big grids; see
``benchmarks/bench_measured.py`` for how it compares with exact GCV.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import scipy.fft as fft
import scipy.sparse as sp
from scipy.optimize import minimize_scalar
from scipy.sparse.linalg import splu

from ..errors import ConvergenceError
from .cg import SolverInfo
from .energy import Layout, energy_rows, fill_twists
from .energy_kernels import energy_apply
from .local_basis import LocalBasis

__all__ = ["fit_smoothing", "is_uniform", "gcv_lambda", "TOL", "MAXITER", "COARSE_LEVELS", "MIN_SMOOTHING"]

#: Relative residual at which the conjugate gradients stop.
TOL = 1e-8
#: Most CG iterations before :class:`~trispline_core.ConvergenceError`.
MAXITER = 2000
#: The coarse correction works on a grid 2**COARSE_LEVELS times coarser (when the cell
#: counts divide; else on the largest power of two that does).
COARSE_LEVELS = 2
#: Relative spread of the steps below which an axis counts as uniform.
UNIFORM_RTOL = 1e-9


class Operator:
    """``K c = Zᵀ W Z c + λ Bᵀ H B c`` in grid units, with reused buffers."""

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
        out = np.empty(self.basis.size)
        zero = np.zeros_like(d)
        return self.basis.adjoint(self.w * d, zero, zero, zero, out)


_SYMBOLS: dict = {}


def interior_stencils():
    """Data and energy stencils of the node elements (7×7 and 9×9 around one element)."""
    if not _SYMBOLS:
        size = 24
        op = Operator(size, size, np.ones((size + 1, size + 1)), 1.0, sides=True, ridges=True)
        e = np.zeros(op.basis.size)
        gview = e[op.basis.g].reshape(op.basis.shape_g)
        c = size // 2 + 1
        gview[c, c] = 1.0
        e[op.basis.g] = gview.ravel()
        w0 = op.w
        op.w = np.ones_like(w0)
        full = op(e)[op.basis.g].reshape(op.basis.shape_g)
        op.w = np.zeros_like(w0)
        en = op(e)[op.basis.g].reshape(op.basis.shape_g)
        r = 4
        _SYMBOLS["data"] = (full - en)[c - r:c + r + 1, c - r:c + r + 1]
        _SYMBOLS["energy"] = en[c - r:c + r + 1, c - r:c + r + 1]
    return _SYMBOLS["data"], _SYMBOLS["energy"]


def dct_symbol(stencil: np.ndarray, M: int, N: int) -> np.ndarray:
    """The part of ``stencil`` even in both axes at the DCT-II frequencies of an M × N grid."""
    r = stencil.shape[0] // 2
    even = 0.25 * (stencil + stencil[::-1] + stencil[:, ::-1] + stencil[::-1, ::-1])
    cu = np.cos(np.outer(np.arange(-r, r + 1), np.pi * np.arange(M) / M))   # (2r+1, M)
    cv = np.cos(np.outer(np.arange(-r, r + 1), np.pi * np.arange(N) / N))
    return cu.T @ even @ cv


def _chaikin(m: int, levels: int) -> sp.csr_matrix:
    """Control points of the node elements on a grid 2**levels times finer (1-D)."""
    P = sp.identity(m + 2, format="csr")
    for _ in range(levels):
        i = np.arange(2 * m + 2)
        rows = np.repeat(i, 2)
        cols = np.stack([i // 2, i // 2 + 1], axis=1).ravel()
        vals = np.where(i % 2 == 0, 0.75, 0.25)
        vals = np.stack([vals, 1 - vals], axis=1).ravel()
        P = sp.csr_matrix((vals, (rows, cols)), shape=(2 * m + 2, m + 2)) @ P
        m *= 2
    return P.tocsr()


def _coarse_energy(mc: int, nc: int) -> tuple[sp.csr_matrix, sp.csr_matrix]:
    """Energy Hessian and node-value map of the node elements on a coarse grid (sparse)."""
    Mg = (mc + 2) * (nc + 2)
    # node-value map Z and parameter maps by their stencils (grid units)
    a, b = np.meshgrid(np.arange(mc + 1), np.arange(nc + 1), indexing="ij")
    node = (a * (nc + 1) + b).ravel()
    gid = np.arange(Mg).reshape(mc + 2, nc + 2)
    corners = {(p, q): gid[a + p, b + q].ravel() for p in (0, 1) for q in (0, 1)}
    def stencil_map(coef, rows, nrows, corners):
        r = np.concatenate([rows] * 4)
        c = np.concatenate([corners[k] for k in coef])
        v = np.concatenate([np.full(rows.size, coef[k]) for k in coef])
        return sp.csr_matrix((v, (r, c)), shape=(nrows, Mg))
    NN = (mc + 1) * (nc + 1)
    Z = stencil_map({(0, 0): 1 / 3, (1, 1): 1 / 3, (1, 0): 1 / 6, (0, 1): 1 / 6}, node, NN, corners)
    SX = stencil_map({(1, 0): .5, (1, 1): .5, (0, 0): -.5, (0, 1): -.5}, node, NN, corners)
    SY = stencil_map({(0, 1): .5, (1, 1): .5, (0, 0): -.5, (1, 0): -.5}, node, NN, corners)
    ac, bc = np.meshgrid(np.arange(mc), np.arange(nc), indexing="ij")
    cell = (ac * nc + bc).ravel()
    cc = {(p, q): gid[ac + p, bc + q].ravel() for p in (0, 1) for q in (0, 1)}
    T = stencil_map({(1, 1): 1., (0, 0): 1., (1, 0): -1., (0, 1): -1.}, cell, mc * nc, cc)
    G = energy_rows(Layout(np.arange(mc + 1.0), np.arange(nc + 1.0)))
    GB = (G @ sp.vstack([Z, SX, SY, T])).tocsr()
    return (GB.T @ GB).tocsr(), Z


class Preconditioner:
    """DCT-II on the node elements + coarse-grid correction; diagonal on the others."""

    def __init__(self, op: Operator, levels: int):
        self.op = op
        B = op.basis
        self.M, self.N = B.shape_g
        sd, se = interior_stencils()
        wbar = float(op.w.mean())
        self.sym = wbar * dct_symbol(sd, self.M, self.N) + op.lam * dct_symbol(se, self.M, self.N)
        self.coarse = None
        m, n = op.m, op.n
        while levels > 0 and (m % 2 ** levels or n % 2 ** levels or min(m, n) < 3 * 2 ** levels):
            levels -= 1
        if levels > 0:
            c = 2 ** levels
            mc, nc = m // c, n // c
            if True:
                KE, Zc = _coarse_energy(mc, nc)
                wc = op.w.reshape(mc * c + 1, nc * c + 1)[::c, ::c].ravel()   # weights at coarse nodes
                Kc = (c * c * (Zc.T @ sp.diags(wc) @ Zc) + op.lam * c ** -4 * KE).tocsc()
                self.lu = splu(Kc)
                self.P = sp.kron(_chaikin(mc, levels), _chaikin(nc, levels), format="csr")
                self.PT = self.P.T.tocsr()
                self.coarse = c
        # diagonal of the side elements and ridges: one probe each (all members alike)
        diag = np.ones(B.size)
        for sl, pos in ((B.right, (n + 1) // 2), (B.top, (m + 1) // 2), (B.ridge_x, (m + 1) // 2),
                        (B.ridge_y, (n + 1) // 2)):
            if sl.stop == sl.start:
                continue
            e = np.zeros(B.size)
            e[sl.start + pos] = 1.0
            value = op(e, data=False)[sl.start + pos]
            diag[sl] = max(value, 1e-300)
        wd = np.zeros(B.size)
        # data part of the side elements: (1/3)² w at their node
        if B.sides:
            wd[B.right] = op.w[m, :] / 9.0
            wd[B.top] = op.w[:, n] / 9.0
        self.diag = diag + wd
        self.diag[B.g] = 1.0

    def __call__(self, r: np.ndarray) -> np.ndarray:
        B = self.op.basis
        out = r / self.diag
        rg = r[B.g].reshape(self.M, self.N)
        zg = fft.idctn(fft.dctn(rg, norm="ortho", workers=-1) / self.sym, norm="ortho", workers=-1).ravel()
        if self.coarse:
            zg += self.P @ self.lu.solve(self.PT @ r[B.g])
        out[B.g] = zg
        return out


def pcg(apply, b, prec, tol, maxiter):
    """Preconditioned conjugate gradients from zero: ``(x, iterations, relative residual)``."""
    x = np.zeros_like(b)
    r = b.copy()
    z = prec(r)
    p = z.copy()
    rz = r @ z
    bn = np.linalg.norm(b)
    if bn == 0:
        return x, 0, 0.0
    for it in range(1, maxiter + 1):
        Ap = apply(p)
        a = rz / (p @ Ap)
        x += a * p
        r -= a * Ap
        rn = np.linalg.norm(r)
        if rn <= tol * bn:
            return x, it, rn / bn
        z = prec(r)
        rz_new = r @ z
        p *= rz_new / rz
        p += z
        rz = rz_new
    return x, maxiter, rn / bn


#: Smallest λ of the local solver: below it the fit is the interpolant to rounding, which
#: this space cannot give stably (the paper's recursion is marginally stable; the node
#: elements' checkerboard modes leave the data untouched), and CG stalls.
MIN_SMOOTHING = 1e-6


def gcv_lambda(d: np.ndarray, lo: float = -6.0, hi: float = 16.0):
    """λ minimising the DCT-model GCV score of ``d`` (data less its quadratic; no voids)."""
    m1, n1 = d.shape
    sd, se = interior_stencils()
    # data symbol of the node grid: use the node elements' data stencil on the data grid
    q2 = dct_symbol(sd, m1, n1)
    e = dct_symbol(se, m1, n1)
    dh2 = fft.dctn(d, norm="ortho", workers=-1) ** 2
    N = d.size
    q2f, ef, dh2f = q2.ravel(), e.ravel(), dh2.ravel()

    def score(ll):
        mu = q2f / (q2f + 10.0 ** ll * ef)
        return N * float(np.dot((1 - mu) ** 2, dh2f)) / (N - float(mu.sum())) ** 2

    grid = np.arange(lo, hi + 1e-9, 0.5)
    s = np.array([score(g) for g in grid])
    b = int(np.argmin(s))
    while b == grid.size - 1 and grid[-1] < 40:        # the optimum follows the data
        grid = np.r_[grid, grid[-1] + 0.5 * np.arange(1, 9)]
        s = np.r_[s, [score(g) for g in grid[s.size:]]]
        b = int(np.argmin(s))
    while b == 0 and grid[0] > lo:
        more = grid[0] - 0.5 * np.arange(8, 0, -1)
        s = np.r_[[score(g) for g in more], s]
        grid = np.r_[more, grid]
        b = int(np.argmin(s))
    res = minimize_scalar(score, bounds=(grid[max(b - 1, 0)], grid[min(b + 1, grid.size - 1)]),
                          method="bounded", options=dict(xatol=1e-3))
    return float(10.0 ** res.x), float(res.fun), (b == 0 or b == grid.size - 1)


def is_uniform(t: np.ndarray) -> bool:
    """True when the steps of ``t`` agree to :data:`UNIFORM_RTOL`."""
    steps = np.diff(t)
    return bool(np.ptp(steps) <= UNIFORM_RTOL * abs(steps.mean()))


def weighted_quadratic(u: np.ndarray, v: np.ndarray, d: np.ndarray, w: np.ndarray):
    """Node values and grid-unit slopes of the weighted least-squares quadratic of ``d``."""
    cu, lu = 0.5 * (u[0] + u[-1]), 0.5 * (u[-1] - u[0])
    cv, lv = 0.5 * (v[0] + v[-1]), 0.5 * (v[-1] - v[0])
    U, V = np.meshgrid((u - cu) / lu, (v - cv) / lv, indexing="ij")
    B = np.stack([np.ones_like(U), U, V, U * U, U * V, V * V], axis=-1).reshape(-1, 6)
    sw = np.sqrt(w.ravel())
    a = np.linalg.lstsq(B * sw[:, None], d.ravel() * sw, rcond=None)[0]
    z0 = (B @ a).reshape(U.shape)
    su0 = (a[1] + 2 * a[3] * U + a[4] * V) / lu
    sv0 = (a[2] + a[4] * U + 2 * a[5] * V) / lv
    return z0, su0, sv0, a[4] / (lu * lv)


def _filled(d: np.ndarray, w: np.ndarray) -> np.ndarray:
    """``d`` with the nodes of zero weight given their nearest weighted neighbour's value."""
    if np.all(w > 0):
        return d
    from scipy.ndimage import distance_transform_edt
    idx = distance_transform_edt(w <= 0, return_distances=False, return_indices=True)
    return d[tuple(idx)]


def fit_smoothing(x: np.ndarray, y: np.ndarray, data: np.ndarray, weights: np.ndarray, smoothing,
                  tol: float = TOL):
    """The smoothing fit on a uniform grid: ``(z, sx, sy, sxy, λ, gcv, SolverInfo)``.

    ``x, y`` validated uniform axes, ``data`` finite where ``weights > 0``,
    ``weights`` None or >= 0 with a positive mean over the weighted nodes (they are
    normalised to mean 1 there), ``smoothing`` a float > 0 or ``'auto'``.
    """
    start = time.perf_counter()
    m, n = len(x) - 1, len(y) - 1
    h, k = (x[-1] - x[0]) / m, (y[-1] - y[0]) / n
    u, v = np.arange(m + 1.0), np.arange(n + 1.0)
    if weights is None:
        weights = np.ones(data.shape)
    w = weights / weights[weights > 0].mean()
    d = np.where(w > 0, data, 0.0)
    z0, su0, sv0, t0 = weighted_quadratic(u, v, d, w)
    r = np.where(w > 0, d - z0, 0.0)
    scale = float(np.abs(r).max())
    gcv = None
    if smoothing == "auto":
        lam, gcv, _ = gcv_lambda(_filled(r, w) if scale > 0 else r)
        lam = max(lam, MIN_SMOOTHING)
    else:
        lam = float(smoothing)
    if lam < MIN_SMOOTHING:
        raise ValueError(f"`smoothing` = {lam:.3g} is below {MIN_SMOOTHING:g}, where the smoothing fit is "
                         "the interpolant and cannot be solved stably: interpolate with smoothing=None, "
                         "or give a λ >= 1e-6")
    op = Operator(m, n, w, lam)
    if scale == 0:
        c, it, res = np.zeros(op.basis.size), 0, 0.0
    else:
        prec = Preconditioner(op, COARSE_LEVELS)
        c, it, res = pcg(op, op.rhs(r / scale), prec, tol, MAXITER)
        if not res <= tol:
            raise ConvergenceError(f"the smoothing solve did not converge: relative residual {res:.2g} after "
                                   f"{it} conjugate-gradient iterations (λ = {lam:.3g}); a larger `smoothing` "
                                   "converges faster")
        c *= scale
    zr, su, sv, tw = op.basis.parameters(c)
    z = z0 + zr
    sx = (su0 + su) / h
    sy = (sv0 + sv) / k
    cell = (tw[:m, :n] + t0) / (h * k)
    sxy = fill_twists(_Steps(m, n, np.diff(x), np.diff(y)), cell, sx, sy)
    info = SolverInfo("local", it, float(res), tol, op.basis.size, time.perf_counter() - start)
    return z, sx, sy, sxy, lam, gcv, info


@dataclass
class _Steps:
    """The part of :class:`.energy.Layout` that :func:`.energy.fill_twists` reads."""
    m: int
    n: int
    h: np.ndarray
    k: np.ndarray
