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

from .._validation import as_axis, as_values, check_choice, check_fitted, check_scale
from ..evaluator.spline import TriSpline
from ..scheme import ringing as _ringing
from ..scheme.recursion import fit_recursion
from .problem import make_problem, seam_angles
from .report import FitReport
from .solvers import solve

__all__ = ["interpolate", "smooth", "fit", "INTERPOLATION_METHODS", "FIT_METHODS"]

#: Values of ``method`` for :func:`interpolate`.
INTERPOLATION_METHODS = ("recursion", "global", "auto")
#: Values of ``method`` for :func:`fit` (the command line's ``--method``).
FIT_METHODS = ("auto", "recursion", "global")

_VOIDS_NEED_SMOOTHING = ("NaN marks a void: interpolation needs every node; smooth(x, y, z) (smoothing='auto') "
                         "fills voids")


def _axes_and_values(x, y, z, voids: str):
    x = as_axis(x, "x")
    y = as_axis(y, "y")
    z = as_values(z, "z", (x.size, y.size), voids, trailing=True)
    check_scale(x, y, z)
    return x, y, z


# --------------------------------------------------------------------------- interpolate

def interpolate(x: ArrayLike, y: ArrayLike, z: ArrayLike, *, method: str = "recursion", boundary="auto",
                order: str | None = None, slopes=None, periodic=None, solver: str = "auto",
                tol: float | None = None) -> tuple[TriSpline, FitReport]:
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
        C¹ across the seam too (a tube, a ring).  Closed in both directions, the space
        interpolates on evenly spaced nodes only (on uneven ones :func:`smooth` with
        ``smoothing=1e-6`` fits in the least-squares sense, exactly C¹).
    solver : {'auto', 'direct', 'iterative'}, optional (global)
        See :mod:`trispline_core.fitting.solvers` (the decision table and the size limits).
    tol : float, optional (global, iterative solver)
        Relative residual at which the conjugate gradients stop (default 1e-7).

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
                raise ValueError(f"`{name}` needs method='global'; the recursion interpolates and takes its "
                                 "slopes from `boundary`")
        x, y, z = _axes_and_values(x, y, z, _VOIDS_NEED_SMOOTHING)
        if method == "recursion":
            return _recursion(x, y, z, boundary, order, warn=True)
        spline, report = _recursion(x, y, z, boundary, order, warn=False)
        if report.overshoot <= _ringing.RINGING_THRESHOLD:
            return spline, report
        why = "method='auto': the recursion rang"
        fallback = (f"the recursion's surface overshot the data range by {report.overshoot:.1%} (more than "
                    f"{_ringing.RINGING_THRESHOLD:.0%}): the global interpolant instead")
        return _global(x, y, z, None, None, None, None, "auto", None, why=why, fallback=fallback)
    for name, value in recursion_only.items():
        if value is not None:
            fix = ("prescribe side derivatives with `slopes=` instead" if name == "boundary" else
                   "leave it out (it is the recursion's marching order)")
            raise ValueError(f"`{name}` belongs to the recursion (method='recursion'); method='global' chooses "
                             f"all slopes itself (got {name}={value!r}); {fix}")
    x, y, z = _axes_and_values(x, y, z, _VOIDS_NEED_SMOOTHING)
    why = "method='auto': options only the global method takes" if method == "auto" else ""
    return _global(x, y, z, None, None, slopes, periodic, solver, tol, why=why)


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
        order, used, sx, sy, sxy = fit_recursion(x, y, z, boundary=boundary, order=order)
    else:
        dims = z.shape[2]
        fits = [fit_recursion(x, y, np.ascontiguousarray(z[..., r]), boundary=_component_boundary(boundary, r, dims),
                              order=order) for r in range(dims)]
        order = fits[0][0]
        used = {key: np.stack([f[1][key] for f in fits], axis=-1) for key in fits[0][1]}
        sx, sy, sxy = (np.stack([f[a] for f in fits], axis=-1) for a in (2, 3, 4))
    check_fitted(x, y, z, sx, sy, sxy)
    spline = TriSpline._trusted(x, y, z, sx, sy, sxy)
    seconds = time.perf_counter() - start
    overshoot = 0.0
    stacklevel = _user_stacklevel() if warn else 0
    for part in spline._parts:
        if warn:
            overshoot = max(overshoot, _ringing.warn_if_ringing(x, y, *part, stacklevel=stacklevel))
        else:
            overshoot = max(overshoot, _ringing.overshoot(x, y, *part))
    report = FitReport(method="recursion", solver="recursion", why="the paper's recursion", fallback="",
                       smoothing=0.0, smoothing_by="none", gcv=float("nan"), residuals=np.zeros(z.shape),
                       rms=0.0, max_deviation=0.0, overshoot=overshoot, voids=0, iterations=0, residual_norm=0.0,
                       tol=0.0, free=0, seconds=seconds, order=order, boundary=used, slopes={}, seam_angles={})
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
                raise ValueError(f"for vector values the `boundary` callable must return (fx, fy, fxy), each of "
                                 f"shape {shape} (the points' shape plus {dims} components)")
            return tuple(p[..., r] for p in parts)
        return pick
    try:
        return {key: np.asarray(value, dtype=float)[..., r] for key, value in boundary.items()}
    except (AttributeError, TypeError, IndexError):
        raise ValueError(f"for vector values each `boundary` array needs a last axis of length {dims}, "
                         "e.g. sx_bottom of shape (m+1, d)") from None


