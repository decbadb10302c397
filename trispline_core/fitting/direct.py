"""The direct global solve: all free parameters of the C¹ space at once, by one sparse factorisation.

The unknowns are ``q = (z, S10, S01)`` at the nodes; the cell twists are
eliminated with condition (7) (:func:`.energy.twist_map`), conditions (5) and (6)
stay as constraint rows ``A q = b``, and so do prescribed side derivatives
(``slopes``).  The energy E of :mod:`.energy` is minimised subject to them,
either with the data interpolated or, with ``smoothing``, beside a least-squares
data term.  The KKT system

    [[H, Aᵀ], [A, −εI]] [q; μ] = [g; b]

(ε = 1e-13 after scaling, removed again by iterative refinement against ε = 0)
is put in nested-dissection order of the grid (:mod:`.ordering`) and factorised
once by SuperLU with diagonal pivots (:class:`KKT`).  Its size is about 4
(interpolation) or 5 (smoothing) times the number of nodes and its time grows
like N^1.5 (``benchmarks/bench_direct.py`` measures time and memory against
SuperLU's own COLAMD order, ``order='colamd'``).  ``smoothing='auto'`` chooses λ
by GCV (:mod:`.gcv`), one factorisation per λ.

The size limits and the choice between this and the iterative solve are made by
:mod:`.solvers`; :func:`fit_direct` solves whatever it is given.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import splu

from ..errors import ConstraintError, SingularSystemError
from . import circulant
from .energy import Layout, c1_rows, energy_rows, fill_twists, node_spacing, quadratic_part, seam_rows, twist_map
from .gcv import choose_by_gcv
from .ordering import saddle_point_order

__all__ = ["KKT_ORDERS", "SLOPE_TOL", "KKT", "DirectSolution", "fit_direct", "slope_constraints"]

#: Orders of the KKT factorisation: ``'nested'``, nested dissection of the grid (:mod:`.ordering`)
#: with diagonal pivots; ``'colamd'``, SuperLU's COLAMD column order with partial pivoting (the
#: former method, kept for ``benchmarks/bench_direct.py`` and the tests).
KKT_ORDERS = ("nested", "colamd")
#: Relative tolerance for "prescribed slopes are met" (also the corner-agreement tolerance).
SLOPE_TOL = 1e-9

_EPS = 1e-13  # multiplier-block regularisation (relative, after scaling)
_REFINE = 4  # steps of iterative refinement against the unregularised KKT matrix, at least ...
_REFINE_MAX = 60  # ... and at most, while the correction shrinks (KKT.solve)
_PIVOT_THRESH = 0.0  # SuperLU takes the (nonzero) diagonal pivot of the nested-dissection order
#: What makes a solve be retried (COLAMD after the nested order; fewer seam sides): the system or its
#: constraints failed, nothing else (a bug raising ValueError propagates).
_RETRY = (ConstraintError, SingularSystemError)


class DirectSolution(NamedTuple):
    """Node parameters of :func:`fit_direct` and what it used."""

    z: np.ndarray
    sx: np.ndarray
    sy: np.ndarray
    sxy: np.ndarray
    smoothing: float | None
    gcv: float | None
    slopes: dict
    free: int
    """Free parameters of the C¹ space (3m + 3n + 2, plus N when smoothing)."""
    how: str = "kkt"
    """``'kkt'``: the KKT factorisation; ``'fft'``: :mod:`.circulant` (a closed grid, even steps)."""


# --------------------------------------------------------------------------- linear algebra


class KKT:
    """Factorised ``[[H, Aᵀ], [A, −εI]]`` with refinement against ε = 0.

    ``shape`` ``(m+1, n+1)`` is the node grid: unknown ``v`` belongs to node
    ``v mod N`` (node ``(i, j)`` at ``i (n+1) + j``).  With it and
    ``order='nested'`` the system is put in nested-dissection order of the grid
    (:func:`_saddle_order`) and factorised by SuperLU in that order with diagonal
    pivots (``perm``: the order, if already known for this sparsity pattern);
    without ``shape`` or with ``order='colamd'`` SuperLU orders the columns
    itself by COLAMD with partial pivoting, the former method.  A failed
    factorisation raises :class:`~trispline_core.SingularSystemError` naming what failed; ``slopes_given`` says
    whether prescribed slopes may be the cause.
    """

    def __init__(
        self,
        H: sp.spmatrix,
        A: sp.spmatrix,
        shape: tuple[int, int] | None = None,
        perm: np.ndarray | None = None,
        *,
        order: str = "nested",
        slopes_given: bool = False,
    ):
        if order not in KKT_ORDERS:
            raise ValueError(f"unknown KKT `order` {order!r}; allowed: " + ", ".join(map(repr, KKT_ORDERS)))
        self.nv, self.nc = H.shape[0], A.shape[0]
        K = sp.bmat([[H, A.conj().T], [A, None]], format="csc")  # Hermitian for the FFT's complex blocks
        reg = sp.diags(np.r_[np.zeros(self.nv), np.full(self.nc, -_EPS)], format="csc")
        self.K = K
        self.perm = None
        try:
            if shape is None or order == "colamd":
                self.lu = splu((K + reg).tocsc(), permc_spec="COLAMD")
            else:
                self.perm = _saddle_order(H, A, shape) if perm is None else perm
                Kp = (K + reg).tocsr()[self.perm][:, self.perm].tocsc()
                self.lu = splu(
                    Kp, permc_spec="NATURAL", diag_pivot_thresh=_PIVOT_THRESH, options=dict(SymmetricMode=True)
                )
        except RuntimeError as exc:
            what = "is singular" if "singular" in str(exc).lower() else "could not be factorised"
            why = (
                "the prescribed `slopes` cannot be honoured together with the C¹ conditions"
                if slopes_given
                else "no `slopes` were given, so this is a numerical breakdown of the factorisation "
                "(very unequal grid steps?); make the steps more even, or on measured data "
                "smooth (smoothing='auto')"
            )
            raise SingularSystemError(f"the KKT matrix of the global fit {what} (SuperLU: {exc}): {why}") from None

    def solve_once(self, rhs: np.ndarray) -> np.ndarray:
        """``(K − εI_c)⁻¹ rhs`` from the factors, no refinement (``rhs`` 1-D or 2-D).

        The columns of a 2-D ``rhs`` are solved one at a time: SuperLU's multi-column solve goes
        through other BLAS kernels, whose rounding differs from the single-column solve's by
        ~1e-11 on some machines, and a vector fit must be its components' fits bit for bit."""
        if rhs.ndim == 2:
            return np.stack([self.solve_once(np.ascontiguousarray(rhs[:, c])) for c in range(rhs.shape[1])], axis=1)
        if self.perm is None:
            return self.lu.solve(rhs)
        out = np.empty_like(rhs)
        out[self.perm] = self.lu.solve(np.ascontiguousarray(rhs[self.perm]))
        return out

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        """``K⁻¹ rhs`` by the factors and iterative refinement against the unregularised ``K``, column
        by column (so that a vector fit is its components' fits bit for bit): at least
        :data:`_REFINE` steps, then on while the correction at least halves at each step and is above
        rounding, at most :data:`_REFINE_MAX` (on a tube of 15 × 19 points closed around with uneven
        steps along, four steps left first-order optimality at 1.8e-3 and 27 reach 1e-12, the
        correction shrinking 3× per step; on the 153² wavy tube four steps leave 7e-8 and the
        correction shrinks by 0.8 per step, where going on would double the fit's time)."""
        if rhs.ndim == 2:
            return np.stack([self.solve(np.ascontiguousarray(rhs[:, c])) for c in range(rhs.shape[1])], axis=1)
        sol = self.solve_once(rhs)
        previous = np.inf
        for step in range(_REFINE_MAX):
            correction = self.solve_once(rhs - self.K @ sol)
            sol = sol + correction
            # the unknowns' part: the multipliers of dependent rows wander in their null space, harmlessly
            size = float(np.abs(correction[: self.nv]).max())
            if step + 1 >= _REFINE and (size <= 1e-13 * float(np.abs(sol[: self.nv]).max()) or size >= 0.5 * previous):
                break
            previous = size
        return sol


