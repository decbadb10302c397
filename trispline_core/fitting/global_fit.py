"""The global method: which solver, with which options, and the fit report.

The patches, the node parameters and the exact C¹ conditions are those of the
recursion (:mod:`trispline_core.scheme`); what changes is how the
3m + 3n + 2 parameters that the C¹ conditions leave free are chosen.  Instead of
marching from boundary data, they minimise the energy E of :mod:`.energy`
(third derivatives plus Hessian jumps, zero exactly on global quadratics) subject
to the C¹ conditions, optional prescribed side derivatives (``slopes``) and either
interpolation or, with ``smoothing``, a least-squares data term.

Two solvers do that: the direct KKT factorisation of :mod:`.direct` (every
option, refused above :data:`DIRECT_MAX_NODES` nodes, or
:data:`DIRECT_SMOOTHING_MAX_NODES` with smoothing) and, for interpolation, the
matrix-free conjugate gradients of :mod:`.cg` over the free seeds of the march
(:mod:`.march`, :mod:`.seeds`), where every iterate is exactly C¹ and
interpolating.  :func:`fit_global` validates the options, picks the solver
(``solver='auto'``: the iterative one from :data:`ITERATIVE_FROM` nodes on, for
near-square cells) and falls back to the direct solve when the iterative one
cannot take the slopes or raises :class:`~trispline_core.ConvergenceError`.
The limits are stated here; ``benchmarks/bench_direct.py`` and
``benchmarks/bench_noisy.py --iterative`` measure what they cost.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from .._validation import as_float_array
from ..errors import ConvergenceError
from .cg import TOL, SolverInfo, fit_iterative
from .direct import SLOPE_TOL, fit_direct
from .energy import QUADRATIC_FLOOR, fill_twists, quadratic_part, twists_from_7
from .seeds import plan
from .smoothing import MIN_SMOOTHING, fit_smoothing, is_uniform
from .smoothing import TOL as LOCAL_TOL

__all__ = ["SLOPE_KEYS", "SOLVERS", "ITERATIVE_FROM", "ASPECT_ITERATIVE", "DIRECT_MAX_NODES",
           "DIRECT_SMOOTHING_MAX_NODES", "ITERATIVE_MAX_NODES", "AUTO_MAX_NODES", "GlobalFit", "fit_global",
           "check_smoothing", "check_tol", "check_weights", "check_periodic", "close_data", "component_slopes",
           "prescribed", "LOCAL_MAX_NODES", "CLOSE_TOL", "seam_targets", "slope_functions", "CROSS_KEYS"]

#: Values of ``solver``.  ``'auto'``: smoothing on a uniform grid uses ``'local'`` (the
#: locally supported basis of :mod:`.smoothing`, any size); interpolation uses
#: ``'iterative'`` from :data:`ITERATIVE_FROM` nodes on, else ``'direct'``.
SOLVERS = ("auto", "direct", "iterative", "local")
#: From this many nodes on, ``solver='auto'`` uses the matrix-free iterative solve.
ITERATIVE_FROM = 6_000
#: The direct (SuperLU) path refuses interpolation grids (``smoothing=None``, with
#: or without slopes) above this many nodes (about 401²).  Its time and memory grow
#: like N^1.5 in the nested-dissection order of :mod:`.ordering`;
#: ``benchmarks/bench_direct.py`` measures them (and SuperLU's COLAMD order beside it).
DIRECT_MAX_NODES = 161_000

#: The direct path refuses smoothing grids (``smoothing`` a number or ``'auto'``)
#: above this many nodes (about 301²; the system is larger than when interpolating
#: and its constraints must be ordered last, so its fill grows faster).
#: ``benchmarks/bench_direct.py`` measures time and memory.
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

#: Largest grid (nodes) for the iterative solve (about 1449²; its cost grows like N,
#: ``benchmarks/bench_noisy.py --iterative --huge`` measures it).
ITERATIVE_MAX_NODES = 2_100_000

#: Largest grid (nodes) for ``smoothing='auto'`` on the direct path (non-uniform grids,
#: or ``solver='direct'``; about 109²): one factorisation per λ tried, about 20
#: (``benchmarks/bench_direct.py`` measures it).  Uniform grids use the local solver,
#: which has no such limit (``benchmarks/bench_measured.py``).
AUTO_MAX_NODES = 12_000

#: Largest grid (nodes) for the local smoothing solver (memory about 1 KB per node).
LOCAL_MAX_NODES = 16_000_000

#: Keys of ``slopes``: derivative (``sx`` = ∂S/∂x, ``sy`` = ∂S/∂y) and side.
SLOPE_KEYS = ("sx_left", "sx_right", "sx_bottom", "sx_top",
              "sy_left", "sy_right", "sy_bottom", "sy_top")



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
    solver_info: SolverInfo | None = None


# --------------------------------------------------------------------------- options

def check_smoothing(smoothing):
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


def prescribed(x: np.ndarray, y: np.ndarray, slopes):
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
                if abs(v - v0) > SLOPE_TOL * max(1.0, abs(v), abs(v0)):
                    raise ValueError(f"inconsistent `slopes` at a corner: {label} = {v0!r} but "
                                     f"slopes['{key}'][{r}] = {float(v)!r} prescribe the same "
                                     "derivative at the same node")
                continue
            nodes[d][i, j] = v
            labels[(d, i, j)] = f"slopes['{key}'][{r}]"
    return nodes[0], nodes[1], used, labels


def check_tol(tol) -> float:
    if tol is not None and (isinstance(tol, (bool, np.bool_))
                            or not isinstance(tol, (int, float, np.integer, np.floating))):
        raise TypeError(f"`tol` must be a float in (0, 1), got {type(tol).__name__}")
    tol = TOL if tol is None else float(tol)
    if not (np.isfinite(tol) and 0 < tol < 1):
        raise ValueError(f"`tol` must be a float in (0, 1), got {tol!r}")
    return tol


def _check_boundary(boundary) -> None:
    if not (isinstance(boundary, str) and boundary == "auto"):
        raise ValueError("method='global' chooses all slopes itself: `boundary` must be 'auto', got "
                         f"{boundary!r}; prescribe side derivatives with `slopes=` instead")


def _check_size(x: np.ndarray, y: np.ndarray) -> None:
    m, n = len(x) - 1, len(y) - 1
    if m < 2 or n < 2:
        raise ValueError(f"method='global' needs at least 2 cells along each axis (else a quadratic "
                         f"vanishing at every node makes the fit non-unique); got {m}×{n} cells")


# --------------------------------------------------------------------------- which solver

def _interpolates(smoothing) -> bool:
    return smoothing is None or (not isinstance(smoothing, str) and smoothing == 0)


def _check_solver(solver, smoothing, nodes: int, cells: str) -> str:
    """The solver to use (before the aspect rule), or ValueError for options or sizes it cannot honour."""
    if not isinstance(solver, str) or solver not in SOLVERS:
        raise ValueError(f"unknown `solver` {solver!r}; allowed: " + ", ".join(map(repr, SOLVERS)))
    plain = _interpolates(smoothing)
    if solver == "auto":
        solver = "iterative" if nodes >= ITERATIVE_FROM and plain else "direct"
    if solver == "local" and plain:
        raise ValueError("solver='local' smooths: give smoothing > 0 or 'auto' (interpolation uses "
                         f"solver='direct' or 'iterative'); got smoothing={smoothing!r}")
    if solver == "local" and nodes > LOCAL_MAX_NODES:
        raise ValueError(f"the local smoothing solve is limited to {LOCAL_MAX_NODES} nodes (about 1 KB "
                         f"each); this grid has {nodes} nodes ({cells} cells): subsample it, e.g. z[::2, ::2]")
    if solver == "iterative" and not plain:
        raise ValueError("solver='iterative' interpolates (with or without slopes): give "
                         "smoothing=None, or leave solver='auto' (uniform grids smooth with the local "
                         f"solver at any size); got smoothing={smoothing!r} on {cells} cells")
    _check_limits(solver, smoothing, nodes, cells)
    return solver


def _check_limits(solver: str, smoothing, nodes: int, cells: str) -> None:
    """ValueError when the grid is beyond the chosen solver's limit (or the limit of ``'auto'`` λ)."""
    plain = _interpolates(smoothing)
    limit = DIRECT_MAX_NODES if plain else DIRECT_SMOOTHING_MAX_NODES
    if solver == "direct" and nodes > limit:
        what = ("interpolate with smoothing=None, which uses the iterative solver, or "
                if plain else "")
        size = "about 401² nodes" if plain else "about 301² nodes with smoothing"
        raise ValueError(f"the direct global solve is limited to {limit} nodes ({size}; its time and "
                         f"memory grow like N^1.5, see benchmarks/bench_direct.py); this grid has {nodes} "
                         f"nodes ({cells} cells): {what}use a coarser grid, or evenly spaced nodes "
                         "(smoothing on a uniform grid has no size limit)")
    if solver == "iterative" and nodes > ITERATIVE_MAX_NODES:
        raise ValueError(f"the iterative global solve is limited to {ITERATIVE_MAX_NODES} nodes (about "
                         "1449²; its time grows like N, see benchmarks/bench_noisy.py --iterative); this "
                         f"grid has {nodes} nodes ({cells} cells): use a coarser grid, or smooth "
                         "(smoothing='auto' on a uniform grid has no size limit)")
    if solver == "direct" and isinstance(smoothing, str) and smoothing == "auto" and nodes > AUTO_MAX_NODES:
        raise ValueError(f"smoothing='auto' is limited to {AUTO_MAX_NODES} nodes (it factorises the "
                         "system for about 20 values of λ; see benchmarks/bench_direct.py); this "
                         f"grid has {nodes} nodes ({cells} cells) with uneven spacing: resample it "
                         "to evenly spaced nodes (the local solver then takes any size), or use a "
                         "coarser grid")


