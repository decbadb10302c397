"""The interpolating global fit on a grid closed in both directions, solved by the FFT.

A surface closed both ways (a torus-like solid through 3-D points) is interpolated on
evenly spaced parameters only (:func:`.solvers._direct_interpolation` refuses the others).
On such a grid every cell is the same cell: the energy ``‖G q‖²`` and the C¹ rows ``A q = b``
of :func:`.direct.fit_direct`, folded onto the ``m × n`` distinct nodes of the torus (the
repeated last row and column are their first ones), commute with the grid's translations.
Their Gram operators ``H = G_sᵀ G_s`` and ``Q = A_sᵀ A_s`` on the unknowns ``s = (h S10,
k S01)`` are block circulant, and the 2-D FFT turns the KKT system into one problem of two
unknowns per frequency ``(θ, φ)``:

    minimise  ŝᴴ Ĥ ŝ + 2 Re ĝᴴ ŝ   subject to   Q̂ ŝ = r̂,

with ``g = G_sᵀ G_z d`` and ``r = A_sᵀ (b − A_z d)`` from the node values ``d``.  ``Q̂`` is
2 × 2 Hermitian: where it is regular the conditions alone fix ``ŝ = Q̂⁻¹ r̂``; on the lines
``θ = 0`` and ``φ = 0`` (functions constant along one axis) one direction is free (both at
``(0, 0)``), and at ``θ = φ = ±2π/3`` when 3 divides m and n; there the energy chooses.
(Those are the zeros of Q̂ measured on grids from 12² to 60², 20 × 35, 24 × 18 and 36 × 12:
exact zeros to rounding, the other eigenvalues above 4e-9 of the largest.)  That structure is
checked, not assumed: the symbols
are measured from the assembled matrices (their response to a unit vector at one node) and
compared with the matrices on a random vector, the free directions' eigenvalues must be zero
to rounding and the others not, and the data must meet the conditions' range; otherwise
:func:`interpolating_solve` returns None and the caller factorises the KKT system as before.
The cost is a few sparse products and FFTs of the grid: 153² nodes in 0.16 s, where the KKT
factorisation took 4.7 s (``benchmarks/bench_points.py --closed 153``), with the same
answer to 1e-10 of the parameters (tests/core/fitting/test_circulant.py).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

__all__ = ["interpolating_solve"]

#: Largest relative disagreement of the measured symbols with the sparse operators on a
#: random vector (rounding is ~1e-15; a grid whose cells differ fails by far more).
_CIRCULANT_RTOL = 1e-10
#: Free directions: eigenvalues of Q̂ at most this fraction of its largest (measured: 4e-12
#: at 153², against 1e-9 for the smallest fixed one there).
_FREE_RTOL = 1e-9
#: Fixed directions: eigenvalues above this fraction of the largest, or the solve is refused.
_FIXED_RTOL = 1e-13


def _fold(m: int, n: int) -> sp.csr_matrix:
    """``(m+1)(n+1) × m n``: each node of the closed grid from its distinct node (indices mod m, n)."""
    I, J = np.meshgrid(np.arange(m + 1), np.arange(n + 1), indexing="ij")
    rows = np.arange((m + 1) * (n + 1))
    return sp.csr_matrix((np.ones(rows.size), (rows, ((I % m) * n + (J % n)).ravel())), shape=(rows.size, m * n))


def _symbol(M: sp.csr_matrix, m: int, n: int) -> np.ndarray:
    """The symbol ``(m, n, 2, 2)`` of ``Mᵀ M`` on the unknowns ``(2, m, n)``: its response to a
    unit vector at node (0, 0) of each kind, transformed."""
    kernel = np.empty((2, 2, m, n))
    for kind in range(2):
        e = np.zeros(2 * m * n)
        e[kind * m * n] = 1.0
        kernel[:, kind] = (M.T @ (M @ e)).reshape(2, m, n)
    return np.moveaxis(np.fft.fft2(kernel, axes=(2, 3)), (0, 1), (2, 3))


def _apply(symbol: np.ndarray, v: np.ndarray, m: int, n: int) -> np.ndarray:
    """``Mᵀ M v`` through the symbol (``v`` of ``2 m n``)."""
    vh = np.moveaxis(np.fft.fft2(v.reshape(2, m, n), axes=(1, 2)), 0, 2)
    out = np.einsum("abij,abj->abi", symbol, vh)
    return np.real(np.fft.ifft2(np.moveaxis(out, 2, 0), axes=(1, 2))).ravel()


def _is_circulant(M: sp.csr_matrix, symbol: np.ndarray, m: int, n: int) -> bool:
    v = np.random.default_rng(0).standard_normal(2 * m * n)
    exact = M.T @ (M @ v)
    return bool(np.abs(_apply(symbol, v, m, n) - exact).max() <= _CIRCULANT_RTOL * max(np.abs(exact).max(), 1e-300))


def interpolating_solve(G, A, b, d: np.ndarray, shape: tuple[int, int]) -> np.ndarray | None:
    """Scaled ``(h S10, k S01)`` at every node (``2 N`` rows, like the KKT solve's), or None.

    ``G, A, b``: the energy rows and the (row-normalised) C¹ and seam rows of
    :func:`.direct.fit_direct` over ``(z, h S10, k S01)``, ``d`` the node values less their
    quadratic part (``(N,)`` or ``(N, components)``), ``shape = (m+1, n+1)`` of a grid closed
    in both directions.  None when the grid is not translation invariant, the conditions do
    not have the structure above, or the data do not meet them (then factorise).
    """
    m, n = shape[0] - 1, shape[1] - 1
    N = shape[0] * shape[1]
    fold = _fold(m, n)
    fold2 = sp.block_diag([fold, fold], format="csr")
    Gs, As = (G[:, N : 3 * N] @ fold2).tocsr(), (A[:, N : 3 * N] @ fold2).tocsr()
    # the rows again normalised to their largest coefficient once folded: a seam row's coefficients
    # at a node and at its repeated copy are one coefficient now, as in the interior rows (without
    # this the seam rows of oblong cells are scaled otherwise, and Q is not circulant)
    # (the rows tying a repeated node to its first copy fold to zero, or to rounding: dropped)
    scale = abs(As).max(axis=1).toarray().ravel()
    keep = np.flatnonzero(scale > 1e-12 * scale.max())
    scale = sp.diags(1.0 / scale[keep]) @ sp.eye(As.shape[0], format="csr")[keep]
    As = (scale @ As).tocsr()
    H, Q = _symbol(Gs, m, n), _symbol(As, m, n)
    if not (_is_circulant(Gs, H, m, n) and _is_circulant(As, Q, m, n)):
        return None
    vector = d.ndim == 2
    dd = d if vector else d[:, None]
    comps = dd.shape[1]
    g = Gs.T @ (G[:, :N] @ dd)
    bb = b if b.ndim == 2 else b[:, None]
    r = As.T @ (scale @ (bb - A[:, :N] @ dd))
    gh = np.moveaxis(np.fft.fft2(g.reshape(2, m, n, comps), axes=(1, 2)), 0, 2)  # (m, n, 2, comps)
    rh = np.moveaxis(np.fft.fft2(r.reshape(2, m, n, comps), axes=(1, 2)), 0, 2)
    lam, V = np.linalg.eigh(Q)  # ascending eigenvalues, eigenvectors in the columns
    top = float(lam.max())
    free = np.zeros(lam.shape, bool)
    free[0, :, 0] = free[:, 0, 0] = True  # the lines θ = 0 and φ = 0: the smallest one
    free[0, 0, 1] = True  # (0, 0): both
    if m % 3 == 0 and n % 3 == 0:  # and θ = φ = ±2π/3 (measured on 12² … 60², 24 × 18, 36 × 12)
        free[m // 3, n // 3, 0] = free[2 * m // 3, 2 * n // 3, 0] = True
    if top <= 0 or lam[free].max() > _FREE_RTOL * top or lam[~free].min() <= _FIXED_RTOL * top:
        return None
    Vh = np.conj(np.swapaxes(V, -1, -2))
    c = np.einsum("abij,abjc->abic", Vh, rh)  # r̂ in Q̂'s eigenvectors
    if np.abs(c[free]).max(initial=0.0) > 1e-9 * max(float(np.abs(c).max()), 1e-300):
        return None  # data outside the conditions' range: no interpolant here
    c = np.where(free[..., None], 0.0, c / np.where(free, 1.0, lam)[..., None])
    s = np.einsum("abij,abjc->abic", V, c)  # the part the conditions fix
    # the free directions: minimise the energy over them, one per line frequency, two at (0, 0)
    lines = free[..., 0] & ~free[..., 1]
    v = V[lines][:, :, 0]  # (k, 2)
    Hl = H[lines]
    num = np.einsum("ki,kij,kjc->kc", np.conj(v), Hl, s[lines]) + np.einsum("ki,kic->kc", np.conj(v), gh[lines])
    den = np.einsum("ki,kij,kj->k", np.conj(v), Hl, v)
    s[lines] -= v[:, :, None] * (num / den[:, None])[:, None, :]
    s[0, 0] = -np.linalg.solve(H[0, 0], gh[0, 0])
    out = np.real(np.fft.ifft2(np.moveaxis(s, 2, 0), axes=(1, 2))).reshape(2 * m * n, comps)
    out = fold2 @ out
    return out if vector else out[:, 0]
