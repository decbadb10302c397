"""The global method: all free parameters of the C¹ space at once, by one sparse solve.

The patches, the node parameters and the exact C¹ conditions are those of the
recursion (:mod:`._patches`, :mod:`._recursion`); what changes is how the
3m + 3n + 2 parameters that the C¹ conditions leave free are chosen.  Instead of
marching from boundary data, they minimise the energy E of :mod:`._energy`
(third derivatives plus Hessian jumps, zero exactly on global quadratics) subject
to the C¹ conditions, optional prescribed side derivatives (``slopes``) and either
interpolation or, with ``smoothing``, a least-squares data term.

The unknowns are ``q = (z, S10, S01)`` at the nodes; the cell twists are
eliminated with condition (7) (:func:`._energy.twist_map`), conditions (5) and (6)
stay as constraint rows ``A q = b``.  The KKT system

    [[H, Aᵀ], [A, −εI]] [q; μ] = [g; b]

(ε = 1e-13 after scaling, removed again by iterative refinement against ε = 0) is
put in nested-dissection order of the grid (:mod:`._ordering`) and factorised
once by SuperLU with diagonal pivots.  Its size is about 4 (interpolation) or 5
(smoothing) times the number of nodes; a fit takes about 1.6 s at 101² nodes
and 25 s at 301² (interpolation), 5.5–10 s and 167 s with smoothing.

Big grids (``solver='auto'`` from :data:`ITERATIVE_FROM` nodes on, interpolation,
near-square cells): the matrix-free null-space solve of :mod:`._nullspace`, where
every iterate is exactly C¹ and interpolating and only the 3m + 3n + 2 free side
values are iterated on; prescribed slopes become seeds of its march
(:mod:`._iterative`).  The direct path refuses grids above
:data:`DIRECT_MAX_NODES` nodes (:data:`DIRECT_SMOOTHING_MAX_NODES` with smoothing).
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import splu

from .energy import BETA, Layout, c1_rows, energy_rows, twist_map
from .cg import TOL, SolverInfo, _node_spacing
from .ordering import saddle_point_order
from .._validation import as_float_array

__all__ = ["SLOPE_KEYS", "SOLVERS", "ITERATIVE_FROM", "ASPECT_ITERATIVE", "DIRECT_MAX_NODES", "DIRECT_SMOOTHING_MAX_NODES",
           "ITERATIVE_MAX_NODES", "AUTO_MAX_NODES", "GlobalFit", "fit_global"]

#: Values of ``solver``: ``'auto'`` picks ``'direct'`` below :data:`ITERATIVE_FROM` nodes.
SOLVERS = ("auto", "direct", "iterative")
#: From this many nodes on, ``solver='auto'`` uses the matrix-free iterative solve.
ITERATIVE_FROM = 6_000
#: The direct (SuperLU) path refuses interpolation grids (``smoothing=None``, with
#: or without slopes) above this many nodes.  Nested-dissection order
#: (:mod:`._ordering`), ``benchmarks/bench_direct.py`` on 2 shared cores: 0.24 s at
#: 51² nodes, 1.6 s at 101², 8.5 s at 201², 25 s and 3.0 GB at 301², 47 s and 5.4 GB
#: at 401², growing like N^1.5 (COLAMD, the former order: 5.0 s at 101², 74 s and
#: 3.2 GB at 201²).
DIRECT_MAX_NODES = 161_000

#: The direct path refuses smoothing grids (``smoothing`` a number or ``'auto'``)
#: above this many nodes (about 301², the limit it had before, now reached sooner):
#: 0.8 s at 51², 5.5–10 s at 101², 45 s and 3.0 GB at 201², 92 s and 5.0 GB at 251²,
#: 167 s and 7.6 GB at 301² (COLAMD: 14 s at 101², 144 s and 4.6 GB at 201²).
DIRECT_SMOOTHING_MAX_NODES = 91_000

#: ``solver='auto'`` uses the direct solve (when the grid is within its limit) for cells
#: more elongated than this.  On 78² nodes the two solves differ (max relative difference
#: of S10, S01): square cells 9e-7, aspect 1.25 3e-5, 1.5 5e-4, 2 4e-3; steps varying at
#: random by 1.5 / 2 / 4: 1e-5, 1.4e-5, 1.1e-4.  The constrained problem is then
#: ill-conditioned: at aspect 2 the KKT solution meets the C¹ conditions to 3e-10
#: (relative) and that slack lowers its energy by 2e-4, while the march is C¹ to rounding
#: and its CG reaches a true relative residual of 1e-11 (602 iterations) at a fixed
#: energy; CG needs 331 iterations at tol 1e-7 and does not converge at aspect 4.  The
#: direct solve is the robust one there.
ASPECT_ITERATIVE = 1.5

#: Largest grid (nodes) for the iterative solve (a few minutes at most on 2 cores).
ITERATIVE_MAX_NODES = 2_100_000

#: Largest grid (nodes) for ``smoothing='auto'`` (about 109², the limit it had before),
#: one factorisation per λ tried (about 20): 30 s at 65² nodes, 145 s at 101²
#: (COLAMD and a one-decade scan: 75 s and 367 s).
AUTO_MAX_NODES = 12_000

#: Keys of ``slopes``: derivative (``sx`` = ∂S/∂x, ``sy`` = ∂S/∂y) and side.
SLOPE_KEYS = ("sx_left", "sx_right", "sx_bottom", "sx_top",
              "sy_left", "sy_right", "sy_bottom", "sy_top")

_EPS = 1e-13          # multiplier-block regularisation (relative, after scaling)
_REFINE = 4           # steps of iterative refinement against the unregularised KKT matrix
_SLOPE_TOL = 1e-9     # relative tolerance for "prescribed slopes are met"
_EXACT_TRACE = 300    # up to this many nodes GCV uses the exact trace (N solves per λ)
_PROBES = 24          # Hutchinson probes above that
_SCAN_STEP = 2.0      # GCV scan step in decades of λ (GCV is smooth in log λ; a 1-decade scan chose
                      # the same λ to 0.01 decade on five datasets, in 28 solves instead of 20)
_GOLDEN_STEPS = 8     # golden-section steps after the scan
_PERMC = "COLAMD"     # column order of the fallback factorisation (no grid shape given)
_ORDER = "nested"     # "nested": nested dissection of the grid (_ordering.py); "colamd": SuperLU's own
_PIVOT_THRESH = 0.0   # SuperLU takes the (nonzero) diagonal pivot of the nested-dissection order
_QUADRATIC_FLOOR = 1e-13  # data this close to its least-squares quadratic is that quadratic


@dataclass
class GlobalFit:
    """Result of :func:`fit_global` (the attributes TriSpline copies)."""
    z: np.ndarray
    sx: np.ndarray
    sy: np.ndarray
    sxy: np.ndarray
    smoothing: float | None
    gcv: float | None = None
    slopes: dict = field(default_factory=dict)
    solver_info: object = None


# --------------------------------------------------------------------------- options

def _check_smoothing(smoothing):
    if smoothing is None or (isinstance(smoothing, str) and smoothing == "auto"):
        return smoothing
    if isinstance(smoothing, str):
        raise ValueError(f"unknown `smoothing` {smoothing!r}; give None, a float >= 0 or 'auto'")
    if isinstance(smoothing, (bool, np.bool_)) or not isinstance(smoothing, (int, float, np.integer, np.floating)):
        raise TypeError(f"`smoothing` must be None, a float >= 0 or 'auto', got {type(smoothing).__name__}")
    value = float(smoothing)
    if not np.isfinite(value) or value < 0:
        raise ValueError(f"`smoothing` must be a finite float >= 0, got {smoothing!r}")
    return value


def _slope_values(key: str, value, t: np.ndarray) -> np.ndarray:
    """Node values of one ``slopes`` entry (array of node values, or callable of t)."""
    if callable(value):
        try:
            v = value(t.copy())
        except Exception as exc:
            raise ValueError(f"`slopes['{key}']` callable failed: {exc}") from exc
        v = as_float_array(v, f"slopes['{key}'](t)")
        try:
            nodes = np.array(np.broadcast_to(v, t.shape))
        except ValueError:
            raise ValueError(f"`slopes['{key}']` callable must return a scalar or shape ({t.size},) "
                             f"(values at the side's nodes), got shape {v.shape}") from None
    else:
        nodes = as_float_array(value, f"slopes['{key}']")
        if nodes.shape != t.shape:
            raise ValueError(f"`slopes['{key}']` must have shape ({t.size},) (values at the side's "
                             f"nodes), got {nodes.shape}")
    if not np.all(np.isfinite(nodes)):
        raise ValueError(f"`slopes['{key}']` must be finite; got {nodes[~np.isfinite(nodes)][0]}")
    return nodes


def _prescribed(x: np.ndarray, y: np.ndarray, slopes):
    """The validated ``slopes`` at the nodes.

    Returns ``(sxn, syn, used, labels)``: node arrays of the prescribed ∂S/∂x and
    ∂S/∂y (NaN where none), ``{key: node values}``, and for each prescribed node
    value ``(0 sx | 1 sy, i, j)`` the first ``"slopes['key'][r]"`` that gave it.
    Two sides prescribing the same derivative at a corner must agree.
    """
    m, n = len(x) - 1, len(y) - 1
    nodes = (np.full((m + 1, n + 1), np.nan), np.full((m + 1, n + 1), np.nan))
    used: dict[str, np.ndarray] = {}
    labels: dict[tuple[int, int, int], str] = {}
    if slopes is None:
        return nodes[0], nodes[1], used, labels
    if not isinstance(slopes, Mapping):
        raise TypeError(f"`slopes` must be None or a mapping, got {type(slopes).__name__}")
    unknown = sorted(str(k) for k in slopes if k not in SLOPE_KEYS)
    if unknown:
        raise ValueError(f"unknown `slopes` key(s) {', '.join(map(repr, unknown))}; allowed: "
                         + ", ".join(SLOPE_KEYS))
    for key in SLOPE_KEYS:
        if key not in slopes:
            continue
        deriv, side = key.split("_")
        along_y = side in ("left", "right")
        values = _slope_values(key, slopes[key], y if along_y else x)
        used[key] = values.copy()
        d = 0 if deriv == "sx" else 1
        fixed = {"left": 0, "right": m, "bottom": 0, "top": n}[side]
        for r, v in enumerate(values):
            i, j = (fixed, r) if along_y else (r, fixed)
            label = labels.get((d, i, j))
            if label is not None:                 # a corner shared by two sides
                v0 = float(nodes[d][i, j])
                if abs(v - v0) > _SLOPE_TOL * max(1.0, abs(v), abs(v0)):
                    raise ValueError(f"inconsistent `slopes` at a corner: {label} = {v0!r} but "
                                     f"slopes['{key}'][{r}] = {float(v)!r} prescribe the same "
                                     "derivative at the same node")
                continue
            nodes[d][i, j] = v
            labels[(d, i, j)] = f"slopes['{key}'][{r}]"
    return nodes[0], nodes[1], used, labels


def _slope_constraints(layout: Layout, prescribed):
    """Rows ``C q = c`` of the prescribed slopes (q = (z, S10, S01)), a label per row,
    and the validated ``slopes``, from the result of :func:`_prescribed`."""
    sxn, syn, used, labels = prescribed
    N, n = layout.N, layout.n
    keyed = sorted(((d + 1) * N + i * (n + 1) + j, (d, i, j)) for d, i, j in labels)
    cols = np.array([col for col, _ in keyed], dtype=np.int64)
    C = sp.csr_matrix((np.ones(cols.size), (np.arange(cols.size), cols)), shape=(cols.size, 3 * N))
    c = np.array([(sxn, syn)[d][i, j] for _, (d, i, j) in keyed], dtype=float)
    return C, c, [labels[key] for _, key in keyed], used


# --------------------------------------------------------------------------- linear algebra

class _KKT:
    """Factorised ``[[H, Aᵀ], [A, −εI]]`` with refinement against ε = 0.

    ``shape`` ``(m+1, n+1)`` is the node grid: unknown ``v`` belongs to node
    ``v mod N`` (node ``(i, j)`` at ``i (n+1) + j``).  With it the system is put in
    nested-dissection order of the grid (:func:`_saddle_order`) and factorised by
    SuperLU in that order with diagonal pivots (``perm``: the order, if already known for this
    sparsity pattern); without ``shape`` (or with ``_ORDER = 'colamd'``, kept for
    ``benchmarks/bench_direct.py``) SuperLU orders the columns itself by COLAMD
    with partial pivoting, the former method.
    """

    def __init__(self, H: sp.spmatrix, A: sp.spmatrix, shape: tuple[int, int] | None = None,
                 perm: np.ndarray | None = None):
        self.nv, self.nc = H.shape[0], A.shape[0]
        K = sp.bmat([[H, A.T], [A, None]], format="csc")
        reg = sp.diags(np.r_[np.zeros(self.nv), np.full(self.nc, -_EPS)], format="csc")
        self.K = K
        self.perm = None
        try:
            if shape is None or _ORDER == "colamd":
                self.lu = splu((K + reg).tocsc(), permc_spec=_PERMC)
            else:
                self.perm = _saddle_order(H, A, shape) if perm is None else perm
                Kp = (K + reg).tocsr()[self.perm][:, self.perm].tocsc()
                self.lu = splu(Kp, permc_spec="NATURAL", diag_pivot_thresh=_PIVOT_THRESH,
                               options=dict(SymmetricMode=True))
        except RuntimeError as exc:
            raise ValueError(f"the global system is singular ({exc}); the prescribed `slopes` "
                             "cannot be honoured together with the C¹ conditions") from None

    def solve_once(self, rhs: np.ndarray) -> np.ndarray:
        """``(K − εI_c)⁻¹ rhs`` from the factors, no refinement (``rhs`` 1-D or 2-D)."""
        if self.perm is None:
            return self.lu.solve(rhs)
        out = np.empty_like(rhs)
        out[self.perm] = self.lu.solve(np.ascontiguousarray(rhs[self.perm]))
        return out

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        sol = self.solve_once(rhs)
        for _ in range(_REFINE):
            sol = sol + self.solve_once(rhs - self.K @ sol)
        return sol


def _saddle_order(H: sp.spmatrix, A: sp.spmatrix, shape: tuple[int, int]) -> np.ndarray:
    """Nested-dissection order of the KKT system from the unknowns' nodes (see :class:`_KKT`).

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
    return saddle_point_order(pattern.indptr, pattern.indices, Ab.indptr, Ab.indices, points,
                              constraints_last=not interpolation)