def _max_aspect(x: np.ndarray, y: np.ndarray) -> float:
    """Largest cell aspect ratio ``max(h/k, k/h)`` over the grid."""
    h, k = np.diff(x), np.diff(y)
    return float(max(h.max() / k.min(), k.max() / h.min()))


def _choose_solver(x: np.ndarray, y: np.ndarray, solver, smoothing) -> str:
    """``'direct'`` or ``'iterative'`` for the user's ``solver`` (elongated cells: see
    :data:`ASPECT_ITERATIVE`)."""
    m, n = len(x) - 1, len(y) - 1
    nodes = len(x) * len(y)
    chosen = _check_solver(solver, smoothing, nodes, f"{m}×{n}")
    if (chosen == "iterative" and solver == "auto" and nodes <= DIRECT_MAX_NODES
            and _max_aspect(x, y) > ASPECT_ITERATIVE):
        chosen = "direct"
    return chosen


# --------------------------------------------------------------------------- the fit

def fit_global(x: np.ndarray, y: np.ndarray, data: np.ndarray, *, smoothing=None,
               slopes: Mapping | None = None, boundary="auto", solver: str = "auto",
               tol: float | None = None, weights=None, periodic=(False, False)) -> GlobalFit:
    """Node parameters of the global method (see :class:`~trispline_core.TriSpline`).

    ``x, y, data`` must already be validated (float64, strictly increasing axes,
    ``data`` of shape ``(m+1, n+1)``).

    ``solver``: ``'direct'`` factorises the KKT system (:mod:`.direct`; every
    option; refused above :data:`DIRECT_MAX_NODES` nodes), ``'iterative'``
    minimises over the free side values of the marching null-space
    parametrisation by preconditioned CG (:mod:`.cg`, :mod:`.seeds`;
    interpolation, with most sets of slopes; every iterate exactly C¹ and
    interpolating), ``'auto'`` the iterative solve from :data:`ITERATIVE_FROM`
    nodes on when it applies and the cells are near square
    (:data:`ASPECT_ITERATIVE`), with the direct solve as fallback where the grid
    allows it (when the march cannot take the slopes, or on
    :class:`~trispline_core.ConvergenceError`).  ``tol`` is the CG stopping
    tolerance (relative residual of the reduced normal equations, default
    :data:`.cg.TOL`; validated always, used by the iterative solve only).

    ``data`` of shape ``(m+1, n+1, d)`` is fitted per component with the same
    operator (one KKT factorisation for all components on the direct path; the
    same λ on the local path, GCV summed over the components).  ``periodic``
    (validated by :func:`check_periodic`) closes directions; the direct solve
    takes them.
    """
    _check_boundary(boundary)
    smoothing = check_smoothing(smoothing)
    _check_size(x, y)
    periodic = check_periodic(periodic, x, y)
    start = time.perf_counter()
    tol_given = tol is not None
    tol = check_tol(tol)
    if any(periodic):                  # the repeated row first (a void in one copy takes the other's value)
        data = close_data(data, periodic)
    w = check_weights(weights, data, smoothing)
    smooths = not _interpolates(smoothing)
    cells = f"{len(x) - 1}×{len(y) - 1}"
    if any(periodic):
        return _fit_closed(x, y, data, smoothing, slopes, solver, w, periodic, start)
    # below MIN_SMOOTHING the fit is all but the interpolant, which only the KKT system solves stably
    near_interpolation = (smooths and smoothing != "auto" and smoothing < MIN_SMOOTHING and solver == "auto"
                          and len(x) * len(y) <= DIRECT_SMOOTHING_MAX_NODES)
    local = (smooths and slopes is None and solver in ("auto", "local") and is_uniform(x) and is_uniform(y)
             and not near_interpolation)
    if data.ndim == 3 and not local:
        if solver == "local":
            why = "prescribed `slopes`" if slopes is not None else "unevenly spaced nodes"
            raise ValueError(f"solver='local' needs evenly spaced nodes and no `slopes`; this fit has {why}: "
                             "use solver='auto' or 'direct'")
        return _fit_vector(x, y, data, smoothing, slopes, solver, tol if tol_given else None, w, start)
    if (smooths and slopes is None and solver in ("auto", "local") and is_uniform(x) and is_uniform(y)
            and not near_interpolation):
        _check_solver("local", smoothing, len(x) * len(y), cells)
        z, sx, sy, sxy, lam, gcv, info = fit_smoothing(x, y, data, w, smoothing,
                                                       tol if tol_given else LOCAL_TOL)
        return GlobalFit(z=z, sx=sx, sy=sy, sxy=sxy, smoothing=lam, gcv=gcv, solver_info=info)
    if solver == "local":
        _check_solver("local", smoothing, len(x) * len(y), cells)
        why = "prescribed `slopes`" if slopes is not None else "unevenly spaced nodes"
        raise ValueError(f"solver='local' needs evenly spaced nodes and no `slopes`; this fit has {why}: "
                         "use solver='auto' or 'direct'")
    chosen = _choose_solver(x, y, solver, smoothing)
    given = prescribed(x, y, slopes)
    seams = seam_targets(x, y, slopes) if slopes is not None else None
    if smooths:
        return _fit_direct_smoothing(x, y, data, smoothing, given, start, w, seams=seams)
    if chosen == "iterative":
        fit = _try_iterative(x, y, data, smoothing, tol, given, fallback=solver == "auto")
        if fit is not None:
            return fit
    return _interpolate_directly(x, y, data, smoothing, given, seams, (False, False), start=start)


