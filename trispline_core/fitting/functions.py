"""The fitting functions: data in, ``(TriSpline, FitReport)`` out (scipy's ``make_*`` shape).

* :func:`interpolate` — through every node: the paper's recursion, or the global method's
  energy-minimising interpolant (``method='auto'``: the recursion unless it rings);
* :func:`smooth` — least squares plus λ·energy on the same C¹ space, λ given or by GCV,
  with weights, voids (NaN), prescribed slopes and closed directions;
* :func:`fit` — the policy for data of unknown kind (the command line's ``--method auto``):
  the recursion when it stays in the data's range, else smoothing with GCV.

Each validates its own options once (:mod:`.problem`), lets the decision table of
:mod:`.solvers` pick the solver, and returns the evaluator
(:class:`~trispline_core.TriSpline`, which knows nothing of how it was fitted) with a
complete :class:`~trispline_core.FitReport`.
"""

from __future__ import annotations

import os
import sys
import time

import numpy as np
from numpy.typing import ArrayLike

from .._blas import one_blas_thread
from .._types import Boundary, Knots, Periodic, Slopes, Smoothing, Weights
from .._validation import as_axis, check_choice, check_fitted, check_scale, values_and_max
from ..errors import ClosedGridWarning, ConstraintError, ConvergenceError
from ..evaluator.spline import TriSpline
from ..scheme import ringing as _ringing
from ..scheme.recursion import fit_recursion
from .data_term import DataTerm, SplineGrid
from .energy import quadratic_part
from .knots import ToleranceError, coarsest_grid, has_wide_gap, is_uniform_axis, resolve_knots
from .least_squares import MAXITER as LS_MAXITER
from .least_squares import TOL, VOID_CURVATURE, gcv_least_squares, shared_energy, solve_least_squares
from .problem import check_smoothing, check_weights, make_problem, seam_angles
from .report import FitReport
from .smoothing import _filled, gcv_lambda, is_uniform
from .solvers import DIRECT_SMOOTHING_MAX_NODES, solve
from .uneven_knots import UnevenSystem, gcv_uneven, solve_uneven

__all__ = [
    "interpolate",
    "smooth",
    "fit",
    "approximate",
    "INTERPOLATION_METHODS",
    "FIT_METHODS",
    "APPROXIMATE_SMOOTHING",
    "APPROXIMATE_VOID_SMOOTHING",
]

#: Values of ``method`` for :func:`interpolate`.
INTERPOLATION_METHODS = ("recursion", "global", "auto")
#: Values of ``method`` for :func:`fit` (the command line's ``--method``).
FIT_METHODS = ("auto", "recursion", "global")

_VOIDS_NEED_SMOOTHING = (
    "NaN marks a void: interpolation needs every node; smooth(x, y, z) (smoothing='auto') fills voids"
)


def _axes_and_values(x, y, z, voids: str):
    x = as_axis(x, "x")
    y = as_axis(y, "y")
    z, zmax = values_and_max(z, "z", (x.size, y.size), voids, trailing=True)
    check_scale(x, y, z, zmax)
    return x, y, z


# --------------------------------------------------------------------------- interpolate