def _normalise_rows(A: sp.csr_matrix, b: np.ndarray):
    scale = abs(A).max(axis=1).toarray().ravel()
    scale[scale == 0] = 1.0
    D = sp.diags(1 / scale)
    return (D @ A).tocsr(), b / scale


# --------------------------------------------------------------------------- the fit

def _check_solver(solver, smoothing, nodes: int, cells: str) -> str:
    """The solver to use, or ValueError for options or sizes it cannot honour."""
    if not isinstance(solver, str) or solver not in SOLVERS:
        raise ValueError(f"unknown `solver` {solver!r}; allowed: " + ", ".join(map(repr, SOLVERS)))
    plain = smoothing is None or (not isinstance(smoothing, str) and smoothing == 0)
    if solver == "auto":
        solver = "iterative" if nodes >= ITERATIVE_FROM and plain else "direct"
    if solver == "iterative" and not plain:
        raise ValueError("solver='iterative' interpolates (with or without slopes): give "
                         "smoothing=None, or use solver='direct' (grids up to "
                         f"{DIRECT_SMOOTHING_MAX_NODES} nodes), or smooth a coarser grid; got smoothing="
                         f"{smoothing!r} on {cells} cells")
    limit = DIRECT_MAX_NODES if plain else DIRECT_SMOOTHING_MAX_NODES
    if solver == "direct" and nodes > limit:
        what = ("interpolate with smoothing=None, which uses the iterative solver, or "
                if plain else "")
        cost = ("about 401² nodes, 47 s and 5.4 GB of SuperLU fill" if plain else
                "about 301² nodes with smoothing, 167 s and 7.6 GB of SuperLU fill")
        raise ValueError(f"the direct global solve is limited to {limit} nodes ({cost}, growing "
                         f"like N^1.5); this grid has {nodes} nodes ({cells} cells): {what}use a "
                         "coarser grid or method='recursion'")
    if solver == "iterative" and nodes > ITERATIVE_MAX_NODES:
        raise ValueError(f"the iterative global solve is limited to {ITERATIVE_MAX_NODES} nodes (about "
                         f"1449²; 1001² nodes take 40–51 s, growing like N); this grid has {nodes} "
                         f"nodes ({cells} cells): use a coarser grid or method='recursion'")
    if isinstance(smoothing, str) and smoothing == "auto" and nodes > AUTO_MAX_NODES:
        raise ValueError(f"smoothing='auto' is limited to {AUTO_MAX_NODES} nodes (it factorises the "
                         f"system for about 20 values of λ: 30 s at 65² nodes, 145 s at 101²); this "
                         f"grid has {nodes} nodes ({cells} cells): choose λ with 'auto' on a subsample "
                         "(e.g. z[::2, ::2]; GCV's λ shrinks about 2.3× per halving of the spacing, so "
                         "divide its s.smoothing by that) and pass it as a number")
    return solver