def check_weights(weights, data: np.ndarray, smoothing) -> np.ndarray | None:
    """Validated node weights, NaN voids of ``data`` at weight 0, mean 1 over the others
    (None: neither weights nor voids).  Vector data ``(m+1, n+1, d)`` have one weight per
    node; a NaN in any component makes the node a void."""
    voids = ~np.isfinite(data)
    if data.ndim == 3:
        voids = voids.any(axis=2)
    if weights is None and not voids.any():
        return None
    if weights is None:
        w = np.ones(voids.shape)
    else:
        w = as_float_array(weights, "weights")
        if w.shape != voids.shape:
            raise ValueError(f"`weights` must have the shape of the node grid, {voids.shape}, got {w.shape}")
        bad = np.argwhere(~(np.isfinite(w) & (w >= 0)))
        if bad.size:
            i, j = bad[0]
            raise ValueError(f"`weights` must be finite and >= 0; weights[{i}, {j}] = {w[i, j]!r}")
    w = np.where(voids, 0.0, w)
    if _interpolates(smoothing) and (voids.any() or not np.all(w > 0)):
        what = "NaN voids in z" if voids.any() else "zero `weights`"
        raise ValueError(f"{what} need smoothing: interpolation passes through every node; give "
                         "smoothing='auto' (or a λ > 0)")
    if np.count_nonzero(w) < 6:
        raise ValueError(f"only {np.count_nonzero(w)} nodes carry data (finite z, weight > 0); the fit "
                         "needs at least 6")
    return w / w[w > 0].mean()         # only ratios matter: mean 1 over the nodes with data