@one_blas_thread
def interpolate(
    x: ArrayLike,
    y: ArrayLike,
    z: ArrayLike,
    *,
    method: str = "recursion",
    boundary: Boundary = "auto",
    order: str | None = None,
    slopes: Slopes = None,
    periodic: Periodic = None,
    solver: str = "auto",
    tol: float | None = None,
) -> tuple[TriSpline, FitReport]:
    """C¹ piecewise-cubic interpolant through every node of a rectangular grid.

    Parameters
    ----------
    x : (m+1,) array_like
        Strictly increasing node abscissae; spacing may vary.
    y : (n+1,) array_like
        Strictly increasing node ordinates.
    z : (m+1, n+1) or (m+1, n+1, d) array_like
        Data, ``z[i, j] = f(x[i], y[j])`` (scipy's ``RectBivariateSpline`` convention).  A
        trailing axis makes the values vectors (e.g. the x, y, z of a grid of 3-D points over
        parameters from :func:`~trispline_core.grid_parameters`): every component is fitted by
        the same operator, so the fit of ``z @ Q`` is the fit of ``z`` times ``Q``.
    method : {'recursion', 'global', 'auto'}, optional
        ``'recursion'`` (default): the paper's scheme, exactly — the node parameters follow
        from boundary data on the bottom and left lines without solving equations; fastest;
        only marginally stable, so it warns (:class:`~trispline_core.RecursionRingingWarning`)
        when its surface overshoots the data range by more than
        :data:`~trispline_core.RINGING_THRESHOLD`.  ``'global'``: the same patches and exact C¹
        conditions, the 3m + 3n + 2 parameters they leave free chosen to minimise the energy
        E (below): stable, needs ``m, n >= 2``.  ``'auto'``: the recursion, unless it rings or
        an option only the global method takes is given; then ``'global'`` (the report's
        ``fallback`` says why).
    boundary : 'auto', mapping or callable, optional (recursion)
        The recursion's initial data: a mapping with exactly the keys ``sx_bottom``,
        ``sxy_bottom`` (∂S/∂x and the twist on ``y = y[0]``, shape ``(m+1,)``), ``sy_left``,
        ``sxy_left`` (∂S/∂y and the twist on ``x = x[0]``, shape ``(n+1,)``; the corner twists
        agree); a callable ``(X, Y) -> (fx, fy, fxy)`` of exact derivatives; or ``'auto'``
        (default): estimated by high-order 1-D splines near the two sides
        (:mod:`trispline_core.scheme.boundary`).  Vector data: a trailing axis on each.
    order : {'columns', 'rows'}, optional (recursion)
        Marching order; both give identical numbers.
    slopes : mapping, optional (global)
        Prescribed side derivatives, met exactly (to 1e-9) at the side's nodes: keys
        ``sx_left, sx_right, sx_bottom, sx_top, sy_left, sy_right, sy_bottom, sy_top``
        (``sx`` = ∂S/∂x, ``sy`` = ∂S/∂y; left/right are ``x = x[0]``/``x[-1]``, bottom/top
        ``y = y[0]``/``y[-1]``); arrays of the side's node values or callables of the
        coordinate along the side.  The cross derivative is also met at every edge's midpoint
        where the space allows it, so a neighbour that is a plane or a cylinder is met along
        the whole seam (the report's ``seam_angles`` says what was reached).  Two keys meeting
        at a corner must agree there.  The iterative solver (big grids) takes both derivatives
        on the left and bottom sides and one on the right and top; other sets need the direct
        solve (``solver='auto'`` falls back to it where the grid allows).
    periodic : (bool, bool), optional (global)
        Close the grid along x and/or y: the last node row (column) repeats the first, and S is
        C¹ across the seam too (a tube, a ring).  Evenly spaced nodes around a closed direction
        always interpolate; on uneven ones the C¹ conditions around the loop may leave no
        interpolant (closed in both directions they never do): the fit is then the least-squares
        fit in the C¹ space (:data:`CLOSED_LEAST_SQUARES_SMOOTHING`), exactly C¹, with a
        :class:`~trispline_core.ClosedGridWarning` and the report's ``fallback`` naming the
        largest deviation at the points.
    solver : {'auto', 'direct', 'iterative'}, optional (global)
        See :mod:`trispline_core.fitting.solvers` (the decision table and the size limits).
    tol : float, optional (global, iterative solver)
        Relative residual at which the conjugate gradients stop (default 1e-7, tightened to
        0.5/cells³ on grids of more than about 160 cells per axis, so that it does not cap the
        accuracy above the space's own error: :func:`trispline_core.fitting.cg.default_tol`).

    Returns
    -------
    spline : TriSpline
    report : FitReport

    Notes
    -----
    The recursion (theorem of the paper), for i = 1…m, j = 1…n::

        S11(i,j) = 3 (f_ij − f_{i−1,j} + f_{i−1,j−1} − f_{i,j−1}) / (h_i k_j)
                   − S11(i−1,j−1) − ½ S11(i,j−1) − ½ S11(i−1,j)
        S01(i,j) = S01(i−1,j) + ½ h_i [S11(i,j) + S11(i−1,j)]
        S10(i,j) = S10(i,j−1) + ½ k_j [S11(i,j) + S11(i,j−1)]

    With exact boundary data it reproduces every cubic and converges at third order; its
    characteristic polynomial ``1 + a/2 + b/2 + ab`` vanishes on the unit torus, so errors
    in the data or the boundary estimate are carried across the grid without decay.

    The global method's energy, integrated exactly triangle by triangle, is ::

        E(S) = Σ_T ∫∫_T |D³S|² dA + β Σ_e (1/ℓ_e) ∫_e |[D²S]|² ds,   β = 1,

    zero exactly on global quadratics (which every mode reproduces); see
    :mod:`trispline_core.fitting.energy`.

    Examples
    --------
    >>> import numpy as np
    >>> from trispline_core import interpolate
    >>> x = np.linspace(0, 1, 5); y = np.linspace(0, 2, 9)
    >>> z = x[:, None] ** 2 + x[:, None] * y[None, :]
    >>> s, report = interpolate(x, y, z, boundary=lambda X, Y: (2 * X + Y, X, np.ones_like(X)))
    >>> round(float(s(0.3, 1.1)), 12), report.method            # cubics are reproduced
    (0.42, 'recursion')
    """
    method = check_choice(method, "method", INTERPOLATION_METHODS)
    global_only = {"slopes": slopes, "periodic": periodic, "tol": tol}
    if solver != "auto":
        global_only["solver"] = solver
    recursion_only = {"order": order}
    if not (isinstance(boundary, str) and boundary == "auto"):
        recursion_only["boundary"] = boundary
    if method == "recursion" or (method == "auto" and all(v is None for v in global_only.values())):
        for name, value in global_only.items():
            if value is not None:
                raise ValueError(
                    f"`{name}` needs method='global'; the recursion interpolates and takes its slopes from `boundary`"
                )
        x, y, z = _axes_and_values(x, y, z, _VOIDS_NEED_SMOOTHING)
        if method == "recursion":
            return _recursion(x, y, z, boundary, order, warn=True)
        spline, report = _recursion(x, y, z, boundary, order, warn=False)
        if report.overshoot <= _ringing.RINGING_THRESHOLD:
            return spline, report
        why = "method='auto': the recursion rang"
        fallback = (
            f"the recursion's surface overshot the data range by {report.overshoot:.1%} (more than "
            f"{_ringing.RINGING_THRESHOLD:.0%}): the global interpolant instead"
        )
        return _global(x, y, z, None, None, None, None, "auto", None, why=why, fallback=fallback)
    for name, value in recursion_only.items():
        if value is not None:
            fix = (
                "prescribe side derivatives with `slopes=` instead"
                if name == "boundary"
                else "leave it out (it is the recursion's marching order)"
            )
            raise ValueError(
                f"`{name}` belongs to the recursion (method='recursion'); method='global' chooses "
                f"all slopes itself (got {name}={value!r}); {fix}"
            )
    x, y, z = _axes_and_values(x, y, z, _VOIDS_NEED_SMOOTHING)
    why = "method='auto': options only the global method takes" if method == "auto" else ""
    closed = periodic is not None and slopes is None and solver in ("auto", "direct")
    try:
        return _global(x, y, z, None, None, slopes, periodic, solver, tol, why=why)
    except ConstraintError as exc:
        if not (closed and np.any(np.atleast_1d(periodic))):
            raise
        return _closed_least_squares(x, y, z, periodic, solver, tol, why, exc.cause)


#: The unit-free λ of the least-squares fit that replaces interpolation on a closed grid without
#: an exact C¹ interpolant (:class:`~trispline_core.ClosedGridWarning`): small enough that the
#: fit is the least-squares fit of the points in the C¹ space, to well below its own deviation.
CLOSED_LEAST_SQUARES_SMOOTHING = 1e-9


def _closed_least_squares(x, y, z, periodic, solver, tol, why, cause: str) -> tuple[TriSpline, FitReport]:
    """The closed grid's fit when its C¹ conditions leave no interpolant: least squares, reported and warned."""
    import warnings

    spline, report = _global(x, y, z, CLOSED_LEAST_SQUARES_SMOOTHING, None, None, periodic, solver, tol, why=why)
    size = float(np.ptp(np.asarray(z, dtype=float).reshape(-1, *np.shape(z)[2:]), axis=0).max())
    relative = report.max_deviation / size if size > 0 else 0.0
    fallback = (
        f"the closed grid has no exact C¹ interpolant ({cause}): "
        f"least squares in the C¹ space (smoothing={CLOSED_LEAST_SQUARES_SMOOTHING:g}), largest deviation "
        f"{report.max_deviation:.3g} at the points ({relative:.2g} of the data's extent); evenly spaced "
        "nodes around the closed direction interpolate exactly"
    )
    warnings.warn(fallback, ClosedGridWarning, stacklevel=_user_stacklevel())
    return spline, _replace(report, fallback="; ".join(f for f in (report.fallback, fallback) if f))


_PACKAGE = os.path.dirname(os.path.dirname(os.path.abspath(__file__))) + os.sep


def _user_stacklevel() -> int:
    """The ``stacklevel`` that makes a warning raised by a callee of the calling function point at
    the first frame outside trispline_core (the user's ``interpolate``, ``fit`` or ``TriSpline`` call,
    however many of the package's functions lie between)."""
    frame, level = sys._getframe(1), 1
    while frame is not None and os.path.abspath(frame.f_code.co_filename).startswith(_PACKAGE):
        frame, level = frame.f_back, level + 1
    return level