def _global(x, y, z, smoothing, weights, slopes, periodic, solver, tol, *, why: str = "",
            fallback: str = "") -> tuple[TriSpline, FitReport]:
    """The global method or smoothing through the decision table of :mod:`.solvers`."""
    problem = make_problem(x, y, z, smoothing=smoothing, weights=weights, slopes=slopes, periodic=periodic,
                           solver=solver, tol=tol)
    sol = solve(problem)
    check_fitted(x, y, sol.z, sol.sx, sol.sy, sol.sxy)
    spline = TriSpline._trusted(x, y, sol.z, sol.sx, sol.sy, sol.sxy, problem.periodic)
    data = problem.data
    residuals = data - sol.z
    has_data = np.isfinite(data) if data.ndim == 2 else np.isfinite(data).all(axis=2)
    if problem.weights is not None:
        has_data &= problem.weights > 0
    r = residuals if data.ndim == 2 else np.sqrt(np.sum(residuals ** 2, axis=2))
    r = np.abs(r[has_data])
    overshoot = max(_ringing.overshoot(x, y, *part, data=data if data.ndim == 2 else data[..., c])
                    for c, part in enumerate(spline._parts))
    smoothing_value = 0.0 if sol.smoothing is None else float(sol.smoothing)
    smoothing_by = ("none" if problem.interpolates else "gcv" if problem.smoothing == "auto" else "given")
    info = sol.info
    boundary = dict(sx_bottom=sol.sx[:, 0].copy(), sxy_bottom=sol.sxy[:, 0].copy(),
                    sy_left=sol.sy[0, :].copy(), sxy_left=sol.sxy[0, :].copy())
    report = FitReport(
        method="global" if problem.interpolates else "smoothing", solver=info.solver,
        why="; ".join(w for w in (why, sol.why) if w), fallback="; ".join(f for f in (fallback, sol.fallback) if f),
        smoothing=smoothing_value, smoothing_by=smoothing_by,
        gcv=float("nan") if sol.gcv is None else float(sol.gcv), residuals=residuals,
        rms=float(np.sqrt(np.mean(r ** 2))) if r.size else 0.0, max_deviation=float(r.max()) if r.size else 0.0,
        overshoot=overshoot, voids=problem.voids, iterations=int(info.iterations), residual_norm=float(info.residual),
        tol=float(info.tol), free=int(info.free), seconds=float(info.seconds), order="", boundary=boundary,
        slopes=sol.slopes, seam_angles=seam_angles(spline, slopes))
    return spline, report


# --------------------------------------------------------------------------- smooth

def smooth(x: ArrayLike, y: ArrayLike, z: ArrayLike, *, smoothing="auto", weights=None, slopes=None,
           periodic=None, solver: str = "auto", tol: float | None = None) -> tuple[TriSpline, FitReport]:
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
    smoothing : float >= 0 or 'auto', optional
        λ, or ``'auto'`` (default): λ by generalised cross-validation on the data.  λ = 0
        is the interpolant (no voids then); a huge λ tends to the least-squares quadratic.
    weights : (m+1, n+1) array_like, optional
        Node weights >= 0 of the data term (None: all 1); one per node for vector data.
    slopes, periodic : optional
        As for :func:`interpolate` (slopes met exactly, closed directions C¹ across the seam).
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
        raise ValueError("smooth() needs `smoothing`: a λ >= 0 or 'auto' (GCV); to pass through every node, "
                         "use interpolate(x, y, z)")
    x, y, z = _axes_and_values(x, y, z, "allow")
    return _global(x, y, z, smoothing, weights, slopes, periodic, solver, tol)