# --------------------------------------------------------------------------- vectors and closed grids

def check_periodic(periodic, x: np.ndarray, y: np.ndarray) -> tuple[bool, bool]:
    """``periodic`` as ``(closed along x, closed along y)``; a bool closes both or neither."""
    if isinstance(periodic, (bool, np.bool_)):
        periodic = (bool(periodic), bool(periodic))
    try:
        pair = tuple(periodic)
    except TypeError:
        pair = ()
    if len(pair) != 2 or not all(isinstance(p, (bool, np.bool_)) for p in pair):
        raise ValueError(f"`periodic` must be a pair of bools (closed along x, closed along y), got "
                         f"{periodic!r}")
    pair = (bool(pair[0]), bool(pair[1]))
    for closed, t, name in ((pair[0], x, "x"), (pair[1], y, "y")):
        if closed and len(t) - 1 < 3:
            raise ValueError(f"a closed direction needs at least 3 cells; `{name}` has {len(t) - 1}: "
                             f"give more nodes along {name}, or do not close it")
    return pair


#: Relative tolerance for "the last row (column) of a closed direction repeats the first".
CLOSE_TOL = 1e-9


def close_data(data: np.ndarray, periodic: tuple[bool, bool]) -> np.ndarray:
    """``data`` with the repeated row (column) of a closed direction checked against the first
    and made equal to it (ValueError naming the first node that differs)."""
    out = np.array(data)
    # the scale of each component (vector data: a small component is checked on its own scale)
    magnitude = np.where(np.isfinite(out), np.abs(out), 0.0)
    scale = np.maximum(magnitude.max(axis=(0, 1)), 1e-300)
    for axis, closed, name in ((0, periodic[0], "x"), (1, periodic[1], "y")):
        if not closed:
            continue
        first, last = np.take(out, 0, axis=axis), np.take(out, -1, axis=axis)
        # a void in one copy of the repeated node takes the other copy's value
        first = np.where(np.isnan(first), last, first)
        if axis == 0:
            out[0] = first
        else:
            out[:, 0] = first
        bad = np.argwhere(np.abs(first - last) > CLOSE_TOL * scale)
        if bad.size:
            at = tuple(int(a) for a in bad[0])
            where = ", ".join(map(str, (("-1",) + tuple(map(str, at))) if axis == 0 else
                                       ((str(at[0]), "-1") + tuple(map(str, at[1:])))))
            raise ValueError(f"periodic along {name} needs the last node {'row' if axis == 0 else 'column'} "
                             f"to repeat the first (as scipy's CubicSpline(bc_type='periodic') does): "
                             f"z[{where}] = {float(last[at])!r} but the first is {float(first[at])!r}; "
                             f"append the first {'row' if axis == 0 else 'column'} to close the grid")
        if axis == 0:
            out[-1] = out[0]
        else:
            out[:, -1] = out[:, 0]
    return out