def _recursion(x, y, z, boundary, order, *, warn: bool) -> tuple[TriSpline, FitReport]:
    """The paper's recursion (vector values: the same recursion for each component)."""
    start = time.perf_counter()
    if z.ndim == 2:
        order, used, sx, sy, sxy, finite, stats = fit_recursion(x, y, z, boundary=boundary, order=order)
        stats = [stats]
    else:
        dims = z.shape[2]
        fits = [
            fit_recursion(
                x, y, np.ascontiguousarray(z[..., r]), boundary=_component_boundary(boundary, r, dims), order=order
            )
            for r in range(dims)
        ]
        order = fits[0][0]
        used = {key: np.stack([f[1][key] for f in fits], axis=-1) for key in fits[0][1]}
        sx, sy, sxy = (np.stack([f[a] for f in fits], axis=-1) for a in (2, 3, 4))
        finite = all(f[5] for f in fits)
        stats = [f[6] for f in fits]
    if not finite:  # the kernels saw a non-finite parameter (a NaN or inf z makes one too)
        check_fitted(x, y, z, sx, sy, sxy)
    spline = TriSpline._trusted(x, y, z, sx, sy, sxy)
    seconds = time.perf_counter() - start
    overshoot = 0.0
    stacklevel = _user_stacklevel() if warn else 0
    for part, rows in zip(spline._parts, stats):  # the march's row statistics spare a pass
        if warn:
            overshoot = max(overshoot, _ringing.warn_if_ringing(x, y, *part, stats=rows, stacklevel=stacklevel))
        else:
            overshoot = max(overshoot, _ringing.overshoot(x, y, *part, stats=rows))
    report = FitReport(
        method="recursion",
        solver="recursion",
        why="the paper's recursion",
        fallback="",
        smoothing=0.0,
        smoothing_by="none",
        gcv=float("nan"),
        residuals=np.zeros(z.shape),
        rms=0.0,
        max_deviation=0.0,
        overshoot=overshoot,
        voids=0,
        iterations=0,
        residual_norm=0.0,
        tol=0.0,
        free=0,
        seconds=seconds,
        order=order,
        boundary=used,
        slopes={},
        seam_angles={},
    )
    return spline, report


def _component_boundary(boundary, r: int, dims: int):
    """The recursion's ``boundary`` for component ``r`` of vector values: mapping values and
    callable results carry a trailing axis of length ``dims``."""
    if isinstance(boundary, str) or boundary is None:
        return boundary
    if callable(boundary):

        def pick(X, Y):
            out = boundary(X, Y)
            try:
                parts = [np.asarray(a, dtype=float) for a in out]
            except (TypeError, ValueError):
                parts = []
            shape = np.shape(X) + (dims,)
            if len(parts) != 3 or any(p.shape != shape for p in parts):
                raise ValueError(
                    f"for vector values the `boundary` callable must return (fx, fy, fxy), each of "
                    f"shape {shape} (the points' shape plus {dims} components)"
                )
            return tuple(p[..., r] for p in parts)

        return pick
    try:
        return {key: np.asarray(value, dtype=float)[..., r] for key, value in boundary.items()}
    except (AttributeError, TypeError, IndexError):
        raise ValueError(
            f"for vector values each `boundary` array needs a last axis of length {dims}, "
            "e.g. sx_bottom of shape (m+1, d)"
        ) from None


def _global(
    x, y, z, smoothing, weights, slopes, periodic, solver, tol, *, why: str = "", fallback: str = ""
) -> tuple[TriSpline, FitReport]:
    """The global method or smoothing through the decision table of :mod:`.solvers`."""
    infinite = _is_infinite(smoothing)
    problem = make_problem(
        x,
        y,
        z,
        smoothing=1.0 if infinite else smoothing,
        weights=weights,
        slopes=slopes,
        periodic=periodic,
        solver=solver,
        tol=tol,
    )
    if infinite:  # λ = ∞: the limit of every smoothing, validated like any λ > 0
        from dataclasses import replace

        problem = replace(problem, smoothing=float("inf"))
    sol = solve(problem)
    check_fitted(x, y, sol.z, sol.sx, sol.sy, sol.sxy)
    spline = TriSpline._trusted(x, y, sol.z, sol.sx, sol.sy, sol.sxy, problem.periodic)
    data = problem.data
    residuals = data - sol.z
    has_data = np.isfinite(data) if data.ndim == 2 else np.isfinite(data).all(axis=2)
    if problem.weights is not None:
        has_data &= problem.weights > 0
    r = residuals if data.ndim == 2 else np.sqrt(np.sum(residuals**2, axis=2))
    r = np.abs(r[has_data])
    overshoot = max(
        _ringing.overshoot(x, y, *part, data=data if data.ndim == 2 else data[..., c])
        for c, part in enumerate(spline._parts)
    )
    smoothing_value = 0.0 if sol.smoothing is None else float(sol.smoothing)
    smoothing_by = "none" if problem.interpolates else "gcv" if problem.smoothing == "auto" else "given"
    info = sol.info
    boundary = dict(
        sx_bottom=sol.sx[:, 0].copy(),
        sxy_bottom=sol.sxy[:, 0].copy(),
        sy_left=sol.sy[0, :].copy(),
        sxy_left=sol.sxy[0, :].copy(),
    )
    report = FitReport(
        method="global" if problem.interpolates else "smoothing",
        solver=info.solver,
        why="; ".join(w for w in (why, sol.why) if w),
        fallback="; ".join(f for f in (fallback, sol.fallback) if f),
        smoothing=smoothing_value,
        smoothing_by=smoothing_by,
        gcv=float("nan") if sol.gcv is None else float(sol.gcv),
        residuals=residuals,
        rms=float(np.sqrt(np.mean(r**2))) if r.size else 0.0,
        max_deviation=float(r.max()) if r.size else 0.0,
        overshoot=overshoot,
        voids=problem.voids,
        iterations=int(info.iterations),
        residual_norm=float(info.residual),
        tol=float(info.tol),
        free=int(info.free),
        seconds=float(info.seconds),
        order="",
        boundary=boundary,
        slopes=sol.slopes,
        seam_angles=seam_angles(spline, slopes),
    )
    return spline, report


def _is_infinite(smoothing) -> bool:
    """True for ``smoothing = +inf`` (a float or numpy float): the weighted least-squares quadratic."""
    return (
        isinstance(smoothing, (float, np.floating)) and not isinstance(smoothing, bool) and bool(np.isposinf(smoothing))
    )


# --------------------------------------------------------------------------- smooth


