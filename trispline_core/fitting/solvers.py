"""Which solver fits which problem: one decision table, the size limits, the fallbacks.

The global method (and smoothing) chooses the node parameters of the paper's C¹
space by minimising the energy of :mod:`.energy` subject to the exact C¹ conditions;
three solvers do that, each for part of the problems:

=============  ====================================================  ==========================================
solver         takes                                                 limit (nodes)
=============  ====================================================  ==========================================
``direct``     everything: interpolation, smoothing (λ or GCV),      :data:`DIRECT_MAX_NODES` interpolating,
               slopes, weights and voids, closed directions          :data:`DIRECT_SMOOTHING_MAX_NODES`
               (:mod:`.direct`, one sparse KKT factorisation)        smoothing, :data:`AUTO_MAX_NODES` with GCV
``iterative``  interpolation, with most sets of slopes (not closed;  :data:`ITERATIVE_MAX_NODES`
               :mod:`.cg`: the march's free seeds by CG)
``local``      smoothing on evenly spaced nodes without slopes (not  :data:`LOCAL_MAX_NODES`
               closed; :mod:`.smoothing`: the local basis by CG)
=============  ====================================================  ==========================================

``solver='auto'`` takes the first row of :data:`AUTO_RULES` whose condition holds.
A solver asked for by name is checked against what it takes (:func:`refusal`), and
so is the one the rules chose (its size limit).  The one fallback: an ``'auto'``
choice of ``'iterative'`` that raises :class:`~trispline_core.ConvergenceError` or
:class:`~trispline_core.UnsupportedSlopesError` is solved directly when the grid is
within the direct limit; the report's ``fallback`` says why.  No other exception
triggers a fallback (a bug propagates).  ``benchmarks/bench_direct.py`` and
``benchmarks/bench_noisy.py --iterative`` measure what the limits cost.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..errors import ConstraintError, ConvergenceError, UnsupportedSlopesError
from .cg import SolverInfo, fit_iterative
from .direct import fit_direct
from .energy import QUADRATIC_FLOOR, fill_twists, quadratic_part, twists_from_7
from .problem import Problem, seams_in_grid_units, slopes_in_grid_units
from .seeds import plan
from .smoothing import MIN_SMOOTHING, fit_smoothing
from .smoothing import TOL as LOCAL_TOL

__all__ = [
    "Rule",
    "AUTO_RULES",
    "Solution",
    "choose",
    "refusal",
    "solve",
    "ITERATIVE_FROM",
    "ASPECT_ITERATIVE",
    "DIRECT_MAX_NODES",
    "DIRECT_SMOOTHING_MAX_NODES",
    "ITERATIVE_MAX_NODES",
    "AUTO_MAX_NODES",
    "LOCAL_MAX_NODES",
    "FALLBACK_ERRORS",
]

#: From this many nodes on, ``solver='auto'`` interpolates with the matrix-free iterative solve.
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

#: The exceptions on which an ``'auto'`` iterative solve falls back to the direct one.
FALLBACK_ERRORS = (ConvergenceError, UnsupportedSlopesError)


@dataclass(frozen=True)
class Rule:
    """One row of the decision table: ``when`` in words, its ``test``, the ``solver`` it picks."""

    when: str
    test: Callable[[Problem], bool]
    solver: str


def _tiny_lambda(p: Problem) -> bool:
    return (
        not p.interpolates
        and p.smoothing != "auto"
        and p.smoothing < MIN_SMOOTHING
        and p.nodes <= DIRECT_SMOOTHING_MAX_NODES
    )


#: ``solver='auto'``: the first rule whose test holds picks the solver.
AUTO_RULES = (
    Rule("closed directions: the seams' rows belong to the KKT system", lambda p: any(p.periodic), "direct"),
    Rule(
        f"0 < λ < {MIN_SMOOTHING:g}: all but the interpolant, which only the KKT system solves stably",
        _tiny_lambda,
        "direct",
    ),
    Rule(
        "smoothing on evenly spaced nodes without slopes: the local basis, any size",
        lambda p: not p.interpolates and p.slopes is None and p.uniform,
        "local",
    ),
    Rule("smoothing on unevenly spaced nodes or with slopes", lambda p: not p.interpolates, "direct"),
    Rule(
        f"interpolation of {ITERATIVE_FROM} nodes or more, cells of aspect <= {ASPECT_ITERATIVE} (or beyond the "
        "direct limit): the march's free seeds by CG, cost like N",
        lambda p: p.nodes >= ITERATIVE_FROM and (p.aspect <= ASPECT_ITERATIVE or p.nodes > DIRECT_MAX_NODES),
        "iterative",
    ),
    Rule("interpolation of a smaller grid, or of elongated cells", lambda p: True, "direct"),
)


def choose(p: Problem) -> tuple[str, str]:
    """``(solver, why)`` for the problem: the rule of :data:`AUTO_RULES` that applies, or the
    solver asked for; ValueError (with the fix) if that solver cannot take the problem."""
    if p.solver == "auto":
        rule = next(r for r in AUTO_RULES if r.test(p))
        solver, why = rule.solver, rule.when
    else:
        solver, why = p.solver, "as asked"
    message = refusal(solver, p)
    if message:
        raise ValueError(message)
    return solver, why


def refusal(solver: str, p: Problem) -> str | None:
    """Why ``solver`` cannot take ``p`` (the message, with the fix), or None."""
    cells, nodes = p.cells, p.nodes
    if any(p.periodic) and solver != "direct":
        return (
            f"closed directions (periodic={p.periodic}) are solved directly: give solver='auto' or "
            f"'direct', got solver={solver!r}"
        )
    if solver == "local":
        if p.interpolates:
            return (
                "solver='local' smooths: give smoothing > 0 or 'auto' (interpolation uses solver='direct' "
                f"or 'iterative'); got smoothing={p.smoothing!r}"
            )
        if nodes > LOCAL_MAX_NODES:
            return (
                f"the local smoothing solve is limited to {LOCAL_MAX_NODES} nodes (about 1 KB each); this "
                f"grid has {nodes} nodes ({cells} cells): subsample it, e.g. z[::2, ::2]"
            )
        if p.slopes is not None or not p.uniform:
            why = "prescribed `slopes`" if p.slopes is not None else "unevenly spaced nodes"
            return (
                f"solver='local' needs evenly spaced nodes and no `slopes`; this fit has {why}: use "
                "solver='auto' or 'direct'"
            )
        return None
    if solver == "iterative":
        if not p.interpolates:
            return (
                "solver='iterative' interpolates (with or without slopes): give smoothing=None, or leave "
                "solver='auto' (uniform grids smooth with the local solver at any size); got "
                f"smoothing={p.smoothing!r} on {cells} cells"
            )
        if nodes > ITERATIVE_MAX_NODES:
            return (
                f"the iterative global solve is limited to {ITERATIVE_MAX_NODES} nodes (about 1449²; its time "
                f"grows like N, see benchmarks/bench_noisy.py --iterative); this grid has {nodes} nodes "
                f"({cells} cells): use a coarser grid, or smooth (smoothing='auto' on a uniform grid has no "
                "size limit)"
            )
        return None
    # direct
    limit = DIRECT_MAX_NODES if p.interpolates else DIRECT_SMOOTHING_MAX_NODES
    if nodes > limit:
        what = (
            "interpolate with smoothing=None, which uses the iterative solver, or "
            if p.interpolates and not any(p.periodic)
            else ""
        )
        size = "about 401² nodes" if p.interpolates else "about 301² nodes with smoothing"
        return (
            f"the direct global solve is limited to {limit} nodes ({size}; its time and memory grow like "
            f"N^1.5, see benchmarks/bench_direct.py); this grid has {nodes} nodes ({cells} cells): {what}use "
            + (
                "a coarser grid (closed grids are solved directly only)"
                if any(p.periodic)
                else "a coarser grid, or evenly spaced nodes (smoothing on a uniform grid has no size limit)"
            )
        )
    if p.smoothing == "auto" and nodes > AUTO_MAX_NODES:
        return (
            f"smoothing='auto' is limited to {AUTO_MAX_NODES} nodes (it factorises the system for about 20 "
            f"values of λ; see benchmarks/bench_direct.py); this grid has {nodes} nodes ({cells} cells) with "
            "uneven spacing: resample it to evenly spaced nodes (the local solver then takes any size), or "
            "use a coarser grid"
        )
    return None


# --------------------------------------------------------------------------- the solve


@dataclass
class Solution:
    """Node parameters of a solve and what the solver did."""

    z: np.ndarray
    sx: np.ndarray
    sy: np.ndarray
    sxy: np.ndarray
    smoothing: float | None
    """λ used (None when interpolating, 0.0 for ``smoothing=0``)."""
    gcv: float | None
    slopes: dict
    """The prescribed node values used (``{}`` without slopes)."""
    info: SolverInfo
    why: str = ""
    """The rule that chose the solver (or ``'as asked'``)."""
    note: str = ""
    """How the chosen solver went about it, when that is worth saying (appended to ``why``)."""
    fallback: str = ""
    """Why another solver than the chosen one gave the result (``''``: none did)."""


def solve(p: Problem) -> Solution:
    """Node parameters of the global fit of ``p`` by the solver :func:`choose` picks."""
    solver, why = choose(p)
    start = time.perf_counter()
    try:
        sol = _RUNNERS[solver](p, start)
    except FALLBACK_ERRORS as exc:
        if solver != "iterative":
            raise
        if p.solver == "auto" and p.nodes <= DIRECT_MAX_NODES:
            sol = _RUNNERS["direct"](p, start)
            sol.fallback = f"the iterative solve failed ({exc}); solved directly"
            return _stamped(sol, why)
        if isinstance(exc, UnsupportedSlopesError):
            if p.solver == "auto":
                raise UnsupportedSlopesError(
                    f"{exc}; the direct solve that takes them is limited to {DIRECT_MAX_NODES} nodes and this grid "
                    f"has {p.nodes}: prescribe both derivatives on the left and bottom sides only (mirror the "
                    "coordinates so that the shared sides are those), or use a coarser grid"
                ) from None
            raise UnsupportedSlopesError(f"{exc}: use solver='direct' (up to {DIRECT_MAX_NODES} nodes)") from None
        raise
    return _stamped(sol, why)


def _stamped(sol: Solution, why: str) -> Solution:
    sol.why = f"{why}; {sol.note}" if sol.note else why
    return sol


def _direct(p: Problem, start: float) -> Solution:
    return _direct_interpolation(p, start) if p.interpolates else _direct_smoothing(p, start)


def _direct_interpolation(p: Problem, start: float) -> Solution:
    """:func:`.direct.fit_direct` interpolating, solved with x and y divided by one length (the
    geometric mean of the mean steps) and scaled back, so that the units of x and y change nothing
    but the scale (at 1e-90 the raw system missed its C¹ rows by 7e-5 of the data).  One length for
    both: the interpolation energy is measured in x, y units, and only an isotropic scaling keeps
    its minimiser (the iterative solve's)."""
    x, y = p.x, p.y
    m, n = len(x) - 1, len(y) - 1
    if all(p.periodic) and not p.uniform:
        # a ConstraintError, like a solve that misses its C¹ rows: interpolate() fits such grids in the
        # least-squares sense instead (functions._closed_least_squares), before any factorisation here
        cause = (
            f"on uneven nodes the C¹ conditions leave m + n − 3 = {m + n - 3} linear conditions on the node "
            "values themselves (measured as a rank deficit), which data rarely meet"
        )
        raise ConstraintError(
            "a grid closed in both directions (periodic=(True, True)) has a C¹ interpolant on evenly spaced "
            f"nodes only: {cause}; give evenly spaced parameters (e.g. grid_parameters(points, 'uniform')), or "
            "fit in the least-squares sense with smoothing=1e-6, which is exactly C¹ across both seams",
            cause=cause,
        )
    h = k = float(np.sqrt((x[-1] - x[0]) / m * (y[-1] - y[0]) / n))
    sol = fit_direct(
        (x - x[0]) / h,
        (y - y[0]) / k,
        p.data,
        smoothing=p.smoothing,
        prescribed=slopes_in_grid_units(p.given, h, k),
        periodic=p.periodic,
        seams=seams_in_grid_units(p.seams, h, k),
    )
    return _from_direct(sol, h, k, sol.smoothing, start)


def _direct_smoothing(p: Problem, start: float) -> Solution:
    """Smoothing by the KKT solve, in grid units so that λ means what it means on the local path.

    The direct solve minimises ``(1/N) Σ (S − z)² + λ' A E``; in grid units (mean cell
    the unit square, ``A = m n``) that is the local solver's ``Σ (S − z)² + λ E`` for
    ``λ' = λ / (N m n)``.
    """
    x, y = p.x, p.y
    m, n = len(x) - 1, len(y) - 1
    h, k = (x[-1] - x[0]) / m, (y[-1] - y[0]) / n
    factor = p.nodes * m * n
    inner = p.smoothing if p.smoothing == "auto" else p.smoothing / factor
    sol = fit_direct(
        (x - x[0]) / h,
        (y - y[0]) / k,
        p.data,
        smoothing=inner,
        prescribed=slopes_in_grid_units(p.given, h, k),
        weights=p.weights,
        periodic=p.periodic,
        seams=seams_in_grid_units(p.seams, h, k),
    )
    return _from_direct(sol, h, k, sol.smoothing * factor, start)


def _from_direct(sol, h: float, k: float, smoothing, start: float) -> Solution:
    """The solution of a direct solve made in coordinates divided by ``h`` (x) and ``k`` (y)."""
    return Solution(
        z=sol.z,
        sx=sol.sx / h,
        sy=sol.sy / k,
        sxy=sol.sxy / (h * k),
        smoothing=smoothing,
        gcv=sol.gcv,
        slopes=sol.slopes,
        info=SolverInfo("direct", 0, 0.0, 0.0, sol.free, time.perf_counter() - start),
        note="by the FFT (a closed grid with even steps around: fitting/circulant.py)" if sol.how == "fft" else "",
    )


def _local(p: Problem, start: float) -> Solution:
    z, sx, sy, sxy, lam, gcv, info = fit_smoothing(
        p.x, p.y, p.data, p.weights, p.smoothing, LOCAL_TOL if p.tol is None else p.tol
    )
    return Solution(z=z, sx=sx, sy=sy, sxy=sxy, smoothing=lam, gcv=gcv, slopes={}, info=info)


def _iterative(p: Problem, start: float) -> Solution:
    """Interpolation by the matrix-free null-space solve (:func:`.cg.fit_iterative`), component by
    component for vector data (the same march and operator for each)."""
    from .cg import default_tol

    tol = default_tol(max(len(p.x), len(p.y)) - 1) if p.tol is None else p.tol
    if not p.vector:
        return _iterative_scalar(p.x, p.y, p.data, p.smoothing, tol, p.given)
    fits = [
        _iterative_scalar(p.x, p.y, np.ascontiguousarray(p.data[..., r]), p.smoothing, tol, p.given[r])
        for r in range(p.data.shape[2])
    ]
    z, sx, sy, sxy = (np.stack([getattr(f, a) for f in fits], axis=-1) for a in ("z", "sx", "sy", "sxy"))
    infos = [f.info for f in fits]
    info = SolverInfo(
        infos[0].solver,
        sum(i.iterations for i in infos),
        max(i.residual for i in infos),
        infos[0].tol,
        infos[0].free,
        time.perf_counter() - start,
        sum(i.inner for i in infos),
    )
    used = {key: np.stack([f.slopes[key] for f in fits], axis=-1) for key in fits[0].slopes}
    return Solution(z=z, sx=sx, sy=sy, sxy=sxy, smoothing=fits[0].smoothing, gcv=None, slopes=used, info=info)


def _iterative_scalar(x, y, data, smoothing, tol, given) -> Solution:
    """One component: the march's seeds for the slopes (:func:`.seeds.plan`, which raises
    :class:`~trispline_core.UnsupportedSlopesError`), then CG."""
    sxn, syn, used, _ = given
    seeds = plan(sxn, syn)
    m, n = len(x) - 1, len(y) - 1
    N = (m + 1) * (n + 1)
    q0 = quadratic_part(x, y, data)
    z0, sx0, sy0 = (q0[r * N : (r + 1) * N].reshape(m + 1, n + 1) for r in range(3))
    scale = max(float(np.ptp(data)), float(np.abs(data).max()))
    if np.abs(data - z0).max() <= QUADRATIC_FLOOR * scale and not used:
        z0 = data  # a quadratic to rounding: E = 0 at q = 0, nothing to iterate on
    sx, sy, info = fit_iterative(x, y, data, sxn, syn, (z0, sx0, sy0), tol, seeds)
    # cell twists of the sum from (7) (the quadratic's own twist is added exactly)
    z = np.ascontiguousarray(data)
    cell = twists_from_7(x, y, z, sx, sy)
    sxy = fill_twists(x, y, cell, sx, sy)
    lam = None if smoothing is None else 0.0
    return Solution(
        z=z.copy(),
        sx=np.ascontiguousarray(sx),
        sy=np.ascontiguousarray(sy),
        sxy=sxy,
        smoothing=lam,
        gcv=None,
        slopes=used,
        info=info,
    )


_RUNNERS = {"direct": _direct, "iterative": _iterative, "local": _local}