def component_slopes(slopes, r: int, dims: int):
    """``slopes`` of component ``r`` of vector data with ``dims`` components: each array of
    node values has a trailing axis of length ``dims``, each callable returns one."""
    if slopes is None:
        return None
    if not isinstance(slopes, Mapping):
        raise TypeError(f"`slopes` must be None or a mapping, got {type(slopes).__name__}")
    out = {}
    for key, value in slopes.items():
        if callable(value):
            def pick(t, f=value, key=key):
                v = np.asarray(f(t), dtype=float)
                if v.shape not in (np.shape(t) + (dims,), (dims,)):
                    raise ValueError(f"for vector data `slopes['{key}']` must return shape {np.shape(t) + (dims,)} "
                                     f"(the side's points plus {dims} components) or ({dims},), got {v.shape}")
                return v[..., r]
            out[key] = pick
        else:
            v = as_float_array(value, f"slopes['{key}']")
            if v.ndim != 2 or v.shape[1] != dims:
                raise ValueError(f"`slopes['{key}']` of vector data must have shape (side nodes, {dims}), "
                                 f"got {v.shape}")
            out[key] = v[:, r]
    return out


def _prescribed_all(x, y, data, slopes):
    """:func:`prescribed` of scalar data, or the list of one per component of vector data."""
    if data.ndim == 2:
        return prescribed(x, y, slopes)
    return [prescribed(x, y, component_slopes(slopes, r, data.shape[2])) for r in range(data.shape[2])]