@one_blas_thread
def smooth(
    x: ArrayLike,
    y: ArrayLike,
    z: ArrayLike,
    *,
    smoothing: Smoothing = "auto",
    weights: Weights = None,
    knots: Knots = None,
    slopes: Slopes = None,
    periodic: Periodic = None,
    curvature: float = 0.0,
    solver: str = "auto",
    tol: float | None = None,
) -> tuple[TriSpline, FitReport]:
    """C¹ piecewise-cubic smoothing spline of gridded data: least squares plus λ·energy.

    Minimises, over the paper's C¹ space on the grid,

        J(S) = Σ w_ij (S(x_i, y_j) − z_ij)² + λ E(S)

    with E the energy of :func:`interpolate` measured in grid units (the mean cell is the
    unit square) and the weights normalised to mean 1, so λ is a pure number: scaling x, y,
    z or the weights changes nothing but the scale.

    Parameters
    ----------
    x, y, z : array_like
        As for :func:`interpolate`; NaN in ``z`` (or masked entries of ``numpy.ma`` input)
        marks a void: weight 0 there, and the surface fills it smoothly.
    smoothing : float >= 0, inf or 'auto', optional
        λ, or ``'auto'`` (default): λ by generalised cross-validation on the data.  λ = 0
        is the interpolant (no voids then).  As λ grows the fit tends to the weighted
        least-squares quadratic of the data (the energy vanishes exactly on quadratics), which
        ``smoothing=float('inf')`` gives exactly (on the data grid; not with ``slopes``); any
        finite λ up to 1e30 is solved in the usual time (the quadratics are split off exactly).
    weights : (m+1, n+1) array_like, optional
        Node weights >= 0 of the data term (None: all 1); one per node for vector data.
    knots : None, int or (X, Y), optional
        The spline's own grid.  None (default): the data grid.  ``(X, Y)``: evenly spaced
        knots covering the data, coarser or finer than the data grid: the fit is then least
        squares at the data nodes plus λ·energy on that grid (:mod:`trispline_core.fitting.
        least_squares`), with the same exact C¹ patches, so the CAD side is unchanged; cells
        without data are filled by the energy.  An integer ``r``: the data grid refined ``r``
        times per cell (``r = 2`` halves the step), for accuracy beyond the data's step with λ
        by GCV (the third-order space on a finer grid approaches the energy's own minimiser).
        The data grid itself gives exactly the fit without ``knots``.
    slopes, periodic : optional
        As for :func:`interpolate` (slopes met exactly, closed directions C¹ across the seam).
    curvature : float >= 0, optional
        Weight of the curvature (thin-plate) energy ``∫∫ Sxx² + 2 Sxy² + Syy²`` beside E, in grid
        units of the spline grid (default 0: E alone, which vanishes on quadratics, so smoothing
        reproduces them; with curvature > 0 only planes are reproduced).  With a refined spline
        grid on measured terrain it predicts between the data better (``knots=3, curvature=6``:
        ``benchmarks/bench_compact.py`` measures the DEM hold-out); needs evenly spaced knots.
    solver : {'auto', 'direct', 'local'}, optional
        ``'local'`` smooths evenly spaced grids over the locally supported basis of
        :mod:`trispline_core.fitting.local_basis` (matrix-free, any size); ``'direct'`` takes
        every option within its size limit (:mod:`trispline_core.fitting.solvers`).
    tol : float, optional
        Relative residual at which the local solver's conjugate gradients stop (1e-8).

    Returns
    -------
    spline : TriSpline
    report : FitReport
        ``report.smoothing`` is the λ used, ``report.residuals`` the data less the fit.

    Examples
    --------
    >>> import numpy as np
    >>> from trispline_core import smooth
    >>> x = y = np.linspace(0, 1, 33)
    >>> z = np.sin(3 * x)[:, None] * np.cos(2 * y)[None, :]
    >>> noisy = z + 0.01 * np.random.default_rng(0).standard_normal(z.shape)
    >>> s, report = smooth(x, y, noisy)
    >>> report.smoothing_by, bool(np.abs(s.grid(x, y) - z).max() < 0.02)
    ('gcv', True)
    """
    if smoothing is None:
        raise ValueError(
            "smooth() needs `smoothing`: a λ >= 0 or 'auto' (GCV); to pass through every node, use interpolate(x, y, z)"
        )
    x, y, z = _axes_and_values(x, y, z, "allow")
    grid = resolve_knots(knots, x, y)
    own_grid = grid is not None and not (np.array_equal(grid[0], x) and np.array_equal(grid[1], y))
    curvature = _check_curvature(curvature)
    if curvature and not own_grid and not (is_uniform(x) and is_uniform(y)):
        raise ValueError(
            "`curvature` needs evenly spaced knots: the data grid here is uneven; give knots=(X, Y) "
            "evenly spaced, or curvature=0"
        )
    if own_grid or curvature or _fills_voids(z, weights, slopes, periodic, solver, smoothing, x, y):
        for name, value in (("slopes", slopes), ("periodic", periodic)):
            if value is not None:
                raise ValueError(
                    f"`{name}` needs the data grid as the spline grid (knots=None); a spline grid of "
                    "its own takes neither slopes nor closed directions"
                )
        smoothing = check_smoothing(smoothing)
        w = check_weights(weights, z, smoothing if smoothing != 0 else 1.0)
        if not own_grid:
            why = (
                "least squares on the data grid with the curvature energy"
                if curvature
                else "voids on evenly spaced nodes: the curvature energy fills them (least squares on the data grid)"
            )
            return _least_squares_grid(
                x, y, z, w, (x, y), smoothing, solver, tol, why=why, refinement=1, curvature=curvature
            )
        refinement = knots if isinstance(knots, (int, np.integer)) and not isinstance(knots, bool) else None
        return _least_squares_grid(
            x,
            y,
            z,
            w,
            grid,
            smoothing,
            solver,
            tol,
            why="a spline grid of its own (knots=)",
            refinement=refinement,
            curvature=curvature,
        )
    return _global(x, y, z, smoothing, weights, slopes, periodic, solver, tol)


def _check_curvature(value) -> float:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise TypeError(
            f"`curvature` must be a number >= 0 (the weight of the curvature energy), got {type(value).__name__}"
        )
    value = float(value)
    if not (np.isfinite(value) and value >= 0):
        raise ValueError(
            f"`curvature` must be a finite number >= 0 (the weight of the curvature energy), got {value!r}"
        )
    return value


def _fills_voids(z, weights, slopes, periodic, solver, smoothing, x, y) -> bool:
    """Smoothing on evenly spaced nodes with voids (NaN or zero weights) and nothing the data-grid
    solvers alone take: the least-squares engine, whose curvature term fills wide voids."""
    if slopes is not None or periodic is not None or solver not in ("auto", "direct", "iterative"):
        return False
    if smoothing is None or (not isinstance(smoothing, str) and smoothing == 0):
        return False
    if not (is_uniform(x) and is_uniform(y)) or min(len(x), len(y)) < 3:
        return False
    bad = ~np.isfinite(z)
    if (bad.any(axis=2) if bad.ndim == 3 else bad).any():
        return True
    return weights is not None and not np.all(np.asarray(weights, dtype=float) > 0)


def _points_of_grid(x, y, z, w):
    """The data grid as points: flat coordinates, values (N, d), weights (voids at 0)."""
    X, Y = np.meshgrid(x, y, indexing="ij")
    zz = z.reshape(X.size, -1)
    ww = np.ones(X.size) if w is None else w.ravel().copy()
    bad = ~np.isfinite(zz).all(axis=1)
    ww[bad] = 0.0
    zz = np.where(np.isfinite(zz), zz, 0.0)
    return X.ravel(), Y.ravel(), zz, ww


def _least_squares_grid(x, y, z, w, grid, smoothing, solver, tol, *, why, refinement=None, curvature=0.0):
    """:func:`_least_squares` of gridded data; on evenly spaced data refined ``refinement`` times
    (1: the data grid itself), ``smoothing='auto'`` takes λ from the Fourier model of GCV
    (:func:`.smoothing.gcv_lambda`, a few FFTs) instead of probing the fit."""
    xp, yp, zp, wp = _points_of_grid(x, y, z, w)
    model = refill = None
    if smoothing == "auto" and refinement is not None and is_uniform(x) and is_uniform(y):

        def model(fill=None):
            return _model_lambda(x, y, z, wp.reshape(z.shape[:2]), refinement, grid, curvature, fill)

        refill = model

    return _least_squares(
        grid[0],
        grid[1],
        xp,
        yp,
        zp,
        wp,
        smoothing,
        solver,
        tol,
        why=why,
        values_shape=z.shape,
        gcv_model=model,
        gcv_refill=refill,
        curvature=curvature,
    )