def fit_global(x: np.ndarray, y: np.ndarray, data: np.ndarray, *, smoothing=None,
               slopes: Mapping | None = None, boundary="auto", solver: str = "auto",
               tol: float | None = None) -> GlobalFit:
    """Node parameters of the global method (see :class:`~trispline_core.TriSpline`).

    ``x, y, data`` must already be validated (float64, strictly increasing axes,
    ``data`` of shape ``(m+1, n+1)``).

    ``solver``: ``'direct'`` factorises the KKT system (every option; refused above
    :data:`DIRECT_MAX_NODES` nodes), ``'iterative'`` minimises over the free side
    values of the marching null-space parametrisation by preconditioned CG
    (:mod:`._nullspace`, :mod:`._iterative`; interpolation, with most sets of
    slopes; every iterate exactly C¹ and interpolating), ``'auto'`` the iterative
    solve from :data:`ITERATIVE_FROM` nodes on when it applies and the cells are
    near square (:data:`ASPECT_ITERATIVE`), with the direct solve as fallback
    where the grid allows it.  ``tol`` is the CG stopping tolerance (relative
    residual of the reduced normal equations, default :data:`._nullspace.TOL`;
    validated always, used by the iterative solve only).
    """
    if not (isinstance(boundary, str) and boundary == "auto"):
        raise ValueError("method='global' chooses all slopes itself: `boundary` must be 'auto', got "
                         f"{boundary!r}; prescribe side derivatives with `slopes=` instead")
    smoothing = _check_smoothing(smoothing)
    m, n = len(x) - 1, len(y) - 1
    if m < 2 or n < 2:
        raise ValueError(f"method='global' needs at least 2 cells along each axis (else a quadratic "
                         f"vanishing at every node makes the fit non-unique); got {m}×{n} cells")
    start = time.perf_counter()
    tol = _check_tol(tol)
    nodes = len(x) * len(y)
    requested = solver
    solver = _check_solver(solver, smoothing, nodes, f"{m}×{n}")
    direct_ok = nodes <= DIRECT_MAX_NODES
    if solver == "iterative" and requested == "auto" and direct_ok and _max_aspect(x, y) > ASPECT_ITERATIVE:
        solver = "direct"              # elongated cells: see ASPECT_ITERATIVE
    prescribed = _prescribed(x, y, slopes)
    if solver == "iterative":
        from .seeds import plan
        sxn, syn, used, _ = prescribed
        try:
            seeds = plan(sxn, syn)
        except ValueError as exc:
            if requested == "auto" and direct_ok:
                seeds = None           # only the KKT system takes these slopes
            elif requested == "auto":
                raise ValueError(f"{exc}; the direct solve that takes them is limited to "
                                 f"{DIRECT_MAX_NODES} nodes and this grid has {nodes}: prescribe both "
                                 "derivatives on the left and bottom sides only (mirror the coordinates "
                                 "so that the shared sides are those), or use a coarser grid") from None
            else:
                raise ValueError(f"{exc}: use solver='direct' (up to {DIRECT_MAX_NODES} nodes)") from None
        if seeds is not None:
            try:
                return _fit_iterative(x, y, data, smoothing, tol, sxn, syn, used, seeds)
            except ValueError:
                if requested != "auto" or not direct_ok:
                    raise
        solver = "direct"              # 'auto': the direct solve where CG did not converge
    lay = Layout(x, y)
    N = lay.N
    T = twist_map(lay)
    C, c, labels, used = _slope_constraints(lay, prescribed)
    # scaled unknowns q = D q~: z, h S10, k S01 (all in units of z)
    hn = np.repeat(_node_spacing(x), n + 1)
    kn = np.tile(_node_spacing(y), m + 1)
    D = sp.diags(np.r_[np.ones(N), hn, kn], format="csr")
    G = (energy_rows(lay) @ T @ D).tocsr()
    A = sp.vstack([c1_rows(lay) @ T @ D, C @ D], format="csr")
    # deflation: fit the least-squares quadratic q0 first (E(q0 + δ) = E(δ), q0 is C¹),
    # solve for the remainder; quadratics are then reproduced to rounding in every mode
    q0 = _quadratic_part(x, y, data)
    b = np.r_[np.zeros(A.shape[0] - C.shape[0]), c - C @ q0]
    A, b = _normalise_rows(A, b)
    free_dim = 3 * m + 3 * n + 2 + (0 if smoothing is None or smoothing == 0 else N)
    if C.shape[0] > free_dim:
        raise ValueError(f"`slopes` prescribe {C.shape[0]} independent values but the C¹ space leaves "
                         f"only {free_dim} free parameters here ({m}×{n} cells); prescribe fewer sides")
    d = data.ravel() - q0[:N]
    gcv = None
    if smoothing is None or smoothing == 0:
        free = slice(N, 3 * N)
        Gs, As = G[:, free], A[:, free]
        H = (Gs.T @ Gs).tocsr()
        scale = 1.0 / H.diagonal().mean()
        kkt = _KKT(scale * H, As, (m + 1, n + 1))
        rhs = np.r_[-scale * (Gs.T @ (G[:, :N] @ d)), b - A[:, :N] @ d]
        sol = kkt.solve(rhs)
        qt = np.r_[d, sol[:2 * N]]
        lam = None if smoothing is None else 0.0
    else:
        area = (x[-1] - x[0]) * (y[-1] - y[0])
        HE = (G.T @ G).tocsr() * area
        P = sp.eye(N, 3 * N, format="csr")
        HD = (P.T @ P).tocsr() / N
        if smoothing == "auto":
            lam, gcv = _choose_by_gcv(HD, HE, A, b, d, m, n)
        else:
            lam = smoothing
        kkt, scale = _smoothing_kkt(HD, HE, A, lam, (m + 1, n + 1))
        sol = kkt.solve(np.r_[scale * (HD[:, :N] @ d), b])
        qt = sol[:3 * N]
    # check the side conditions (and report which one fails)
    q = D @ qt + q0
    if labels:
        err = C @ q - c
        tol = _SLOPE_TOL * max(1.0, float(np.abs(c).max()))
        worst = int(np.argmax(np.abs(err)))
        if abs(err[worst]) > tol or not np.all(np.isfinite(q)):
            raise ValueError(f"the prescribed `slopes` cannot all be honoured with the C¹ conditions: "
                             f"{labels[worst]} is missed by {float(err[worst]):.3g} (the prescribed sides "
                             "over-determine the C¹ space or contradict each other)")
    z, sx, sy = (q[r * N:(r + 1) * N].reshape(m + 1, n + 1) for r in range(3))
    sxy = _fill_twists(lay, (T @ q)[3 * N:].reshape(m, n), sx, sy)
    return GlobalFit(z=np.ascontiguousarray(z), sx=np.ascontiguousarray(sx),
                     sy=np.ascontiguousarray(sy), sxy=sxy, smoothing=lam, gcv=gcv, slopes=used,
                     solver_info=SolverInfo("direct", 0, 0.0, 0.0, free_dim,
                                                 time.perf_counter() - start))


