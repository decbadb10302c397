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

import numpy as np
import scipy.fft as fft
import scipy.sparse as sp
from scipy.ndimage import uniform_filter
from scipy.optimize import minimize_scalar

from ..errors import ConvergenceError
from .cg import SolverInfo
from .energy import QUADRATIC_FLOOR, fill_twists, quadratic_part, twists_from_7
from .local_basis import LocalBasis
from .ordering import grid_points, nested_dissection, spd_solver
from .smoothing_operator import MARGIN, RADIUS, Operator, StencilOperator, energy_matrix, energy_table, value_map

__all__ = ["fit_smoothing", "is_uniform", "gcv_lambda", "TOL", "MAXITER", "COARSE_LEVELS", "MIN_SMOOTHING"]

#: Relative residual at which the conjugate gradients stop.
TOL = 1e-8
#: ``'auto'``: CG iterations per try; when GCV's λ does not converge within them (grids
#: that are mostly voids), λ is raised tenfold, at most AUTO_RAISES times.
AUTO_MAXITER = 800
AUTO_RAISES = 3
#: Most CG iterations before :class:`~trispline_core.ConvergenceError`.
MAXITER = 2000
#: Most halvings of the grid for the coarse correction.
COARSE_LEVELS = 3


def coarse_levels(lam: float, m: int = 0, n: int = 0) -> int:
    """Halvings for the coarse correction: its spacing ``2**L`` at most the smoothing length
    ``λ^(1/6)`` (cells), and no finer than keeps the coarse grid within
    :data:`COARSE_MAX_NODES` and :data:`COARSE_FRACTION` of the grid's node elements.

    A finer coarse grid takes fewer iterations but costs its factorisation and a solve per
    iteration; once the fine operator was cheap (four node elements summed at once), the
    coarser grids within those limits won at every size measured (docs/measurements.md,
    "Smoothing on even grids"). At λ ≤ 10 the correction only hurts (its checkerboard
    modes, which leave the data untouched, are barely penalised and come back amplified:
    1185 iterations instead of 29 at λ = 1.5e-3 on a DEM)."""
    length = max(lam, 1e-300) ** (1 / 6)
    levels = int(min(COARSE_LEVELS, max(0, np.floor(np.log2(length)))))
    limit = min(COARSE_MAX_NODES, COARSE_FRACTION * (m + 2) * (n + 2))
    while levels > 1 and (m // 2 ** (levels - 1) + 2) * (n // 2 ** (levels - 1) + 2) <= limit:
        levels -= 1  # a finer coarse grid still factorises quickly: fewer iterations
    return levels


#: Largest coarse grid (node elements) that :func:`coarse_levels` prefers to a coarser one ...
COARSE_MAX_NODES = 20_000
#: ... and its largest share of the fine grid's node elements.
COARSE_FRACTION = 1 / 12


#: From this λ on the solve deflates the energy's null space (:func:`deflated_pcg`).
DEFLATE_FROM = 1e6
#: Least data weight of the deflated preconditioner's coarse grid, relative to its energy's.
DEFLATED_DATA_FLOOR = 1e-10

#: Relative spread of the steps below which an axis counts as uniform.
UNIFORM_RTOL = 1e-9


_SYMBOLS: dict = {}


def interior_stencils():
    """Data and energy stencils of one interior node element (9 × 9, centred)."""
    if not _SYMBOLS:
        table = energy_table()
        r = RADIUS
        en = np.zeros((9, 9))
        en[4 - r : 5 + r, 4 - r : 5 + r] = table[MARGIN, MARGIN]
        # Zᵀ Z of z(i, j) = (g00 + g11)/3 + (g10 + g01)/6: the autocorrelation of that 2 × 2 stencil
        z = np.array([[1 / 3, 1 / 6], [1 / 6, 1 / 3]])
        data = np.zeros((9, 9))
        for p in range(-1, 2):
            for q in range(-1, 2):
                data[4 + p, 4 + q] = sum(
                    z[a, b] * z[a + p, b + q] for a in range(2) for b in range(2) if 0 <= a + p < 2 and 0 <= b + q < 2
                )
        _SYMBOLS["data"], _SYMBOLS["energy"] = data, en
    return _SYMBOLS["data"], _SYMBOLS["energy"]


def symbol(stencil: np.ndarray, th: np.ndarray, ph: np.ndarray) -> np.ndarray:
    """``Σ_pq stencil[p, q] cos(p θ + q φ)`` on the frequency grid ``th × ph`` (a centred,
    odd-sized stencil that is symmetric under ``(p, q) → (−p, −q)``, as every
    quadratic form's is): the operator's eigenvalue on the wave ``e^{i(pθ + qφ)}``.

    The stencils here are positive semidefinite forms (data and energy Gram
    matrices), so their symbols are >= 0; rounding leaves about -1e-15 where they
    vanish (the energy's at zero frequency, on constants), which times λ ~ 1e16 would
    make the preconditioner indefinite and GCV's μ exceed 1, so it is cut to 0."""
    r = stencil.shape[0] // 2
    offsets = np.arange(-r, r + 1)
    eu = np.exp(1j * np.outer(th, offsets))  # (len(th), 2r+1)
    ev = np.exp(1j * np.outer(offsets, ph))  # (2r+1, len(ph))
    return np.maximum((eu @ stencil @ ev).real, 0.0)


def dct_symbol(stencil: np.ndarray, M: int, N: int) -> np.ndarray:
    """The part of ``stencil`` even in both axes at the DCT-II frequencies of an M × N grid
    (the DCT cannot carry the odd-odd part, which the cells' diagonal direction makes)."""
    even = 0.25 * (stencil + stencil[::-1] + stencil[:, ::-1] + stencil[::-1, ::-1])
    return symbol(even, np.pi * np.arange(M) / M, np.pi * np.arange(N) / N)


def _fast_length(n: int) -> int:
    """The smallest length >= n whose only prime factors are 2, 3, 5, 7 (fast DCTs)."""
    while True:
        k = n
        for p in (2, 3, 5, 7):
            while k % p == 0:
                k //= p
        if k == 1:
            return n
        n += 1


def _chaikin(m: int, levels: int, rows: int) -> sp.csr_matrix:
    """Control points of the node elements on a grid 2**levels times finer (1-D), first ``rows``."""
    P = sp.identity(m + 2, format="csr")
    for _ in range(levels):
        i = np.arange(2 * m + 2)
        r = np.repeat(i, 2)
        cols = np.stack([i // 2, i // 2 + 1], axis=1).ravel()
        vals = np.where(i % 2 == 0, 0.75, 0.25)
        vals = np.stack([vals, 1 - vals], axis=1).ravel()
        P = sp.csr_matrix((vals, (r, cols)), shape=(2 * m + 2, m + 2)) @ P
        m *= 2
    return P.tocsr()[:rows]


class Preconditioner:
    """DCT-II of the interior operator plus a coarse-grid correction (additive).

    The DCT diagonalises the part of the interior stencil that is even in both
    axes, with mirror sides; it runs on the next fast size (zero padding) in
    single precision.  The coarse grid (``2**levels`` times coarser, the
    smoothing problem on it with the weights of its nodes) carries the smooth
    boundary layers that the mirror misses.
    """

    def __init__(self, m: int, n: int, w: np.ndarray, lam: float, levels: int, deflated: bool = False):
        self.shape = M, N = m + 2, n + 2
        self.pad = _fast_length(M), _fast_length(N)
        sd, se = interior_stencils()
        wbar = float(w.mean())
        sym = wbar * dct_symbol(sd, *self.pad) + lam * dct_symbol(se, *self.pad)
        self.inv = (1.0 / sym).astype(np.float32)
        if deflated:
            # the constants (the zero frequency, the only one the energy's symbol leaves to the data)
            # belong to the null space that :func:`deflated_pcg` solves exactly: at λ ~ 1e14 and up their
            # 1/wbar would swamp the rest (1/λ) in single precision
            self.inv[0, 0] = 0.0
        self.coarse = None
        while levels > 0 and min(m, n) < 8 * 2**levels:
            levels -= 1
        if levels > 0:
            c = 2**levels
            mc, nc = -(-m // c), -(-n // c)
            wc = np.zeros((mc * c + 1, nc * c + 1))
            wc[: m + 1, : n + 1] = w
            # each coarse node stands for the c × c fine nodes around it: their mean weight
            wc = uniform_filter(wc, size=c + 1, mode="nearest")[::c, ::c]
            Zc = value_map(mc, nc)
            data_weight = c * c
            if deflated:
                # the coarse null space (the quadratics) is projected out around the preconditioner; a data
                # weight of at least DEFLATED_DATA_FLOOR times the energy's bounds the coarse LU's condition
                # at any λ (a safeguard: without it 101×81 still converged at λ = 1e30, in 44 iterations
                # instead of 43; the modes it damps have less energy than that, CG takes them)
                data_weight = max(data_weight, DEFLATED_DATA_FLOOR * lam * c**-4)
            Kc = (data_weight * (Zc.T @ sp.diags(wc.ravel()) @ Zc) + lam * c**-4 * energy_matrix(mc, nc)).tocsr()
            # SPD: nested dissection of the coarse grid (:mod:`.ordering`), diagonal pivots
            self.coarse_solve = spd_solver(Kc, nested_dissection(Kc.indptr, Kc.indices, grid_points(mc + 2, nc + 2)))
            self.Px, self.Py = _chaikin(mc, levels, M), _chaikin(nc, levels, N)
            self.PxT, self.PyT = self.Px.T.tocsr(), self.Py.T.tocsr()
            self.cshape = (mc + 2, nc + 2)
            self.coarse = c
        self._buf = np.zeros(self.pad, dtype=np.float32)

    def __call__(self, r: np.ndarray) -> np.ndarray:
        M, N = self.shape
        buf = self._buf
        buf[:M, :N] = r.reshape(M, N)
        spec = fft.dctn(buf, norm="ortho", workers=-1)
        spec *= self.inv
        out = fft.idctn(spec, norm="ortho", workers=-1)[:M, :N].astype(np.float64).ravel()
        if self.coarse:
            rc = (self.PyT @ (self.PxT @ r.reshape(M, N)).T).T.ravel()  # Pᵀ r, one axis at a time
            sol = self.coarse_solve(rc)
            out += (self.Py @ (self.Px @ sol.reshape(self.cshape)).T).T.ravel()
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


def null_basis(m: int, n: int) -> np.ndarray:
    """Orthonormal columns spanning the energy's null space in the node elements' coefficients:
    the quadratics, whose control points ``g(a, b)`` are the quadratics of ``(a, b)`` (a biquadratic
    tensor spline reproduces them, and the value's twelfth of the mixed difference only adds a
    constant).  E of every column is zero to rounding (``tests/core/fitting/test_extreme.py``)."""
    return np.linalg.qr(_quadratic_columns(*_centred(m, n)))[0]


def _centred(m: int, n: int):
    """The control points' indices ``(a, b)`` on the ``(m+2) × (n+2)`` grid, centred and scaled to [−1, 1]."""
    return (
        (np.arange(m + 2.0) - (m + 1) / 2) / max(1.0, (m + 1) / 2),
        (np.arange(n + 2.0) - (n + 1) / 2) / max(1.0, (n + 1) / 2),
    )


def _quadratic_columns(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``1, a, b, a², a b, b²`` on the grid of ``a × b``, one column each."""
    A, B = np.meshgrid(a, b, indexing="ij")
    return np.stack([np.ones_like(A), A, B, A * A, A * B, B * B], axis=-1).reshape(-1, 6)


class Quadratics:
    """The energy's null space of :func:`null_basis` with its products done separably.

    ``V = C R⁻¹`` (``C`` the six quadratic columns on the ``(m+2) × (n+2)`` grid of control
    points, ``R`` from their QR), so ``Vᵀ v = R⁻ᵀ Cᵀ v`` needs the six moments of ``v`` (two
    sums over its rows and columns and one bilinear form) and ``V a`` is a quadratic evaluated
    on the grid: two passes over ``v`` instead of the six-column products with the dense ``V``
    (48 MB at 1001²), which took a fifth of each deflated CG iteration."""

    def __init__(self, m: int, n: int):
        self.shape = (m + 2, n + 2)
        self.a, self.b = _centred(m, n)
        self.V, R = np.linalg.qr(_quadratic_columns(self.a, self.b))  # null_basis(m, n) and its R
        self.Rinv = np.linalg.inv(R)

    def coefficients(self, v: np.ndarray) -> np.ndarray:
        """``Vᵀ v``."""
        a, b = self.a, self.b
        g = v.reshape(self.shape)
        rows, cols = g.sum(axis=1), g.sum(axis=0)
        moments = np.array([rows.sum(), a @ rows, b @ cols, (a * a) @ rows, a @ (g @ b), (b * b) @ cols])
        return self.Rinv.T @ moments

    def expand(self, coefficients: np.ndarray) -> np.ndarray:
        """``V coefficients``."""
        c = self.Rinv @ coefficients
        a, b = self.a, self.b
        out = np.multiply.outer(c[4] * a, b)
        out += (c[0] + c[1] * a + c[3] * a * a)[:, None]
        out += (c[2] * b + c[5] * b * b)[None, :]
        return out.ravel()

    def project(self, v: np.ndarray) -> np.ndarray:
        """``v − V Vᵀ v``."""
        return v - self.expand(self.coefficients(v))


def deflated_pcg(op, rhs, prec, basis, data_images, tol, maxiter):
    """``K c = rhs`` by PCG with the energy's null space split off exactly: ``(c, iterations, residual)``.

    ``K = Zᵀ W Z + λ Bᵀ H B`` and ``basis`` (:class:`Quadratics`: orthonormal, :func:`null_basis`) spans the null
    space of ``Bᵀ H B``, so ``K basis = Zᵀ W Z basis = data_images`` exactly, with no λ in it.
    With ``c = basis a + y``, ``y ⊥ basis``, ``a`` is eliminated (a 6 × 6 system of the data
    alone) and CG runs on the Schur complement in ``y``, projected, where ``λ Bᵀ H B`` is
    definite: its condition no longer grows with λ (without the split it does like λ, the
    preconditioner's mirror sides cannot carry the linear functions, and CG stalls from
    λ ≈ 1e10 on small grids, 1e14 on big ones).  ``op`` is never applied to a vector of the
    null space, so λ's rounding is relative to the part that λ acts on.
    """
    KV = data_images
    G = np.stack([basis.coefficients(KV[:, j]) for j in range(KV.shape[1])], axis=1)
    G = 0.5 * (G + G.T)
    Gi = np.linalg.pinv(G, rcond=1e-13, hermitian=True)
    project = basis.project

    def apply(y):
        return project(op(y) - KV @ (Gi @ (KV.T @ y)))

    rhs_null = basis.coefficients(rhs)
    b = project(rhs - KV @ (Gi @ rhs_null))
    y, it, res = pcg(apply, b, lambda r: project(prec(project(r))), tol, maxiter)
    a = Gi @ (rhs_null - KV.T @ y)
    return basis.expand(a) + y, it, res


#: Smallest λ of the local solver: below it the fit is the interpolant to rounding, which
#: this space cannot give stably (the paper's recursion is marginally stable; the node
#: elements' checkerboard modes leave the data untouched), and CG stalls.
MIN_SMOOTHING = 1e-6


def fft_symbol(stencil: np.ndarray, M: int, N: int) -> np.ndarray:
    """``stencil`` at the frequencies of ``numpy.fft.rfft2`` on an M × N grid."""
    return symbol(stencil, 2 * np.pi * np.fft.fftfreq(M), 2 * np.pi * np.fft.rfftfreq(N))


#: GCV scores this close (relative) count as equal: a flat curve at the top of the range.
FLAT_GCV = 1e-9


def gcv_lambda(d: np.ndarray, lo: float = -6.0, hi: float = 16.0, refinement: int = 1, curvature: float = 0.0):
    """λ minimising the GCV score of the Fourier model of the smoothing operator on ``d``.

    ``d``: the data less its least-squares quadratic (voids filled).  The model is the
    interior operator, translation invariant, so the influence matrix is diagonal in
    Fourier space with ``μ = q̂² / (q̂² + λ ê)`` (``q̂²``, ``ê`` the symbols of the data
    and energy stencils, odd parts included).  The data are first multiplied by a
    Hann window: without it the kinks of their periodic extension at the sides look
    like signal and GCV picks λ 20–30× too small (measured against the true error on
    Franke + 1 % noise; with it the choice is within 2× of the best λ).
    The range is ``[10**lo, 10**hi]`` and λ = ∞ (the least-squares quadratic, the
    limit of every smoothing) beyond it; ``at_edge`` says the optimum is at ``10**lo``,
    where the fit is all but the interpolant.  Returns ``(λ, score, at_edge)``.

    ``refinement`` r > 1: the spline grid is the data grid refined r times per cell (the
    data on every r-th node of it, the weights normalised to the spline's nodes, as in
    :func:`~trispline_core.fitting.functions.smooth` with ``knots=r``).  The data frequency
    Ω then sees the r² spline frequencies ``ω_k = (Ω + 2πk)/r`` that alias onto it, and the
    influence of frequency Ω is ``μ = Q/(Q + λ)`` with ``Q = Σ_k q̂²(ω_k)/ê(ω_k)`` (r = 1:
    the formula above).  ``curvature`` adds the curvature energy to the energy's symbol, as
    :func:`~trispline_core.smooth` does with ``curvature=``.

    Node weights do not enter the model (the fit uses them): the influence of a node of
    weight w at frequency Ω would be ``w q̂²/(w q̂² + λ ê)``, and binning the weights into
    the trace and the masked spectra into the residual was measured worse against the true
    surface (11× the best λ's error on 151² nodes, weights over e^±4) than the unweighted
    model, whose λ is within 10 % of the best (tests/core/fitting/test_gcv.py).
    """
    M, N = d.shape[:2]
    window = np.outer(np.hanning(M), np.hanning(N))
    sd, se = interior_stencils()
    if curvature:  # the energy E + curvature · E2 (:func:`.energy.curvature_rows`)
        from .smoothing_operator import curvature_table

        se = se.copy()
        se[4 - RADIUS : 5 + RADIUS, 4 - RADIUS : 5 + RADIUS] += curvature * curvature_table()[MARGIN, MARGIN]
    if refinement == 1:
        q2 = fft_symbol(sd, M, N).ravel()
        e = fft_symbol(se, M, N).ravel()
    else:  # Q = Σ_k q̂²/ê over the aliases, as q2/e with e = 1
        r = int(refinement)
        th0, ph0 = 2 * np.pi * np.fft.fftfreq(M), 2 * np.pi * np.fft.rfftfreq(N)
        q2 = np.zeros((M, N // 2 + 1))
        for k1 in range(r):
            for k2 in range(r):
                th, ph = (th0 + 2 * np.pi * k1) / r, (ph0 + 2 * np.pi * k2) / r
                qk, ek = symbol(sd, th, ph), symbol(se, th, ph)
                with np.errstate(divide="ignore", invalid="ignore"):
                    q2 += np.where(ek > 0, qk / np.where(ek > 0, ek, 1.0), np.where(qk > 0, np.inf, 0.0))
        q2 = q2.ravel()
        e = np.ones_like(q2)
    if d.ndim == 2:
        power = (np.abs(np.fft.rfft2(d * window)) ** 2).ravel()
    else:  # vector data (M, N, components): one λ, the spectra summed
        spectra = np.fft.rfft2(d * window[:, :, None], axes=(0, 1))
        power = (np.abs(spectra) ** 2).sum(axis=2).ravel()
    twice = np.ones((M, N // 2 + 1))  # rfft2 keeps half of the spectrum
    twice[:, 1 : (N + 1) // 2] = 2.0
    twice = twice.ravel()
    size = float(M * N)

    def score(ll):
        with np.errstate(invalid="ignore"):
            mu = np.where(np.isinf(q2), 1.0, q2 / (q2 + 10.0**ll * e))
        return float(np.dot(twice * (1 - mu) ** 2, power)) / (size - float(np.dot(twice, mu))) ** 2

    grid = np.arange(lo, hi + 1e-9, 0.25)
    s = np.array([score(g) for g in grid])
    b = int(np.argmin(s))
    if s[-1] <= s[b] * (1 + FLAT_GCV):
        # the score at 10**hi, where every non-quadratic mode is smoothed away, is the optimum
        # to rounding (the curve is flat up there): the limit λ → ∞, the least-squares
        # quadratic itself, whose solve is exact (CG does not converge at λ ~ 1e17)
        return float("inf"), float(s[-1]), False
    res = minimize_scalar(
        score, bounds=(grid[max(b - 1, 0)], grid[min(b + 1, grid.size - 1)]), method="bounded", options=dict(xatol=1e-3)
    )
    return float(10.0**res.x), float(res.fun), b == 0


def is_uniform(t: np.ndarray) -> bool:
    """True when the steps of ``t`` agree to :data:`UNIFORM_RTOL`."""
    steps = np.diff(t)
    return bool(np.ptp(steps) <= UNIFORM_RTOL * abs(steps.mean()))


def _filled(d: np.ndarray, w: np.ndarray) -> np.ndarray:
    """``d`` with the nodes of zero weight given their nearest weighted neighbour's value."""
    if np.all(w > 0):
        return d
    from scipy.ndimage import distance_transform_edt

    idx = distance_transform_edt(w <= 0, return_distances=False, return_indices=True)
    return d[tuple(idx)]


def fit_smoothing(
    x: np.ndarray, y: np.ndarray, data: np.ndarray, weights: np.ndarray | None, smoothing, tol: float = TOL
):
    """The smoothing fit on a uniform grid: ``(z, sx, sy, sxy, λ, gcv, SolverInfo)``.

    ``x, y`` validated uniform axes, ``data`` finite where ``weights > 0``,
    ``weights`` None (all 1) or >= 0 with mean 1 over the weighted nodes
    (:func:`.problem.check_weights` makes them so), ``smoothing`` a float > 0 or
    ``'auto'``.
    """
    if data.ndim == 3:
        return _fit_smoothing_vector(x, y, data, weights, smoothing, tol)
    start = time.perf_counter()
    m, n = len(x) - 1, len(y) - 1
    N = (m + 1) * (n + 1)
    h, k = (x[-1] - x[0]) / m, (y[-1] - y[0]) / n
    u, v = np.arange(m + 1.0), np.arange(n + 1.0)
    w = np.ones(data.shape) if weights is None else weights
    d = np.where(w > 0, data, 0.0)
    q0 = quadratic_part(u, v, d, w)  # in grid units
    z0, su0, sv0 = (q0[r * N : (r + 1) * N].reshape(m + 1, n + 1) for r in range(3))
    r = np.where(w > 0, d - z0, 0.0)
    scale = float(np.abs(r).max())
    if scale <= QUADRATIC_FLOOR * max(float(np.abs(d).max()), float(np.ptp(d[w > 0]))):
        scale = 0.0  # a quadratic to rounding: nothing to smooth
        r = np.zeros_like(r)
    gcv = None
    if smoothing == "auto":
        lam, gcv, _ = gcv_lambda(_filled(r, w) if scale > 0 else r)
        lam = max(lam, MIN_SMOOTHING)
    else:
        lam = float(smoothing)
    if lam < MIN_SMOOTHING:
        raise ValueError(
            f"`smoothing` = {lam:.3g} is below {MIN_SMOOTHING:g}, where the smoothing fit is "
            "the interpolant and cannot be solved stably: interpolate with smoothing=None, "
            "or give a λ >= 1e-6"
        )
    basis = LocalBasis(m, n, sides=False, ridges=False)
    c, it, res = np.zeros(basis.size), 0, 0.0
    if scale > 0 and np.isfinite(lam):  # λ = ∞ ('auto'): the quadratic alone
        c, it, res, lam = _solve(m, n, w, r / scale, lam, smoothing == "auto", tol)
        c *= scale
    zr, su, sv, tw = basis.parameters(c)
    z = z0 + zr
    sx = (su0 + su) / h
    sy = (sv0 + sv) / k
    cell = (tw[:m, :n] + twists_from_7(u, v, z0, su0, sv0)) / (h * k)
    sxy = fill_twists(x, y, cell, sx, sy)
    info = SolverInfo("local", it, float(res), tol, basis.size, time.perf_counter() - start)
    return z, sx, sy, sxy, lam, gcv, info


def _fit_smoothing_vector(x, y, data, weights, smoothing, tol):
    """:func:`fit_smoothing` of vector data ``(m+1, n+1, d)``: the same λ for every component
    (``'auto'``: GCV of the spectra summed over the components), so that rotating the data
    rotates the fit; the parameters get the trailing axis."""
    start = time.perf_counter()
    gcv = None
    if smoothing == "auto":
        m, n = len(x) - 1, len(y) - 1
        N = (m + 1) * (n + 1)
        u, v = np.arange(m + 1.0), np.arange(n + 1.0)
        w = np.ones(data.shape[:2]) if weights is None else weights
        parts = []
        for r in range(data.shape[2]):
            d = np.where(w > 0, data[..., r], 0.0)
            z0 = quadratic_part(u, v, d, w)[:N].reshape(m + 1, n + 1)
            parts.append(_filled(np.where(w > 0, d - z0, 0.0), w))
        smoothing, gcv, _ = gcv_lambda(np.stack(parts, axis=-1))
        smoothing = max(smoothing, MIN_SMOOTHING)
    fits = [fit_smoothing(x, y, data[..., r], weights, smoothing, tol) for r in range(data.shape[2])]
    z, sx, sy, sxy = (np.stack([f[a] for f in fits], axis=-1) for a in range(4))
    infos = [f[6] for f in fits]
    info = SolverInfo(
        "local",
        sum(i.iterations for i in infos),
        max(i.residual for i in infos),
        tol,
        infos[0].free,
        time.perf_counter() - start,
    )
    return z, sx, sy, sxy, smoothing, gcv, info


def _solve(m: int, n: int, w: np.ndarray, r: np.ndarray, lam: float, auto: bool, tol: float):
    """``(c, iterations, residual, λ)`` of ``K c = Zᵀ W r`` by preconditioned CG.

    ``auto``: when CG does not converge within :data:`AUTO_MAXITER`, λ is raised
    tenfold, at most :data:`AUTO_RAISES` times (the λ used is returned)."""
    for attempt in range(AUTO_RAISES + 1 if auto else 1):
        op = StencilOperator(m, n, w, lam) if min(m, n) >= 2 * MARGIN - 1 else Operator(m, n, w, lam)
        deflated = lam >= DEFLATE_FROM
        prec = Preconditioner(m, n, w, lam, coarse_levels(lam, m, n), deflated)
        maxiter = AUTO_MAXITER if auto else MAXITER
        if deflated:
            space = Quadratics(m, n)
            Z = value_map(m, n)
            KV = np.stack([op.rhs((Z @ space.V[:, j]).reshape(m + 1, n + 1)) for j in range(6)], axis=1)
            c, it, res = deflated_pcg(op, op.rhs(r), prec, space, KV, tol, maxiter)
        else:
            c, it, res = pcg(op, op.rhs(r), prec, tol, maxiter)
        if res <= tol:
            return c, it, res, lam
        if auto and attempt < AUTO_RAISES:
            lam *= 10.0  # the next λ that the solver reaches (reported in s.smoothing)
    what = (
        f"; with 'auto', GCV's λ was raised tenfold {AUTO_RAISES} times"
        if auto
        else "; a larger `smoothing` converges faster"
    )
    raise ConvergenceError(
        f"the smoothing solve did not converge: relative residual {res:.2g} after "
        f"{it} conjugate-gradient iterations (λ = {lam:.3g}){what}; give more data "
        "weight (fewer or smaller voids) or a larger λ"
    )