def _model_lambda(x, y, z, w, r: int, grid, curvature: float = 0.0, fill=None) -> tuple[float, float]:
    """λ (for the weights of :func:`_least_squares`) and score of the Fourier GCV model on data
    ``z`` with node weights ``w``, the spline grid being the data grid refined ``r`` times.

    The model needs a value at every node.  The voids (``w = 0``) take the value of ``fill``
    there (a spline fitted at a first λ, see :func:`solve_on_knots`), or, without it, their
    nearest node's.  The nearest node's value is a step the model takes for noise or for detail
    (λ five times too large on 5 % random voids of the DEM, 3.29 m RMS in the voids against
    3.04 m at the refilled λ; ``benchmarks/bench_compact.py --voids``); the spline's is smooth.
    """
    m, n = len(x) - 1, len(y) - 1
    N = (m + 1) * (n + 1)
    u, v = np.arange(m + 1.0), np.arange(n + 1.0)
    comps = [z] if z.ndim == 2 else [z[..., c] for c in range(z.shape[2])]
    filled = None if fill is None else fill.grid(x, y)
    if filled is not None and filled.ndim == 2:
        filled = filled[..., None]
    parts = []
    for c, f in enumerate(comps):
        d = np.where(w > 0, f, 0.0)
        z0 = quadratic_part(u, v, d, w)[:N].reshape(m + 1, n + 1)
        if filled is None:
            parts.append(_filled(np.where(w > 0, d - z0, 0.0), w))
        else:
            parts.append(np.where(w > 0, d, filled[..., c]) - z0)
    lam, score, _ = gcv_lambda(
        parts[0] if len(parts) == 1 else np.stack(parts, axis=-1), refinement=r, curvature=curvature
    )
    # the model weighs each data node r²; _least_squares weighs it (spline nodes) / (weighted points)
    nodes = len(grid[0]) * len(grid[1])
    return lam * nodes / (np.count_nonzero(w) * r * r), score


def solve_on_knots(
    X, Y, term: DataTerm | None, points, smoothing, solver, tol, gcv_model=None, curvature: float = 0.0, gcv_refill=None
):
    """``(spline, λ, gcv score, SolverInfo)`` of the least-squares fit on knots ``X × Y``.

    Evenly spaced knots solve ``term`` (a :class:`.data_term.DataTerm`, weights normalised to
    sum to the spline's nodes); unevenly spaced ones the KKT system of ``points = (xp, yp, zp, wn)``
    (:mod:`.uneven_knots`).  ``smoothing='auto'``: λ from ``gcv_model()`` when given, else by GCV
    of the fit itself; with voids among the points and ``gcv_refill`` given, λ is then
    ``gcv_refill(spline)``, the model again on the data filled by the fit at the first λ.
    """
    if solver not in ("auto", "direct", "iterative"):
        raise ValueError(
            f"a spline grid of its own is solved with solver='auto', 'direct' or 'iterative', got solver={solver!r}"
        )
    gcv = float("nan")
    tol = TOL if tol is None else tol
    note = ""
    if term is not None:
        auto = smoothing == "auto"
        with shared_energy():  # the solves below share one energy matrix
            if auto and gcv_model:
                lam, gcv = gcv_model()
            elif auto:
                lam, gcv = gcv_least_squares(term, solver=solver, tol=tol, curvature=curvature)
            else:
                lam = float(smoothing)
            refill = auto and gcv_refill is not None and points is not None and bool(np.any(points[3] <= 0))
            floor = 0.0  # after a solve that did not converge: the λ to try next, at least
            for attempt in range(LS_AUTO_RAISES + 1 if auto else 1):
                # 'auto': half of MAXITER at GCV's λ, the other half shared by the raised ones
                maxiter = LS_MAXITER if not auto else LS_MAXITER // (2 if attempt == 0 else 2 * LS_AUTO_RAISES)
                try:
                    if refill:
                        # voids: the model once more, on the data with the voids filled by the fit at its first λ
                        first = solve_least_squares(
                            term, lam, solver=solver, tol=tol, curvature=curvature, maxiter=maxiter
                        )
                        lam, gcv = gcv_refill(
                            TriSpline._trusted(first.x, first.y, first.z, first.sx, first.sy, first.sxy)
                        )
                        lam = max(lam, floor)
                    in_voids = VOID_CURVATURE
                    if points is not None and np.isfinite(lam) and term.void_cells().any():
                        in_voids, note = void_curvature_by_cv(term, points, lam, solver, tol, curvature, maxiter)
                    sol = solve_least_squares(
                        term, lam, solver=solver, tol=tol, void_curvature=in_voids, curvature=curvature, maxiter=maxiter
                    )
                    break
                except ConvergenceError:
                    if not auto or attempt == LS_AUTO_RAISES:
                        raise
                    lam = floor = 10.0 * lam  # GCV's flat bottom (interpolation) converges slowly
            if attempt:
                raised = f"λ raised tenfold {attempt} time{'s' if attempt > 1 else ''}: CG did not converge at GCV's λ"
                note = f"{note}; {raised}" if note else raised
    else:
        xp, yp, zp, wn = points
        nodes = len(X) * len(Y)
        if solver == "iterative":
            raise ValueError("unevenly spaced knots are solved directly: give solver='auto' or 'direct'")
        if nodes > DIRECT_SMOOTHING_MAX_NODES:
            raise ValueError(
                f"unevenly spaced knots are solved by the direct KKT system, limited to "
                f"{DIRECT_SMOOTHING_MAX_NODES} nodes; these have {nodes}: use fewer knots, or evenly "
                "spaced ones (no size limit)"
            )
        system = UnevenSystem(X, Y, xp, yp, zp, wn, _point_quadratic(xp, yp, zp, wn, X, Y))
        if smoothing == "auto":
            lam, gcv = gcv_uneven(system)
        else:
            lam = float(smoothing)
            if lam <= 0:
                raise ValueError("unevenly spaced knots need smoothing > 0 (λ fills the cells without data)")
        sol = solve_uneven(system, lam)
    check_fitted(sol.x, sol.y, sol.z, sol.sx, sol.sy, sol.sxy)
    return TriSpline._trusted(sol.x, sol.y, sol.z, sol.sx, sol.sy, sol.sxy), lam, gcv, sol.info, note


#: Blocks of data held out to choose the curvature term of the voids, at most this many.
CV_BLOCKS = 3
#: ``smoothing='auto'`` on a spline grid of its own: when the iterative solve at GCV's λ does not
#: converge within half of :data:`.least_squares.MAXITER` iterations, λ is raised tenfold, at most
#: LS_AUTO_RAISES times, each try with an equal share of the other half (so the iterations in
#: all stay within MAXITER).  GCV's λ at the bottom of its range means interpolation, which
#: converges slowest: on the DEM's hold-out with ``knots=3, curvature=5``, λ = 1e-6 did not
#: converge in 3 000 iterations, while 1e-4 takes about 550 and predicts the held-out nodes the
#: same to 1e-4 relative.
LS_AUTO_RAISES = 2