def _saddle_order(H: sp.spmatrix, A: sp.spmatrix, shape: tuple[int, int]) -> np.ndarray:
    """Nested-dissection order of the KKT system from the unknowns' nodes (see :class:`KKT`).

    Interpolation (unknowns S10, S01; H well scaled, eigenvalues within about two
    decades): the whole KKT graph is dissected.  Smoothing (z among the unknowns;
    H spans many decades, from the data term to λ E): every constraint after its
    last unknown, the safe order, since a constraint eliminated before its unknowns
    acts as a penalty 1/ε that these scales cannot absorb (measured: wrong digits).
    """
    rows, cols = shape
    nodes = rows * cols
    node = np.arange(H.shape[0]) % nodes
    points = np.stack([node // cols, node % cols], axis=1)
    pattern = H.tocsr().copy()
    pattern.data = np.ones_like(pattern.data)
    Ab = A.tocsr().copy()
    Ab.data = np.ones_like(Ab.data)
    interpolation = H.shape[0] == 2 * nodes
    if not interpolation:
        pattern = (pattern + Ab.T @ Ab).tocsr()
    return saddle_point_order(
        pattern.indptr, pattern.indices, Ab.indptr, Ab.indices, points, constraints_last=not interpolation
    )


def _normalise_rows(A: sp.csr_matrix, b: np.ndarray):
    scale = abs(A).max(axis=1).toarray().ravel()
    scale[scale == 0] = 1.0
    D = sp.diags(1 / scale)
    return (D @ A).tocsr(), b / scale.reshape((-1,) + (1,) * (b.ndim - 1))


def slope_constraints(layout: Layout, prescribed):
    """Rows ``C q = c`` of the prescribed slopes (q = (z, S10, S01)), a label per row,
    and the validated ``slopes``, from the result of :func:`.problem.prescribed`.

    ``prescribed`` may also be a list of such results, one per component of vector
    data, prescribing the same keys: ``C`` is shared and ``c`` has one column per component.
    """
    if isinstance(prescribed, list):
        parts = [slope_constraints(layout, p) for p in prescribed]
        used = {key: np.stack([p[3][key] for p in parts], axis=-1) for key in parts[0][3]}
        return parts[0][0], np.stack([p[1] for p in parts], axis=-1), parts[0][2], used
    sxn, syn, used, labels = prescribed
    N, n = layout.N, layout.n
    keyed = sorted(((d + 1) * N + i * (n + 1) + j, (d, i, j)) for d, i, j in labels)
    cols = np.array([col for col, _ in keyed], dtype=np.int64)
    C = sp.csr_matrix((np.ones(cols.size), (np.arange(cols.size), cols)), shape=(cols.size, 3 * N))
    c = np.array([(sxn, syn)[d][i, j] for _, (d, i, j) in keyed], dtype=float)
    return C, c, [labels[key] for _, key in keyed], used


# --------------------------------------------------------------------------- the fit


def fit_direct(
    x: np.ndarray,
    y: np.ndarray,
    data: np.ndarray,
    *,
    smoothing=None,
    prescribed=None,
    order: str = "nested",
    weights: np.ndarray | None = None,
    periodic: tuple[bool, bool] = (False, False),
    seams=None,
) -> DirectSolution:
    """Node parameters of the global method by one KKT solve (no size limits checked here).

    ``x, y, data`` validated (``m, n >= 2``); ``data`` of shape ``(m+1, n+1)`` or
    ``(m+1, n+1, d)`` (vector data: one factorisation, one right-hand side per
    component; the parameters then have the trailing axis too); ``smoothing`` None,
    a float >= 0 or ``'auto'`` (validated; vector data share λ and GCV sums over the
    components); ``prescribed`` the result of :func:`.problem.prescribed` (None:
    no slopes; a list of them for vector data); ``order`` one of :data:`KKT_ORDERS`;
    ``weights`` (smoothing only) node weights >= 0, normalised to mean 1 over the
    weighted nodes (None: all 1); ``periodic`` the closed directions (the last node
    row/column repeats the first: :func:`.energy.seam_rows` ties them, the seam is C¹).

    ``seams``: ``[(side, targets), ...]`` (a list of them per component for vector data),
    the prescribed cross derivative at the midpoint of every edge of a side
    (:func:`.problem.seam_targets`).  With the node values they make the cross
    derivative, a quadratic on each edge, match a target of degree <= 2 along the whole
    edge.  They are met exactly where the C¹ space allows it; otherwise (their rows make
    the system inconsistent: a target that is no quadratic along the side, or two sides
    asking for different twists at their corner) the slopes are met at the nodes only, as
    without them (``TriSpline.seam_angles`` reports what was reached).
    """
    if order not in KKT_ORDERS:
        raise ValueError(f"unknown KKT `order` {order!r}; allowed: " + ", ".join(map(repr, KKT_ORDERS)))
    if prescribed is None:
        prescribed = (None, None, {}, {})
    m, n = len(x) - 1, len(y) - 1
    shape = (m + 1, n + 1)
    lay = Layout(x, y, periodic)
    N = lay.N
    T = twist_map(lay)
    C, c, labels, used = slope_constraints(lay, prescribed)
    # scaled unknowns q = D q~: z, h S10, k S01 (all in units of z)
    hn = np.repeat(node_spacing(x), n + 1)
    kn = np.tile(node_spacing(y), m + 1)
    D = sp.diags(np.r_[np.ones(N), hn, kn], format="csr")
    G = (energy_rows(lay) @ T @ D).tocsr()
    blocks = [c1_rows(lay) @ T @ D]
    if any(lay.periodic):
        blocks.append(seam_rows(lay) @ D)
    A = sp.vstack(blocks + [C @ D], format="csr")
    # deflation: fit the least-squares quadratic q0 first (E(q0 + δ) = E(δ), q0 is C¹),
    # solve for the remainder; quadratics are then reproduced to rounding in every mode
    vector = data.ndim == 3
    comps = [data] if not vector else [data[..., r] for r in range(data.shape[2])]
    interpolate = smoothing is None or (not isinstance(smoothing, str) and smoothing == 0)
    w = None
    if not interpolate:
        w = np.ones(N) if weights is None else weights.ravel()
        if any(lay.periodic):  # a repeated node is its first copy: its data count once
            w = w * _first_copies(m, n, lay.periodic)
            w = w / w[w > 0].mean()
    # smoothing: the quadratic with the data term's own weights, so that the remainder is orthogonal to
    # the energy's null space in the data term's metric (the solve then leaves that null space alone: on a
    # closed grid the double-counted seam row made λ >= 1e9 lose the data's part there, measured 0.13 off)
    q0s = [quadratic_part(x, y, f, weights if interpolate else w.reshape(shape), lay.periodic) for f in comps]
    q0 = q0s[0] if not vector else np.stack(q0s, axis=-1)
    b = np.concatenate([np.zeros((A.shape[0] - C.shape[0],) + q0.shape[1:]), c - C @ q0])
    c1_count = A.shape[0] - C.shape[0]
    free_dim = _free_dimension(m, n, lay.periodic) + (0 if interpolate else N)
    if C.shape[0] > free_dim:
        raise ValueError(
            f"`slopes` prescribe {C.shape[0]} independent values but the C¹ space leaves "
            f"only {free_dim} free parameters here ({m}×{n} cells); prescribe fewer sides"
        )
    flat = data.reshape((N,) + data.shape[2:])
    d = np.where(np.isfinite(flat), flat, 0.0) - q0[:N]
    data_scale = max(float(np.abs(np.where(np.isfinite(flat), flat, 0.0)).max()), 1e-300)
    # every grid, closed ones included, is factorised in the caller's order first (nested dissection: 12 s
    # against COLAMD's 74 s of CPU on a closed 153² torus) and again with COLAMD and partial pivoting when
    # the solution misses its rows (the nested order's diagonal pivots were once measured 2e-4 off in S10
    # on a closed tube, where the seam rows make the constraints nearly dependent): see attempt()
    factor = dict(order=order, slopes_given=bool(labels))

    if smoothing is not None and not isinstance(smoothing, str) and np.isposinf(smoothing):
        # λ = ∞: the limit of the smoothing fits, the weighted least-squares quadratic of the data (the
        # energy's null space, E = 0 exactly on quadratics and only on them), with the weights the
        # finite-λ fits use (a closed direction's repeated row counted once)
        if labels or _seam_sides(seams):
            raise ValueError(
                "smoothing=inf is the least-squares quadratic, which cannot meet prescribed `slopes` "
                "in general: give a finite λ (any up to 1e30), or no slopes"
            )
        return _solution(q0, T, m, n, N, shape, x, y, float("inf"), None, used, free_dim)

    def attempt(A, b, fft=False):
        """``(q, λ, gcv, how)`` of the system ``A, b`` (C¹ rows first), checked.  A nested-dissection
        solve that misses its rows (diagonal pivots on ill-conditioned constraints: very
        uneven steps with prescribed slopes) is repeated with COLAMD and partial pivoting.
        ``fft``: interpolation on a closed grid, without other rows, is tried by
        :func:`.circulant.closed_solve` first (None, or missing its rows: factorise)."""
        An, bn = _normalise_rows(A, b)
        orders = [order] + (["colamd"] if order == "nested" else [])
        if fft and interpolate:
            orders = ["fft"] + orders
        for r, how in enumerate(orders):
            try:
                options = dict(factor, order=how)
                if interpolate:
                    if how == "fft":
                        s = circulant.closed_solve(G, An, bn, d, shape, lay.periodic)
                        if s is None:
                            continue
                    else:
                        s = _interpolating_solve(G, An, bn, d, N, shape, options)
                    qt = np.concatenate([d, s])
                    lam, gcv = (None if smoothing is None else 0.0), None
                else:
                    qt, lam, gcv = _smoothing_solve(G, An, bn, d, x, y, smoothing, options, w)
                q = D @ qt + q0
                _check_slopes_met(C, c, labels, q)
                _check_c1_met(An, bn, qt, c1_count, data_scale)
                return q, lam, gcv, "fft" if how == "fft" else "kkt"
            except _RETRY:
                if r == len(orders) - 1:
                    raise

    def with_seams(chosen):
        M, t = _seam_system(lay, chosen, T, D, q0)
        out = attempt(sp.vstack([A, M], format="csr"), np.concatenate([b, t]))
        _check_rows_met(M, t, out[0] - q0, D)
        return out

    sides = _seam_sides(seams)
    result = None
    if sides:
        try:
            result = with_seams(_seam_subset(seams, sides))
        except _RETRY:  # the midpoints over-determine the space: keep the sides that fit
            kept = []
            for side in sorted(sides, key=("right", "top", "left", "bottom").index):
                try:
                    result = with_seams(_seam_subset(seams, kept + [side]))
                    kept.append(side)
                except _RETRY:
                    pass
            if not kept:
                result = None
    q, lam, gcv, how = result if result is not None else attempt(A, b, fft=any(lay.periodic) and not labels)
    return _solution(q, T, m, n, N, shape, x, y, lam, gcv, used, free_dim)._replace(how=how)


def _solution(q, T, m, n, N, shape, x, y, lam, gcv, used, free_dim) -> DirectSolution:
    """The :class:`DirectSolution` of the node parameters ``q = (z, S10, S01)`` (twists by (7))."""
    p = T @ q
    tail = q.shape[1:]
    vector = bool(tail)
    z, sx, sy = (q[r * N : (r + 1) * N].reshape(shape + tail) for r in range(3))
    cell = p[3 * N :].reshape((m, n) + tail)
    if vector:
        sxy = np.stack([fill_twists(x, y, cell[..., r], sx[..., r], sy[..., r]) for r in range(tail[0])], axis=-1)
    else:
        sxy = fill_twists(x, y, cell, sx, sy)
    return DirectSolution(
        np.ascontiguousarray(z), np.ascontiguousarray(sx), np.ascontiguousarray(sy), sxy, lam, gcv, used, free_dim
    )


def _free_dimension(m: int, n: int, periodic: tuple[bool, bool]) -> int:
    """Free parameters the C¹ conditions leave beside the node values: 3m + 3n + 2 on an open
    grid, 3m when x is closed (3n when y is), 2 when both are (S10, S01 + constant)."""
    if periodic[0] and periodic[1]:
        return 2
    if periodic[0]:
        return 3 * m
    if periodic[1]:
        return 3 * n
    return 3 * m + 3 * n + 2


def _first_copies(m: int, n: int, periodic: tuple[bool, bool]) -> np.ndarray:
    """1 at every node, 0 at the repeated last row (column) of a closed direction (flat)."""
    keep = np.ones((m + 1, n + 1))
    if periodic[0]:
        keep[m, :] = 0.0
    if periodic[1]:
        keep[:, n] = 0.0
    return keep.ravel()


def _interpolating_solve(G, A, b, d, N, shape, factor) -> np.ndarray:
    """Scaled ``(S10, S01)`` minimising E with the node values ``d`` fixed."""
    free = slice(N, 3 * N)
    Gs, As = G[:, free], A[:, free]
    H = (Gs.T @ Gs).tocsr()
    scale = 1.0 / H.diagonal().mean()
    kkt = KKT(scale * H, As, shape, **factor)
    rhs = np.r_[-scale * (Gs.T @ (G[:, :N] @ d)), b - A[:, :N] @ d]
    return kkt.solve(rhs)[: 2 * N]


def _seam_sides(seams) -> list:
    """The sides named in ``seams`` (scalar or per-component lists)."""
    if not seams:
        return []
    first = seams[0] if isinstance(seams[0], list) else seams
    return [side for side, _ in first]


def _seam_subset(seams, sides):
    """``seams`` restricted to ``sides``."""
    if isinstance(seams[0], list):
        return [[(s, v) for s, v in comp if s in sides] for comp in seams]
    return [(s, v) for s, v in seams if s in sides]


def _seam_system(lay: Layout, seams, T, D, q0):
    """Rows ``M q~ = t`` (scaled unknowns) of the prescribed seam midpoints, or (None, None)."""
    from .energy import side_midpoint_rows

    if not seams:
        return None, None
    vector = isinstance(seams[0], list)
    first = seams[0] if vector else seams
    rows = sp.vstack([side_midpoint_rows(lay, side) for side, _ in first], format="csr")
    if vector:
        t = np.stack([np.concatenate([v for _, v in comp]) for comp in seams], axis=-1)
    else:
        t = np.concatenate([v for _, v in seams])
    full = (rows @ T).tocsr()
    return (full @ D).tocsr(), t - full @ q0


def _check_rows_met(M, t, dq, D) -> None:
    """ConstraintError if ``M q~ = t`` is missed (relative to the targets' size)."""
    err = np.abs(M @ sp.diags(1.0 / D.diagonal()) @ dq - t)
    if float(err.max()) > 1e3 * SLOPE_TOL * max(1.0, float(np.abs(t).max())):
        raise ConstraintError("the seam midpoints cannot be met exactly")


def smoothing_kkt(HD, HE, A, lam, shape=None, perm=None, **factor):
    """The factorised KKT system of ``HD + λ HE`` (scaled to unit mean diagonal) and its scale."""
    H = HD + lam * HE
    scale = 1.0 / H.diagonal().mean()
    return KKT((scale * H).tocsr(), A, shape, perm, **factor), scale


def _smoothing_solve(G, A, b, d, x, y, smoothing, factor, w):
    """Scaled ``(z, S10, S01)`` minimising ``(1/N) Σ w (z − d)² + λ A E``; λ given or by GCV."""
    m, n, N = len(x) - 1, len(y) - 1, d.shape[0]
    shape = (m + 1, n + 1)
    area = (x[-1] - x[0]) * (y[-1] - y[0])
    HE = (G.T @ G).tocsr() * area
    P = sp.eye(N, 3 * N, format="csr")
    HD = (P.T @ sp.diags(w) @ P).tocsr() / N
    gcv = None
    if smoothing == "auto":
        lam, gcv = choose_by_gcv(
            HD, HE, A, b, d, m, n, w, lambda lam, perm=None: smoothing_kkt(HD, HE, A, lam, shape, perm, **factor)
        )
    else:
        lam = smoothing
    kkt, scale = smoothing_kkt(HD, HE, A, lam, shape, **factor)
    return kkt.solve(np.r_[scale * (HD[:, :N] @ d), b])[: 3 * N], lam, gcv


#: Residual of the C¹ rows (rows scaled to unit size, so in units of z), relative to the data's size,
#: above which a solve counts as failed.  Solves that have a C¹ solution meet them to about 1e-12;
#: a system without one (or with a wild one: a closed grid near a resonance of the C¹ conditions,
#: the recursion's marginal stability) misses by far more.
C1_TOL = 1e-9


def _check_c1_met(A, b, qt, rows: int, data_scale: float) -> None:
    """ConstraintError if the solution misses the first ``rows`` rows (the C¹ and seam rows): the
    system has no C¹ solution of the data's size."""
    err = np.abs((A @ qt - b)[:rows])
    if rows and (not np.all(np.isfinite(qt)) or float(err.max()) > C1_TOL * data_scale):
        cause = f"the C¹ conditions are missed by {float(err.max()) / data_scale:.2g} of the data's size"
        raise ConstraintError(
            f"the global fit has no usable C¹ solution here: {cause}; these values and slopes "
            "over-determine the space, or a closed grid meets a resonance of the C¹ conditions "
            "(which also makes the recursion ring): fit with smoothing (e.g. smoothing=1e-6, exactly "
            "C¹), or prescribe fewer slopes",
            cause=cause,
        )


def _check_slopes_met(C, c, labels, q) -> None:
    """ConstraintError naming the prescribed value the solution misses most, if beyond :data:`SLOPE_TOL`."""
    if not labels:
        return
    err = np.abs(C @ q - c)
    err = err if err.ndim == 1 else err.max(axis=1)
    tol = SLOPE_TOL * max(1.0, float(np.abs(c).max()))
    worst = int(np.argmax(err))
    if err[worst] > tol or not np.all(np.isfinite(q)):
        raise ConstraintError(
            f"the prescribed `slopes` cannot all be honoured with the C¹ conditions: "
            f"{labels[worst]} is missed by {float(err[worst]):.3g} (the prescribed sides "
            "over-determine the C¹ space or contradict each other)"
        )