def _check_tol(tol) -> float:
    if tol is not None and (isinstance(tol, (bool, np.bool_))
                            or not isinstance(tol, (int, float, np.integer, np.floating))):
        raise TypeError(f"`tol` must be a float in (0, 1), got {type(tol).__name__}")
    tol = TOL if tol is None else float(tol)
    if not (np.isfinite(tol) and 0 < tol < 1):
        raise ValueError(f"`tol` must be a float in (0, 1), got {tol!r}")
    return tol


def _max_aspect(x: np.ndarray, y: np.ndarray) -> float:
    """Largest cell aspect ratio ``max(h/k, k/h)`` over the grid."""
    h, k = np.diff(x), np.diff(y)
    return float(max(h.max() / k.min(), k.max() / h.min()))


def _fit_iterative(x, y, data, smoothing, tol, sxn, syn, used, seeds) -> GlobalFit:
    """Interpolation by the matrix-free null-space solve (:mod:`._nullspace`, :mod:`._iterative`).

    ``sxn, syn``: prescribed derivatives at the nodes (NaN where none), ``used`` the
    validated ``slopes``, ``seeds`` the march's plan for them.
    """
    from .seeds import fit_iterative
    m, n = len(x) - 1, len(y) - 1
    N = (m + 1) * (n + 1)
    q0 = _quadratic_part(x, y, data)
    z0, sx0, sy0 = (q0[r * N:(r + 1) * N].reshape(m + 1, n + 1) for r in range(3))
    scale = max(float(np.ptp(data)), float(np.abs(data).max()))
    if np.abs(data - z0).max() <= _QUADRATIC_FLOOR * scale and not used:
        z0 = data               # a quadratic to rounding: E = 0 at q = 0, nothing to iterate on
    sx, sy, info = fit_iterative(x, y, data, sxn, syn, (z0, sx0, sy0), BETA, tol, seeds)
    # cell twists of the sum from (7) (the quadratic's own twist is added exactly)
    z = np.ascontiguousarray(data)
    cell = _twists_from_7(x, y, z, sx, sy)
    sxy = _fill_twists(_Spacing(m, n, np.diff(x), np.diff(y)), cell, sx, sy)
    lam = None if smoothing is None else 0.0
    return GlobalFit(z=z.copy(), sx=np.ascontiguousarray(sx), sy=np.ascontiguousarray(sy), sxy=sxy,
                     smoothing=lam, gcv=None, slopes=used, solver_info=info)