#: Keys of ``slopes`` that prescribe the derivative *across* their side (the others are along it).
CROSS_KEYS = {"sx_left": "left", "sx_right": "right", "sy_bottom": "bottom", "sy_top": "top"}


def seam_targets(x: np.ndarray, y: np.ndarray, slopes) -> list:
    """``[(side, values), ...]``: the prescribed cross derivative at the midpoint of every edge
    of each side whose cross derivative ``slopes`` gives (``sx_left`` … ``sy_top``).

    A callable is evaluated at the midpoints; node values are interpolated there by the
    cubic spline through them along the side (not-a-knot; exact for polynomials of degree
    <= 3 in the side's coordinate, so targets of degree <= 2 are met along whole edges).
    """
    from scipy.interpolate import make_interp_spline
    out = []
    if not slopes:
        return out
    for key, side in CROSS_KEYS.items():
        if key not in slopes:
            continue
        t = y if side in ("left", "right") else x
        mid = 0.5 * (t[:-1] + t[1:])
        value = slopes[key]
        if callable(value):
            values = np.array(np.broadcast_to(as_float_array(value(mid.copy()), f"slopes['{key}'](t)"),
                                              mid.shape))
        else:
            nodes = as_float_array(value, f"slopes['{key}']")
            values = make_interp_spline(t, nodes, k=min(3, t.size - 1))(mid)
        if not np.all(np.isfinite(values)):
            raise ValueError(f"`slopes['{key}']` must be finite between the nodes too (at the edge midpoints)")
        out.append((side, values))
    return out


def slope_functions(x: np.ndarray, y: np.ndarray, slopes) -> dict:
    """Each ``slopes`` entry as a function of the side's coordinate: callables as given, node
    values by the cubic spline through them (the interpolant :func:`seam_targets` uses)."""
    from scipy.interpolate import make_interp_spline
    out = {}
    for key, value in (slopes or {}).items():
        t = y if key.endswith(("_left", "_right")) else x
        out[key] = value if callable(value) else make_interp_spline(
            t, as_float_array(value, f"slopes['{key}']"), k=min(3, t.size - 1))
    return out


def _seams_all(x, y, data, slopes):
    """:func:`seam_targets` of scalar data, or one list per component of vector data."""
    if slopes is None:
        return None
    if data.ndim == 2:
        return seam_targets(x, y, slopes)
    return [seam_targets(x, y, component_slopes(slopes, r, data.shape[2])) for r in range(data.shape[2])]


def _scaled_seams(seams, h: float, k: float):
    """Seam targets in grid units (∂/∂u = h ∂/∂x, ∂/∂v = k ∂/∂y)."""
    if not seams:
        return seams
    if isinstance(seams[0], list):
        return [_scaled_seams(comp, h, k) for comp in seams]
    return [(side, values * (h if side in ("left", "right") else k)) for side, values in seams]


def _scaled(given, h: float, k: float):
    """Prescribed node slopes in grid units (``prescribed`` result or a list of them)."""
    if isinstance(given, list):
        return [_scaled(g, h, k) for g in given]
    sxn, syn, used, labels = given
    return sxn * h, syn * k, used, labels