def void_curvature_by_cv(
    term: DataTerm, points, lam: float, solver: str, tol, curvature: float = 0.0, maxiter: int = LS_MAXITER
) -> tuple[float, str]:
    """The weight of the curvature term in the voids (0 or :data:`.least_squares.VOID_CURVATURE`)
    that predicts held-out data best: up to :data:`CV_BLOCKS` blocks of the size of the largest
    void (at most a quarter of the grid per axis), where the data are complete, are held out, each
    weight fitted to the rest, and the RMS at the held-out points compared.  The third-derivative
    energy alone continues smooth data across a void almost exactly; the curvature term fills
    rough data (terrain) far better (``benchmarks/bench_compact.py --voids``): the data say which.
    Returns ``(weight, a note for the report)``."""
    from scipy.ndimage import find_objects, label

    grid = term.grid
    voids = term.void_cells()
    labels, count = label(voids)
    boxes = find_objects(labels)
    sizes = [(b[0].stop - b[0].start) * (b[1].stop - b[1].start) for b in boxes]
    big = boxes[int(np.argmax(sizes))]
    bi = min(big[0].stop - big[0].start + 2, max(1, grid.m // 4))
    bj = min(big[1].stop - big[1].start + 2, max(1, grid.n // 4))
    if bi < 3 or bj < 3:
        return VOID_CURVATURE, ""
    covered = term.cells > 0
    taken = np.zeros_like(covered)
    rng = np.random.default_rng(0)
    blocks = []
    for _ in range(400):
        i0 = int(rng.integers(1, max(2, grid.m - bi)))
        j0 = int(rng.integers(1, max(2, grid.n - bj)))
        window = (slice(max(0, i0 - 1), i0 + bi + 1), slice(max(0, j0 - 1), j0 + bj + 1))
        if covered[window].all() and not taken[window].any():
            taken[window] = True
            blocks.append((i0, j0))
            if len(blocks) == CV_BLOCKS:
                break
    if not blocks:
        return VOID_CURVATURE, ""
    xp, yp, zp, wn = points
    u, v = (xp - grid.x0) / grid.h, (yp - grid.y0) / grid.k
    held = np.zeros(xp.shape, bool)
    for i0, j0 in blocks:
        held |= (u > i0) & (u < i0 + bi) & (v > j0) & (v < j0 + bj)
    held &= wn > 0
    if held.sum() < 6:
        return VOID_CURVATURE, ""
    train = DataTerm(grid, zp.shape[1]).add(xp, yp, zp, np.where(held, 0.0, wn))
    errors = {}
    for weight in (0.0, VOID_CURVATURE):
        fit = solve_least_squares(
            train,
            lam,
            solver=solver,
            tol=TOL if tol is None else tol,
            void_curvature=weight,
            curvature=curvature,
            maxiter=maxiter,
        )
        s = TriSpline._trusted(fit.x, fit.y, fit.z, fit.sx, fit.sy, fit.sxy)
        pred = s(xp[held], yp[held], extrapolate=True).reshape(int(held.sum()), -1)
        errors[weight] = float(np.sqrt(np.mean(np.sum((pred - zp[held]) ** 2, axis=1))))
    best = min(errors, key=errors.get)
    note = (
        f"curvature in the voids {best:g} (held-out blocks of {bi}×{bj} cells: RMS {errors[VOID_CURVATURE]:.3g} "
        f"with it, {errors[0.0]:.3g} without)"
    )
    return best, note


def least_squares_report(
    spline, lam, gcv, info, *, smoothing, why, fallback, residuals, rms, max_deviation, voids, data_range, start
) -> FitReport:
    """The :class:`FitReport` of a least-squares fit on a spline grid; ``data_range`` (lo, hi) per
    component (rows) of the data for the overshoot."""
    over = 0.0
    for c, part in enumerate(spline._parts):
        lo, hi = data_range[c]
        over = max(over, _ringing.overshoot(spline.x, spline.y, *part, data=np.array([lo, hi])))
    sx, sy, sxy = spline.sx, spline.sy, spline.sxy
    return FitReport(
        method="smoothing",
        solver=info.solver,
        why=why,
        fallback=fallback,
        smoothing=float(lam),
        smoothing_by="gcv" if smoothing == "auto" else "given",
        gcv=float(gcv),
        residuals=residuals,
        rms=float(rms),
        max_deviation=float(max_deviation),
        overshoot=over,
        voids=int(voids),
        iterations=int(info.iterations),
        residual_norm=float(info.residual),
        tol=float(info.tol),
        free=int(info.free),
        seconds=time.perf_counter() - start,
        order="",
        boundary=dict(
            sx_bottom=sx[:, 0].copy(), sxy_bottom=sxy[:, 0].copy(), sy_left=sy[0, :].copy(), sxy_left=sxy[0, :].copy()
        ),
        slopes={},
        seam_angles={},
    )


def _least_squares(
    X,
    Y,
    xp,
    yp,
    zp,
    wp,
    smoothing,
    solver,
    tol,
    *,
    why: str,
    values_shape,
    fallback: str = "",
    gcv_model=None,
    curvature: float = 0.0,
    gcv_refill=None,
) -> tuple[TriSpline, FitReport]:
    """The least-squares fit on the spline grid ``X × Y`` to points ``(xp, yp)`` in memory with
    values ``zp`` (N, d) and weights ``wp`` (0 at voids); ``values_shape`` the data's shape (for the
    residuals' shape and the vector/scalar value shape)."""
    start = time.perf_counter()
    dims = zp.shape[1]
    nodes = len(X) * len(Y)
    wsum = float(wp.sum())
    if not wsum > 0:
        raise ValueError("no data carry weight (every value is a void or has weight 0)")
    wn = wp * (nodes / wsum)  # Σ w = the spline's nodes: λ weighs as on the data grid
    term = None
    if is_uniform_axis(X) and is_uniform_axis(Y):
        term = DataTerm(SplineGrid.from_axes(X, Y), dims).add(xp, yp, zp, wn)
    spline, lam, gcv, info, note = solve_on_knots(
        X, Y, term, (xp, yp, zp, wn), smoothing, solver, tol, gcv_model, curvature, gcv_refill
    )
    why = f"{why}; {note}" if note else why
    fitted = spline(xp, yp, extrapolate=True)
    res = zp - (fitted if fitted.ndim == 2 else fitted[:, None])
    keep = wp > 0
    length = np.sqrt(np.sum(res**2, axis=1))[keep]
    residuals = np.where(keep[:, None], res, np.nan).reshape(values_shape)
    kept = zp[keep]
    data_range = np.stack([kept.min(axis=0), kept.max(axis=0)], axis=1)
    return spline, least_squares_report(
        spline,
        lam,
        gcv,
        info,
        smoothing=smoothing,
        why=why,
        fallback=fallback,
        residuals=residuals,
        rms=np.sqrt(np.mean(length**2)) if length.size else 0.0,
        max_deviation=length.max() if length.size else 0.0,
        voids=np.count_nonzero(~keep),
        data_range=data_range,
        start=start,
    )


# --------------------------------------------------------------------------- fit: the policy


@one_blas_thread
def fit(
    x: ArrayLike,
    y: ArrayLike,
    z: ArrayLike,
    *,
    method: str = "auto",
    smoothing: Smoothing = None,
    weights: Weights = None,
    boundary: Boundary = "auto",
    order: str | None = None,
    slopes: Slopes = None,
    periodic: Periodic = None,
    solver: str = "auto",
    tol: float | None = None,
) -> tuple[TriSpline, FitReport]:
    """The spline for gridded data of any kind: interpolate what is smooth, smooth what is measured.

    The policy of the command line's ``--method`` (``trispline build``), for data whose kind
    is not known in advance:

    * ``method='auto'`` (default) with no ``smoothing``: the paper's recursion, kept bit for
      bit when its surface stays within :data:`~trispline_core.RINGING_THRESHOLD` of the data
      range; when it rings (measured, noisy or under-resolved data), :func:`smooth` with
      ``smoothing='auto'`` instead; with voids (NaN), :func:`smooth` directly; with an option
      only the global method takes (``slopes``, ``periodic``), :func:`interpolate` with
      ``method='global'``.
    * ``method='recursion'``: :func:`interpolate` by the recursion (it warns when it rings).
    * ``method='global'``: :func:`interpolate` with ``method='global'``, or :func:`smooth`
      when ``smoothing`` is given.
    * ``smoothing`` given (with ``'auto'`` or ``'global'``): :func:`smooth`.

    Parameters are those of :func:`interpolate` and :func:`smooth`.  The report's ``why`` and
    ``fallback`` say which way was taken.

    Examples
    --------
    >>> import numpy as np
    >>> from trispline_core import fit
    >>> x = y = np.linspace(0, 1, 17)
    >>> smooth_data = np.add.outer(np.sin(x), np.cos(y))
    >>> fit(x, y, smooth_data)[1].method
    'recursion'
    >>> noisy = smooth_data + 0.05 * np.random.default_rng(1).standard_normal(smooth_data.shape)
    >>> fit(x, y, noisy)[1].method
    'smoothing'
    """
    method = check_choice(method, "method", FIT_METHODS)
    given = dict(weights=weights, slopes=slopes, periodic=periodic, solver=solver, tol=tol)
    if smoothing is not None or weights is not None:
        if method == "recursion":
            name = "smoothing" if smoothing is not None else "weights"
            raise ValueError(f"`{name}` needs method='global' or 'auto'; the recursion interpolates")
        _reject_recursion_options(boundary, order)
        spline, report = smooth(
            x,
            y,
            z,
            smoothing="auto" if smoothing is None else smoothing,
            weights=weights,
            slopes=slopes,
            periodic=periodic,
            solver=solver,
            tol=tol,
        )
        return spline, _replace(report, why=f"method={method!r} with smoothing; {report.why}".rstrip("; "))
    voids = _count_voids(z)
    if voids and method != "auto":
        what, fix = (
            ("the recursion needs every node", "method='auto' or smooth(x, y, z)")
            if method == "recursion"
            else ("method='global' without smoothing interpolates every node", "smoothing='auto' (or a λ)")
        )
        raise ValueError(f"the grid has {voids:,} void{'s' * (voids > 1)} (NaN) and {what}; use {fix} to fill them")
    if method == "recursion":
        return interpolate(x, y, z, method="recursion", boundary=boundary, order=order, **_only_given(given))
    if method == "global":
        _reject_recursion_options(boundary, order)
        return interpolate(x, y, z, method="global", slopes=slopes, periodic=periodic, solver=solver, tol=tol)
    if voids:
        _reject_recursion_options(boundary, order)
        spline, report = smooth(x, y, z, slopes=slopes, periodic=periodic, solver=solver, tol=tol)
        why = f"method='auto': {voids:,} void{'s' * (voids > 1)} to fill"
        return spline, _replace(report, why=f"{why}; {report.why}".rstrip("; "))
    if slopes is not None or periodic is not None or solver != "auto" or tol is not None:
        _reject_recursion_options(boundary, order)
        return interpolate(x, y, z, method="global", slopes=slopes, periodic=periodic, solver=solver, tol=tol)
    x, y, z = _axes_and_values(x, y, z, _VOIDS_NEED_SMOOTHING)
    spline, report = _recursion(x, y, z, boundary, order, warn=False)
    if report.overshoot <= _ringing.RINGING_THRESHOLD:
        return spline, _replace(report, why="method='auto': the recursion stays in the data's range")
    ringing = report.overshoot
    try:
        spline, smoothed = smooth(x, y, z)
        return spline, _replace(
            smoothed,
            why=f"method='auto': the recursion rang; {smoothed.why}".rstrip("; "),
            fallback=f"the recursion overshot the data range by {ringing:.1%}",
        )
    except ValueError as exc:
        raise ValueError(
            f"the recursion's surface overshoots the data range by {ringing:.1%} (it rings), and the "
            f"fallback smooth(x, y, z) failed: {exc}; pass method='recursion' to keep the ringing "
            "surface"
        ) from exc


def _only_given(options: dict) -> dict:
    """The global-method options that were actually given (so that the recursion names them)."""
    out = {k: v for k, v in options.items() if v is not None and k != "weights"}
    if out.get("solver") == "auto":
        del out["solver"]
    return out


def _reject_recursion_options(boundary, order) -> None:
    if order is not None or not (isinstance(boundary, str) and boundary == "auto"):
        raise ValueError(
            "`boundary` and `order` belong to the recursion; the global method and smoothing choose "
            "all slopes themselves (prescribe side derivatives with `slopes=` instead)"
        )


def _count_voids(z) -> int:
    """NaN nodes of ``z`` as given (0 for what is no float array: the validation then names the problem)."""
    try:
        arr = np.ma.filled(np.ma.asarray(z, dtype=float), np.nan) if np.ma.isMaskedArray(z) else np.asarray(z)
    except (TypeError, ValueError):  # ragged, or no numbers
        return 0
    if arr.dtype.kind not in "fc":
        return 0
    bad = np.isnan(arr)
    return int((bad.any(axis=2) if bad.ndim == 3 else bad).sum())


def _replace(report: FitReport, **changes) -> FitReport:
    from dataclasses import replace

    return replace(report, **changes)


def _point_quadratic(xp, yp, zp, wp, X, Y):
    """The ``quadratic`` callable of :class:`.uneven_knots.UnevenSystem`: the weighted least-squares
    quadratic of the points, as node parameters in grid units and values at the points."""
    m, n = len(X) - 1, len(Y) - 1
    h, k = (X[-1] - X[0]) / m, (Y[-1] - Y[0]) / n

    def basis(u, v):
        uu, vv = 2 * u / m - 1, 2 * v / n - 1
        return np.stack([np.ones_like(uu), uu, vv, uu * uu, uu * vv, vv * vv], axis=-1)

    ug, vg = (xp - X[0]) / h, (yp - Y[0]) / k
    Bp = basis(ug, vg)
    sw = np.sqrt(wp)
    keep = wp > 0
    Bw = Bp[keep] * sw[keep, None]
    sv = np.linalg.svd(Bw, compute_uv=False)
    if keep.sum() < 6 or sv[-1] <= 1e-10 * sv[0]:
        raise ValueError(
            "the data do not determine a quadratic (fewer than 6 points with weight > 0, or all on a "
            "line or a conic): give points that spread over the area in both directions"
        )
    a = np.linalg.lstsq(Bw, zp[keep] * sw[keep, None], rcond=None)[0]  # (6, d)

    def quadratic(xg, yg, ugp, vgp):
        U, V = np.meshgrid(xg, yg, indexing="ij")
        Bn = basis(U, V)
        uu, vv = 2 * U / m - 1, 2 * V / n - 1
        z0 = Bn @ a
        su0 = (a[1] + 2 * a[3] * uu[..., None] + a[4] * vv[..., None]) * (2.0 / m)
        sv0 = (a[2] + a[4] * uu[..., None] + 2 * a[5] * vv[..., None]) * (2.0 / n)
        return z0, su0, sv0, Bp @ a

    return quadratic


# --------------------------------------------------------------------------- approximate

#: λ of :func:`approximate` (grid units of the spline grid): small, so that the fit is the
#: least-squares one where there are data and the energy only fills cells without any.
APPROXIMATE_SMOOTHING = 1e-6
#: λ of :func:`approximate` and :func:`~trispline_core.approximate_scattered` by default on spline
#: grids where the data leave a gap of 3 × 3 cells or more (:func:`.knots.has_wide_gap`).  At 1e-6
#: the fit next to a gap follows the data so closely that its slopes there are the data's noise,
#: and the energy carries them across: a 40 × 40 block of the DEM at RMS 1 % filled at 302 m RMS,
#: from −514 m to 1072 m (data 236–1076 m), so that ``make_part`` refused its own base; at 1e-3,
#: 51 m within 244–1072 m, one more spline cell per axis; a disc without points among 50 000 of
#: the DEM's, 910 m from −1056 m to 1154 m against 115 m within 248–1070 m.  Where 1e-3 misses the
#: tolerance, 1e-6 everywhere (and the report's why says so).
APPROXIMATE_VOID_SMOOTHING = 1e-3


def _check_tolerance(value, name: str) -> float | None:
    if value is None:
        return None
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise TypeError(f"`{name}` must be a number > 0 (a deviation in the units of z), got {type(value).__name__}")
    value = float(value)
    if not (np.isfinite(value) and value > 0):
        raise ValueError(f"`{name}` must be a finite number > 0 (a deviation in the units of z), got {value!r}")
    return value


def _check_cells(max_cells, cells_data: tuple[int, int]) -> int:
    if max_cells is None:
        return cells_data[0] * cells_data[1]
    if isinstance(max_cells, (bool, np.bool_)) or not isinstance(max_cells, (int, np.integer)) or max_cells < 4:
        raise ValueError(f"`max_cells` must be an integer >= 4 (the most cells of the spline grid), got {max_cells!r}")
    return int(max_cells)


def _search_with_gaps(search, given: bool):
    """``search(gaps)`` of :func:`approximate` and :func:`~.scattered.approximate_scattered`: with
    the default λ, grids with wide gaps take :data:`APPROXIMATE_VOID_SMOOTHING`; where that
    misses the tolerance, :data:`APPROXIMATE_SMOOTHING` everywhere.  ``(spline, report, why)``."""
    if given:
        return search(False)
    try:
        spline, report, why = search(True)
    except ToleranceError:  # out of reach with the gaps' λ: least squares proper everywhere
        spline, report, why = search(False)
        return (
            spline,
            report,
            (
                f"{why}; λ = {APPROXIMATE_SMOOTHING:g} (the default for gaps, {APPROXIMATE_VOID_SMOOTHING:g}, "
                "does not reach the tolerance)"
            ),
        )
    if report.smoothing == APPROXIMATE_VOID_SMOOTHING:
        why = f"{why}; λ = {APPROXIMATE_VOID_SMOOTHING:g} (the default where the data leave gaps of 3×3 cells)"
    return spline, report, why


@one_blas_thread
def approximate(
    x: ArrayLike,
    y: ArrayLike,
    z: ArrayLike,
    *,
    rms: float | None = None,
    max_deviation: float | None = None,
    weights: Weights = None,
    max_cells: int | None = None,
    smoothing: float | None = None,
    solver: str = "auto",
    tol: float | None = None,
) -> tuple[TriSpline, FitReport]:
    """The C¹ spline on the coarsest evenly spaced grid that meets a tolerance at the data.

    What FITPACK's ``RectBivariateSpline(x, y, z, s=...)`` does with its knots, for the
    paper's space: the spline grid is chosen for the job, not taken from the data, so a
    part is as compact as the tolerance allows (faces, STEP bytes and boolean time all grow
    with the spline's cells, not the data's).  The fit on a candidate grid is least squares
    at the data nodes (λ = ``smoothing`` only fills cells without data); the grid grows
    until the deviation at the data meets the tolerance, then narrows to within 3 % per
    axis (:func:`trispline_core.fitting.knots.search`).

    Parameters
    ----------
    x, y, z : array_like
        As for :func:`smooth` (NaN voids allowed; vector values allowed, the deviation then
        being the length of the residual vector).
    rms : float, optional
        Largest root-mean-square deviation at the data nodes (units of z).
    max_deviation : float, optional
        Largest deviation at any data node (units of z).  Give ``rms``, ``max_deviation`` or
        both (then both hold).
    weights : (m+1, n+1) array_like, optional
        Node weights of the least squares (the tolerance is measured unweighted).
    max_cells : int, optional
        The most cells the spline grid may have (default: the data grid's).  A tolerance that
        the finest allowed grid misses raises ValueError naming the deviation it reaches.
    smoothing : float, optional
        λ of the fits (grid units of the spline grid); default :data:`APPROXIMATE_SMOOTHING`
        (1e-6), and :data:`APPROXIMATE_VOID_SMOOTHING` (1e-3) on grids where voids (NaN or zero
        weights) leave a gap of 3 × 3 cells or more, which the energy fills from the fit around.
    solver : {'auto', 'direct', 'iterative'}, optional
        The least-squares solve (:mod:`trispline_core.fitting.least_squares`).

    Returns
    -------
    spline : TriSpline
        On the chosen grid (``spline.cells``).
    report : FitReport
        ``rms`` and ``max_deviation`` at the data; ``why`` names the tolerance and the grids tried.

    Examples
    --------
    >>> import numpy as np
    >>> from trispline_core import approximate
    >>> x = np.linspace(0, 4, 81); y = np.linspace(0, 3, 61)
    >>> z = np.sin(x)[:, None] * np.cos(y)[None, :]
    >>> s, report = approximate(x, y, z, max_deviation=1e-3)
    >>> s.cells[0] < 80 and report.max_deviation <= 1e-3
    True
    """
    targets = {"rms": _check_tolerance(rms, "rms"), "max_deviation": _check_tolerance(max_deviation, "max_deviation")}
    if all(v is None for v in targets.values()):
        raise ValueError(
            "approximate() needs a tolerance: `rms` and/or `max_deviation` (deviations at the data, in the units of z)"
        )
    x, y, z = _axes_and_values(x, y, z, "allow")
    given = smoothing is not None
    smoothing = APPROXIMATE_SMOOTHING if not given else smoothing
    smoothing = check_smoothing(smoothing)
    if smoothing in (None, "auto") or smoothing <= 0:
        raise ValueError(
            f"`smoothing` of approximate() must be a λ > 0 (it fills cells without data), got {smoothing!r}"
        )
    w = check_weights(weights, z, smoothing)
    cells_data = (len(x) - 1, len(y) - 1)
    budget = _check_cells(max_cells, cells_data)
    aspect = cells_data[1] / cells_data[0]
    top_m = max(2, min(cells_data[0], int(np.sqrt(budget / aspect))))
    top_n = max(2, min(cells_data[1], int(budget // top_m)))
    xp, yp, zp, wp = _points_of_grid(x, y, z, w)

    kept = wp > 0

    def search(gaps: bool):
        def fit_on(X, Y):
            lam = smoothing
            if gaps and has_wide_gap(xp[kept], yp[kept], X, Y):
                lam = APPROXIMATE_VOID_SMOOTHING
            return _least_squares(X, Y, xp, yp, zp, wp, lam, solver, tol, why="", values_shape=z.shape)

        return coarsest_grid(fit_on, targets, box, (top_m, top_n), aspect, budget, "data", start)

    box = (x[0], x[-1], y[0], y[-1])
    start = max(2, min(8, top_m))
    spline, report, why = _search_with_gaps(search, given)
    return spline, _replace(report, why=why)