@dataclass
class _Spacing:
    """The part of :class:`._energy.Layout` that :func:`_fill_twists` reads (no index arrays)."""
    m: int
    n: int
    h: np.ndarray
    k: np.ndarray


def _twists_from_7(x, y, z, sx, sy) -> np.ndarray:
    """Cell twists by condition (7) (see :func:`._energy.twist_map`)."""
    h = np.diff(x)[:, None]
    k = np.diff(y)[None, :]
    return (3 * (z[1:, 1:] - z[:-1, 1:] + z[:-1, :-1] - z[1:, :-1]) / (h * k)
            + (sx[1:, :-1] - sx[1:, 1:]) / k + (sy[:-1, 1:] - sy[1:, 1:]) / h)


def _quadratic_part(x: np.ndarray, y: np.ndarray, data: np.ndarray) -> np.ndarray:
    """``q = (z, S10, S01)`` of the least-squares quadratic through the nodes' data."""
    cx, lx = 0.5 * (x[0] + x[-1]), 0.5 * (x[-1] - x[0])
    cy, ly = 0.5 * (y[0] + y[-1]), 0.5 * (y[-1] - y[0])
    u = (x - cx) / lx
    v = (y - cy) / ly
    U, V = np.meshgrid(u, v, indexing="ij")
    U, V = U.ravel(), V.ravel()
    B = np.stack([np.ones_like(U), U, V, U * U, U * V, V * V], axis=1)
    a = np.linalg.lstsq(B, data.ravel(), rcond=None)[0]
    z0 = B @ a
    sx0 = (a[1] + 2 * a[3] * U + a[4] * V) / lx
    sy0 = (a[2] + a[4] * U + 2 * a[5] * V) / ly
    return np.r_[z0, sx0, sy0]