def _fit_closed(x, y, data, smoothing, slopes, solver, w, periodic, start) -> GlobalFit:
    """A grid closed along x and/or y: always the direct solve, with the seams' rows."""
    cells = f"{len(x) - 1}×{len(y) - 1}"
    if solver not in ("auto", "direct"):
        raise ValueError(f"closed directions (periodic={periodic}) are solved directly: give "
                         f"solver='auto' or 'direct', got solver={solver!r}")
    if slopes is not None and isinstance(slopes, Mapping):
        seam = [key for key in slopes if (periodic[0] and key.endswith(("_left", "_right")))
                or (periodic[1] and key.endswith(("_bottom", "_top")))]
        if seam:
            raise ValueError(f"`slopes` key {seam[0]!r} names a side that the closed direction turns into "
                             "a seam (no side to prescribe there): drop it, or do not close that direction")
    _check_limits("direct", smoothing, len(x) * len(y), cells)
    if periodic[0] and periodic[1] and _interpolates(smoothing) and not (is_uniform(x) and is_uniform(y)):
        m, n = len(x) - 1, len(y) - 1
        raise ValueError("a grid closed in both directions (periodic=(True, True)) has a C¹ interpolant on "
                         "evenly spaced nodes only: on uneven ones the C¹ conditions leave "
                         f"m + n − 3 = {m + n - 3} linear conditions on the node values themselves (measured "
                         "as a rank deficit), which data rarely meet; give evenly spaced parameters (e.g. "
                         "grid_parameters(points, 'uniform')), or fit in the least-squares sense with "
                         "smoothing=1e-6, which is exactly C¹ across both seams")
    given = _prescribed_all(x, y, data, slopes)
    seams = _seams_all(x, y, data, slopes)
    if not _interpolates(smoothing):
        return _fit_direct_smoothing(x, y, data, smoothing, given, start, w, periodic, seams)
    return _interpolate_directly(x, y, data, smoothing, given, seams, periodic, start=start)


def _fit_vector(x, y, data, smoothing, slopes, solver, tol, w, start) -> GlobalFit:
    """Vector data off the local path: one direct solve for all components, or the iterative
    solve component by component (the same march and operator for each)."""
    dims = data.shape[2]
    chosen = _choose_solver(x, y, solver, smoothing)
    given = _prescribed_all(x, y, data, slopes)
    seams = _seams_all(x, y, data, slopes)
    if not _interpolates(smoothing):
        return _fit_direct_smoothing(x, y, data, smoothing, given, start, w, seams=seams)
    if chosen == "iterative":
        fits = []
        for r in range(dims):
            fit = _try_iterative(x, y, np.ascontiguousarray(data[..., r]), smoothing, check_tol(tol),
                                 given[r], fallback=solver == "auto")
            if fit is None:
                break
            fits.append(fit)
        else:
            z, sx, sy, sxy = (np.stack([getattr(f, a) for f in fits], axis=-1) for a in ("z", "sx", "sy", "sxy"))
            infos = [f.solver_info for f in fits]
            info = SolverInfo(infos[0].solver, sum(i.iterations for i in infos),
                              max(i.residual for i in infos), infos[0].tol, infos[0].free,
                              time.perf_counter() - start, sum(i.inner for i in infos))
            used = {key: np.stack([f.slopes[key] for f in fits], axis=-1) for key in fits[0].slopes}
            return GlobalFit(z=z, sx=sx, sy=sy, sxy=sxy, smoothing=fits[0].smoothing, slopes=used,
                             solver_info=info)
    return _interpolate_directly(x, y, data, smoothing, given, seams, (False, False), start=start)


def _interpolate_directly(x, y, data, smoothing, given, seams, periodic, *, start) -> GlobalFit:
    """:func:`.direct.fit_direct` interpolating, solved with x and y divided by one length (the
    geometric mean of the mean steps) and scaled back, so that the units of x and y change nothing
    but the scale (at 1e-90 the raw system missed its C¹ rows by 7e-5 of the data).  One length for
    both: the interpolation energy is measured in x, y units, and only an isotropic scaling keeps
    its minimiser (the iterative solve's)."""
    m, n = len(x) - 1, len(y) - 1
    h = k = float(np.sqrt((x[-1] - x[0]) / m * (y[-1] - y[0]) / n))
    sol = fit_direct((x - x[0]) / h, (y - y[0]) / k, data, smoothing=smoothing, prescribed=_scaled(given, h, k),
                     periodic=periodic, seams=_scaled_seams(seams, h, k))
    return _from_direct(sol, h, k, sol.smoothing, start)


def _from_direct(sol, h: float, k: float, smoothing, start: float) -> GlobalFit:
    """The report of a direct solve made in coordinates divided by ``h`` (x) and ``k`` (y)."""
    return GlobalFit(z=sol.z, sx=sol.sx / h, sy=sol.sy / k, sxy=sol.sxy / (h * k), smoothing=smoothing,
                     gcv=sol.gcv, slopes=sol.slopes,
                     solver_info=SolverInfo("direct", 0, 0.0, 0.0, sol.free, time.perf_counter() - start))


