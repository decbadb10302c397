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
factorisation took 4.7 s (``benchmarks/bench_points.py --closed 153``).

A grid closed one way (a tube) with even steps around: :func:`interpolating_solve_closed_one_way`
transforms along the closed direction only, and each frequency is a sparse, banded KKT system
over one line of the open direction (any steps along it).  The rows must be exact translates of
a few patterns around (:func:`_row_classes` checks it; uneven steps around are left to the
factorisation).  153² tube: 1.2 s against 5.0 s.

Against the factorisation (tests/core/fitting/test_circulant.py): the same energy to 1e-12, the
same surface to 1e-13 of its size, first-order optimality to 1e-12.  (The comparison found the
factorisation's refinement stopping too early on tubes with uneven steps along: optimality 1.8e-3,
the surface 5e-4 of its size off; :meth:`.direct.KKT.solve` now refines while it converges.)
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

__all__ = ["closed_solve", "interpolating_solve", "interpolating_solve_closed_one_way"]

#: Largest relative disagreement of the measured symbols with the sparse operators on a
#: random vector (rounding is ~1e-15; a grid whose cells differ fails by far more).
_CIRCULANT_RTOL = 1e-10
#: Free directions: eigenvalues of Q̂ at most this fraction of its largest (measured: 4e-12
#: at 153², against 1e-9 for the smallest fixed one there).
_FREE_RTOL = 1e-9
#: Fixed directions: eigenvalues above this fraction of the largest, or the solve is refused.
_FIXED_RTOL = 1e-13


def _fold(distinct: np.ndarray, size: int) -> sp.csr_matrix:
    """``N × size``: each node of the closed grid from its distinct node, ``distinct`` (one index per node)."""
    rows = np.arange(distinct.size)
    return sp.csr_matrix((np.ones(rows.size), (rows, distinct.ravel())), shape=(rows.size, size))


def _folded(G, A, fold: sp.csr_matrix):
    """``(fold2, G_s, A_s, rescale)``: the energy and C¹ rows on the distinct nodes' ``(h S10, k S01)``.

    ``fold`` maps the distinct nodes to all nodes (``fold2`` does it for both unknowns).  The C¹
    rows are normalised again to their largest coefficient once folded (a seam row's coefficients
    at a node and at its repeated copy are one coefficient now, as in the interior rows; without
    this the seam rows of oblong cells are scaled otherwise, and the rows are no translates), and
    the rows tying a repeated node to its first copy, which fold to zero or to rounding, are
    dropped; ``rescale`` does both to a right-hand side.
    """
    N = fold.shape[0]
    fold2 = sp.block_diag([fold, fold], format="csr")
    Gs, As = (G[:, N : 3 * N] @ fold2).tocsr(), (A[:, N : 3 * N] @ fold2).tocsr()
    scale = abs(As).max(axis=1).toarray().ravel()
    keep = np.flatnonzero(scale > 1e-12 * scale.max())
    rescale = sp.diags(1.0 / scale[keep]) @ sp.eye(As.shape[0], format="csr")[keep]
    return fold2, Gs, (rescale @ As).tocsr(), rescale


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
    I, J = np.meshgrid(np.arange(m + 1), np.arange(n + 1), indexing="ij")
    fold2, Gs, As, rescale = _folded(G, A, _fold((I % m) * n + J % n, m * n))
    H, Q = _symbol(Gs, m, n), _symbol(As, m, n)
    if not (_is_circulant(Gs, H, m, n) and _is_circulant(As, Q, m, n)):
        return None
    vector = d.ndim == 2
    dd = d if vector else d[:, None]
    comps = dd.shape[1]
    g = Gs.T @ (G[:, :N] @ dd)
    bb = b if b.ndim == 2 else b[:, None]
    r = As.T @ (rescale @ (bb - A[:, :N] @ dd))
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