def _smoothing_kkt(HD, HE, A, lam, shape=None, perm=None):
    H = HD + lam * HE
    scale = 1.0 / H.diagonal().mean()
    return _KKT((scale * H).tocsr(), A, shape, perm), scale


def _fill_twists(lay: Layout, cell: np.ndarray, sx: np.ndarray, sy: np.ndarray) -> np.ndarray:
    """Twists at all nodes: cells' own, then (5) extended to the last column and (6) to the last row.

    ``S11(m, j) = 2 (S01(m,j) − S01(m−1,j)) / h_m − S11(m−1, j)`` and
    ``S11(i, n) = 2 (S10(i,n) − S10(i,n−1)) / k_n − S11(i, n−1)``; the corner takes the
    mean of the two ways.  Both are exact for cubics.
    """
    m, n = lay.m, lay.n
    sxy = np.empty((m + 1, n + 1))
    sxy[:m, :n] = cell
    sxy[m, :n] = 2 * (sy[m, :n] - sy[m - 1, :n]) / lay.h[-1] - cell[m - 1, :]
    sxy[:m, n] = 2 * (sx[:m, n] - sx[:m, n - 1]) / lay.k[-1] - cell[:, n - 1]
    via5 = 2 * (sy[m, n] - sy[m - 1, n]) / lay.h[-1] - sxy[m - 1, n]
    via6 = 2 * (sx[m, n] - sx[m, n - 1]) / lay.k[-1] - sxy[m, n - 1]
    sxy[m, n] = 0.5 * (via5 + via6)
    return sxy