def _fit_direct_smoothing(x, y, data, smoothing, given, start, w=None, periodic=(False, False),
                          seams=None) -> GlobalFit:
    """Smoothing by the KKT solve, in grid units so that λ means what it means on the local path.

    The direct solve minimises ``(1/N) Σ (S − z)² + λ' A E``; in grid units (mean cell
    the unit square, ``A = m n``) that is the local solver's ``Σ (S − z)² + λ E`` for
    ``λ' = λ / (N m n)``.
    """
    m, n = len(x) - 1, len(y) - 1
    h, k = (x[-1] - x[0]) / m, (y[-1] - y[0]) / n
    xg, yg = (x - x[0]) / h, (y - y[0]) / k
    N = len(x) * len(y)
    factor = N * m * n
    inner = smoothing if smoothing == "auto" else smoothing / factor
    sol = fit_direct(xg, yg, data, smoothing=inner, prescribed=_scaled(given, h, k), weights=w,
                     periodic=periodic, seams=_scaled_seams(seams, h, k))
    return _from_direct(sol, h, k, sol.smoothing * factor, start)


def _try_iterative(x, y, data, smoothing, tol, given, *, fallback: bool) -> GlobalFit | None:
    """The iterative fit, or None where ``'auto'`` should solve directly instead.

    ``fallback``: ``solver='auto'`` was asked for; the direct solve then takes over
    (within its limit) when the march cannot take the slopes or CG does not converge.
    """
    nodes = len(x) * len(y)
    direct_ok = fallback and nodes <= DIRECT_MAX_NODES
    sxn, syn, used, _ = given
    try:
        seeds = plan(sxn, syn)
    except ValueError as exc:
        if direct_ok:
            return None                # only the KKT system takes these slopes
        if fallback:
            raise ValueError(f"{exc}; the direct solve that takes them is limited to "
                             f"{DIRECT_MAX_NODES} nodes and this grid has {nodes}: prescribe both "
                             "derivatives on the left and bottom sides only (mirror the coordinates "
                             "so that the shared sides are those), or use a coarser grid") from None
        raise ValueError(f"{exc}: use solver='direct' (up to {DIRECT_MAX_NODES} nodes)") from None
    try:
        return _fit_iterative(x, y, data, smoothing, tol, sxn, syn, used, seeds)
    except ConvergenceError:
        if direct_ok:
            return None                # 'auto': the direct solve where CG did not converge
        raise


def _fit_iterative(x, y, data, smoothing, tol, sxn, syn, used, seeds) -> GlobalFit:
    """Interpolation by the matrix-free null-space solve (:func:`.cg.fit_iterative`).

    ``sxn, syn``: prescribed derivatives at the nodes (NaN where none), ``used`` the
    validated ``slopes``, ``seeds`` the march's plan for them.
    """
    m, n = len(x) - 1, len(y) - 1
    N = (m + 1) * (n + 1)
    q0 = quadratic_part(x, y, data)
    z0, sx0, sy0 = (q0[r * N:(r + 1) * N].reshape(m + 1, n + 1) for r in range(3))
    scale = max(float(np.ptp(data)), float(np.abs(data).max()))
    if np.abs(data - z0).max() <= QUADRATIC_FLOOR * scale and not used:
        z0 = data               # a quadratic to rounding: E = 0 at q = 0, nothing to iterate on
    sx, sy, info = fit_iterative(x, y, data, sxn, syn, (z0, sx0, sy0), tol, seeds)
    # cell twists of the sum from (7) (the quadratic's own twist is added exactly)
    z = np.ascontiguousarray(data)
    cell = twists_from_7(x, y, z, sx, sy)
    sxy = fill_twists(x, y, cell, sx, sy)
    lam = None if smoothing is None else 0.0
    return GlobalFit(z=z.copy(), sx=np.ascontiguousarray(sx), sy=np.ascontiguousarray(sy), sxy=sxy,
                     smoothing=lam, gcv=None, slopes=used, solver_info=info)