# --------------------------------------------------------------------------- closed one way
def _row_classes(M: sp.csr_matrix, P: int, L: int, repeats: bool = False):
    """The rows of ``M`` (columns ``(kind, p, q)``, ``q`` periodic of length ``L``) as translates.

    Returns ``(reps, template, start)``: ``reps[δ]`` the ``T × 2P`` coefficients of the ``T``
    distinct row patterns at offset δ from their start, and for every row its pattern and its
    start ``q``; or None when the rows are not the ``L`` translates of each pattern exactly once.
    ``repeats``: a pattern may occur ``c`` times at every start (energy rows that differ in their
    node-value part only), and its representative is scaled by √c (the Gram operator is the same).
    """
    M = M.tocsr()
    M = M[np.flatnonzero(np.diff(M.indptr))]  # rows on the node values alone say nothing here
    M.sort_indices()
    rows = np.repeat(np.arange(M.shape[0]), np.diff(M.indptr))
    kp, q = np.divmod(M.indices, L)
    first = q[M.indptr[:-1]][rows]
    signed = (q - first + L // 2) % L - L // 2  # offsets from the row's first entry, small
    lowest = np.minimum.reduceat(signed, M.indptr[:-1]) if M.nnz else np.zeros(0, int)
    start = (q[M.indptr[:-1]] + lowest) % L
    delta = (q - start[rows]) % L
    width = int(delta.max()) + 1
    if width > L // 2:
        return None
    shifted = sp.csr_matrix((M.data, (rows, kp * width + delta)), shape=(M.shape[0], 2 * P * width))
    probe = np.random.default_rng(1).standard_normal(shifted.shape[1])
    key = shifted @ probe
    size = max(float(np.abs(key).max()), 1e-300)
    _, first_of, template = np.unique(np.round(key / size * 1e9), return_index=True, return_inverse=True)
    T = first_of.size
    counts = np.zeros((T, L), int)
    np.add.at(counts, (template, start), 1)
    if not np.all(counts == counts[:, :1]) or not (repeats or np.all(counts == 1)):
        return None
    rep = (sp.diags(np.sqrt(counts[:, 0].astype(float))) @ shifted[first_of]).tocoo()
    kps, deltas = np.divmod(rep.col, width)
    reps = [
        sp.csr_matrix((rep.data[deltas == dd], (rep.row[deltas == dd], kps[deltas == dd])), shape=(T, 2 * P))
        for dd in range(width)
    ]
    # the rows of one pattern must be exact translates: their shifted rows equal the representative's
    if abs(shifted - shifted[first_of][template]).max() > 1e-12 * max(abs(shifted).max(), 1e-300):
        return None
    return reps, template, start


def _block(reps, l: int, L: int) -> sp.csr_matrix:
    """The Fourier block of frequency ``l`` of the rows ``reps`` (:func:`_row_classes`)."""
    out = reps[0].astype(complex)
    for dd in range(1, len(reps)):
        out = out + np.exp(2j * np.pi * l * dd / L) * reps[dd]
    return out.tocsr()


def interpolating_solve_closed_one_way(G, A, b, d: np.ndarray, shape: tuple[int, int], axis: int):
    """:func:`interpolating_solve` for a grid closed along ``axis`` only (0: x, 1: y), or None.

    The FFT along the closed direction splits the KKT system into one system per frequency
    over a line of the open direction: ``[[Ĥ_l, Â_lᴴ], [Â_l, 0]]``, sparse and banded, each
    factorised and refined by :class:`.direct.KKT`, as the whole grid's is.  The rows of ``G``
    and ``A`` must be the exact translates of a few patterns along the closed direction
    (checked: :func:`_row_classes`).
    """
    from ..errors import SingularSystemError
    from .direct import KKT  # direct imports this module

    m, n = shape[0] - 1, shape[1] - 1
    N = shape[0] * shape[1]
    I, J = np.meshgrid(np.arange(m + 1), np.arange(n + 1), indexing="ij")
    if axis == 1:
        L, P, p, q = n, m + 1, I, J % n
    else:
        L, P, p, q = m, n + 1, J, I % m
    fold2, Gs, As, rescale = _folded(G, A, _fold(p * L + q, P * L))
    classes_g, classes_a = _row_classes(Gs, P, L, repeats=True), _row_classes(As, P, L)
    if classes_g is None or classes_a is None:
        return None
    vector = d.ndim == 2
    dd = d if vector else d[:, None]
    bb = b if b.ndim == 2 else b[:, None]
    comps = dd.shape[1]
    g = Gs.T @ (G[:, :N] @ dd)  # (2 P L, comps)
    c = rescale @ (bb - A[:, :N] @ dd)  # per kept row
    gh = np.fft.fft(g.reshape(2 * P, L, comps), axis=1)  # (2P, L, comps)
    reps_a, template, start = classes_a
    T = reps_a[0].shape[0]
    cl = np.zeros((T, L, comps))
    cl[template, start] = c
    ch = np.fft.fft(cl, axis=1)  # (T, L, comps)
    reps_g = classes_g[0]
    out = np.zeros((2 * P, L, comps), complex)
    for l in range(L // 2 + 1):
        Gl, Al = _block(reps_g, l, L), _block(reps_a, l, L)
        H = (Gl.conj().T @ Gl).tocsr()
        s = 1.0 / max(float(np.abs(H.diagonal()).mean()), 1e-300)
        try:
            kkt = KKT(s * H, Al)
        except SingularSystemError:
            return None
        x = kkt.solve(np.concatenate([-s * gh[:, l], ch[:, l]]))
        out[:, l] = x[: 2 * P]
        if 0 < l < L - l:
            out[:, L - l] = np.conj(x[: 2 * P])
    s_red = np.real(np.fft.ifft(out, axis=1)).reshape(2 * P * L, comps)
    full = fold2 @ s_red
    return full if vector else full[:, 0]


def closed_solve(G, A, b, d: np.ndarray, shape: tuple[int, int], periodic: tuple[bool, bool]):
    """The FFT solve for the closed directions ``periodic`` (both, or one), or None (factorise)."""
    if periodic[0] and periodic[1]:
        return interpolating_solve(G, A, b, d, shape)
    if periodic[0] or periodic[1]:
        return interpolating_solve_closed_one_way(G, A, b, d, shape, 0 if periodic[0] else 1)
    return None