# --------------------------------------------------------------------------- GCV

def _choose_by_gcv(HD, HE, A, b, d, m, n):
    """λ minimising GCV(λ) = N ‖d − ẑ‖² / (N − tr M_λ)² (ẑ = M_λ d + const).

    A coarse scan over ``log10 λ`` in ``[log10 λ0 − 4, 2]`` (λ0 = 1/((m n)² N), where
    smoothing starts to act at the grid scale) in steps of :data:`_SCAN_STEP`
    decades, then :data:`_GOLDEN_STEPS` golden-section steps in the bracket of the
    best scan point and its two neighbours.
    """
    N = d.size
    rng = np.random.default_rng(0)
    probes = None if N <= _EXACT_TRACE else rng.choice([-1.0, 1.0], size=(N, _PROBES))
    nv = 3 * N
    order = []                      # the pattern of HD + λ HE does not depend on λ > 0: order once

    def score(loglam):
        lam = 10.0 ** loglam
        kkt, scale = _smoothing_kkt(HD, HE, A, lam, (m + 1, n + 1), order[0] if order else None)
        if not order and kkt.perm is not None:
            order.append(kkt.perm)
        zfit = kkt.solve(np.r_[scale * (HD[:, :N] @ d), b])[:N]
        if probes is None:
            tr = 0.0
            for start in range(0, N, 256):
                cols = np.arange(start, min(N, start + 256))
                rhs = np.zeros((nv + A.shape[0], cols.size))
                rhs[cols, np.arange(cols.size)] = scale / N
                tr += np.trace(kkt.solve_once(rhs)[cols])
        else:
            rhs = np.zeros((nv + A.shape[0], probes.shape[1]))
            rhs[:N] = scale / N * probes
            tr = float(np.mean(np.sum(probes * kkt.solve_once(rhs)[:N], axis=0)))
        return N * float(np.sum((d - zfit) ** 2)) / max(N - tr, 1e-9 * N) ** 2

    lo = np.log10(1.0 / ((m * n) ** 2 * N)) - 4
    grid = np.arange(lo, 2.0 + 1e-9, _SCAN_STEP)
    scores = np.array([score(g) for g in grid])
    best = int(np.argmin(scores))
    a, c = grid[max(best - 1, 0)], grid[min(best + 1, len(grid) - 1)]
    golden = (np.sqrt(5) - 1) / 2
    p1, p2 = c - golden * (c - a), a + golden * (c - a)
    f1, f2 = score(p1), score(p2)
    for _ in range(_GOLDEN_STEPS):
        if f1 < f2:
            c, p2, f2 = p2, p1, f1
            p1 = c - golden * (c - a)
            f1 = score(p1)
        else:
            a, p1, f1 = p1, p2, f2
            p2 = a + golden * (c - a)
            f2 = score(p2)
    cands = [(scores[best], grid[best]), (f1, p1), (f2, p2)]
    g, loglam = min(cands)
    return float(10.0 ** loglam), float(g)