# --------------------------------------------------------------------------- fit: the policy

def fit(x: ArrayLike, y: ArrayLike, z: ArrayLike, *, method: str = "auto", smoothing=None, weights=None,
        boundary="auto", order: str | None = None, slopes=None, periodic=None, solver: str = "auto",
        tol: float | None = None) -> tuple[TriSpline, FitReport]:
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
            raise ValueError("`smoothing` and `weights` need method='global' or 'auto'; the recursion "
                             "interpolates")
        _reject_recursion_options(boundary, order)
        return _global(*_axes_and_values(x, y, z, "allow"), "auto" if smoothing is None else smoothing, weights,
                       slopes, periodic, solver, tol, why=f"method={method!r} with smoothing")
    voids = _count_voids(z)
    if voids and method != "auto":
        what, fix = (("the recursion needs every node", "method='auto' or smooth(x, y, z)")
                     if method == "recursion" else
                     ("method='global' without smoothing interpolates every node", "smoothing='auto' (or a λ)"))
        raise ValueError(f"the grid has {voids:,} void{'s' * (voids > 1)} (NaN) and {what}; use {fix} to fill them")
    if method == "recursion":
        return interpolate(x, y, z, method="recursion", boundary=boundary, order=order, **_only_given(given))
    if method == "global":
        _reject_recursion_options(boundary, order)
        return interpolate(x, y, z, method="global", slopes=slopes, periodic=periodic, solver=solver, tol=tol)
    if voids:
        _reject_recursion_options(boundary, order)
        return _global(*_axes_and_values(x, y, z, "allow"), "auto", None, slopes, periodic, solver, tol,
                       why=f"method='auto': {voids:,} void{'s' * (voids > 1)} to fill")
    if slopes is not None or periodic is not None or solver != "auto" or tol is not None:
        _reject_recursion_options(boundary, order)
        return interpolate(x, y, z, method="global", slopes=slopes, periodic=periodic, solver=solver, tol=tol)
    x, y, z = _axes_and_values(x, y, z, _VOIDS_NEED_SMOOTHING)
    spline, report = _recursion(x, y, z, boundary, order, warn=False)
    if report.overshoot <= _ringing.RINGING_THRESHOLD:
        return spline, _replace(report, why="method='auto': the recursion stays in the data's range")
    ringing = report.overshoot
    try:
        return _global(x, y, z, "auto", None, None, None, "auto", None, why="method='auto': the recursion rang",
                       fallback=f"the recursion overshot the data range by {ringing:.1%}")
    except ValueError as exc:
        raise ValueError(f"the recursion's surface overshoots the data range by {ringing:.1%} (it rings), and the "
                         f"fallback smooth(x, y, z) failed: {exc}; pass method='recursion' to keep the ringing "
                         "surface") from exc


def _only_given(options: dict) -> dict:
    """The global-method options that were actually given (so that the recursion names them)."""
    out = {k: v for k, v in options.items() if v is not None and k != "weights"}
    if out.get("solver") == "auto":
        del out["solver"]
    return out


def _reject_recursion_options(boundary, order) -> None:
    if order is not None or not (isinstance(boundary, str) and boundary == "auto"):
        raise ValueError("`boundary` and `order` belong to the recursion; the global method and smoothing choose "
                         "all slopes themselves (prescribe side derivatives with `slopes=` instead)")


def _count_voids(z) -> int:
    """NaN nodes of ``z`` as given (0 for what is no float array: the validation then names the problem)."""
    try:
        arr = np.ma.filled(np.ma.asarray(z, dtype=float), np.nan) if np.ma.isMaskedArray(z) else np.asarray(z)
    except (TypeError, ValueError):    # ragged, or no numbers
        return 0
    if arr.dtype.kind not in "fc":
        return 0
    bad = np.isnan(arr)
    return int((bad.any(axis=2) if bad.ndim == 3 else bad).sum())


def _replace(report: FitReport, **changes) -> FitReport:
    from dataclasses import replace
    return replace(report, **changes)
