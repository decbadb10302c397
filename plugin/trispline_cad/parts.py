"""From data to a part within a tolerance: the spline grid, the fit and the surface chosen together.

What ``trispline build`` does, from Python.  A part's faces, STEP bytes and boolean time
grow with the spline's cells, not the data's, so the spline grid is chosen for the job:

* ``grid="auto"`` (default): the data grid when its exact part is small (at most
  :data:`~trispline_cad.brep.AUTO_EXACT_FACES` faces: designed heights are interpolated as
  they are) or for a mesh, as long as its fit (:func:`trispline_core.fit`: the recursion, or
  GCV smoothing where it rings; beyond the tolerance, the largest λ within it on the same grid);
  else the coarsest evenly spaced grid whose fit meets the tolerance at the data
  (:func:`trispline_core.approximate`).  Scattered points: that
  coarsest grid, or the smoothing fit on about 4 points per cell where the tolerance is
  out of reach (noise above it), with a note;
* ``"data"``, ``"compact"`` (the coarsest grid; an unreachable tolerance is refused with the
  deviation reached), ``(m, n)`` cells, or ``("x", r)``: the data grid refined r times.

``tolerance`` is how far the part may be from the data, in ``norm`` (``"rms"`` or
``"max"`` at the data points), absolute (units of z) or relative as a string ``"1%"`` of
the data's z range (:data:`DEFAULT_TOLERANCE`).  The fit on a chosen grid takes
:data:`FIT_SHARE` of it where B-spline faces follow (all of it for exact faces), and the
B-spline faces are the coarsest whose part stays within the whole tolerance *at the data*
(measured at every data point: :class:`~trispline_cad.brep.bspline.DataCheck`).
:class:`Plan` records every choice and why.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

__all__ = [
    "Plan",
    "plan_grid_part",
    "plan_scattered_part",
    "make_part",
    "parse_tolerance",
    "DEFAULT_TOLERANCE",
    "FIT_SHARE",
    "GRIDS",
]

#: The default tolerance: 1 % of the data's z range, RMS at the data.
DEFAULT_TOLERANCE = "1%"
#: The part of the tolerance that the fit on a chosen grid takes when B-spline faces approximate it.
FIT_SHARE = 0.8
#: The words of ``grid`` (besides ``(m, n)`` cells and ``("x", r)``).
GRIDS = ("auto", "data", "compact")
#: A ``grid`` argument: one of :data:`GRIDS`, cells ``(m, n)`` or ``("x", r)``.
GridChoice = str | tuple[int, int] | tuple[str, int]


@dataclass
class Plan:
    """A part's spline and how it was chosen (:func:`plan_grid_part`, :func:`plan_scattered_part`)."""

    spline: object
    """The :class:`~trispline_core.TriSpline`."""
    report: object
    """Its :class:`~trispline_core.FitReport` (deviations at the data: ``rms``, ``max_deviation``)."""
    grid: str
    """``'data'``, ``'compact'``, ``'cells'``, ``'refined'`` or ``'smoothing'`` (scattered, tolerance out of reach)."""
    grid_why: str
    surface: str
    """``'exact'`` or ``'bspline'`` (``'mesh'`` for mesh outputs)."""
    surface_why: str
    tolerance: float
    """The tolerance in units of z."""
    norm: str
    bspline_tolerance: float
    """Largest deviation allowed to B-spline faces from the spline (a cap; :attr:`check` decides)."""
    notes: list = field(default_factory=list)
    check: object = None
    """B-spline faces: the :class:`~trispline_cad.brep.bspline.DataCheck` that keeps the part within the
    tolerance at the data (the faces are then the coarsest that do)."""
    footprint: object = None
    """Scattered points: their ``(x, y)`` (what a preview draws)."""
    faces: str = "triangle"
    """Exact faces: ``'triangle'`` (one per triangle) or ``'cell'`` (one per cell)."""

    def summary(self) -> str:
        m, n = self.spline.cells
        r = self.report
        text = (
            f"spline grid {m}×{n} cells ({self.grid_why}); deviation at the data RMS {r.rms:.3g}, "
            f"max {r.max_deviation:.3g} (tolerance {self.norm.upper() if self.norm == 'rms' else 'max'} "
            f"{self.tolerance:.3g})"
        )
        return text


def parse_tolerance(value, z_range: float) -> float:
    """``value`` (a number > 0, or a string ``"P%"`` of the z range) in units of z."""
    if isinstance(value, str):
        text = value.strip()
        try:
            if text.endswith("%"):
                share = float(text[:-1]) / 100.0
                if not (math.isfinite(share) and share > 0):
                    raise ValueError
                if not z_range > 0:
                    raise ValueError("flat")
                return share * z_range
            number = float(text)
        except ValueError as exc:
            if str(exc) == "flat":
                raise ValueError(
                    f"`tolerance` {value!r} is relative to the data's z range, which is 0 (flat data): "
                    "give an absolute tolerance"
                ) from None
            raise ValueError(
                f"`tolerance` must be a number > 0 (units of z) or a percentage of the data's z "
                f"range such as '1%', got {value!r}"
            ) from None
        value = number
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise TypeError(f"`tolerance` must be a number > 0 or a string such as '1%', got {type(value).__name__}")
    value = float(value)
    if not (math.isfinite(value) and value > 0):
        raise ValueError(
            f"`tolerance` must be a finite number > 0 (units of z) or a percentage such as '1%', got {value!r}"
        )
    return value


def _check_grid(grid):
    if isinstance(grid, str):
        if grid not in GRIDS:
            raise ValueError(
                f"unknown `grid` {grid!r}; give one of {', '.join(map(repr, GRIDS))}, cells (m, n) or "
                "('x', r) for the data grid refined r times"
            )
        return grid
    try:
        a, b = grid
    except (TypeError, ValueError):
        raise ValueError(
            f"`grid` must be {', '.join(map(repr, GRIDS))}, cells (m, n) or ('x', r), got {grid!r}"
        ) from None
    if a == "x" and isinstance(b, (int, np.integer)) and not isinstance(b, bool) and b >= 1:
        return ("x", int(b))
    if all(isinstance(v, (int, np.integer)) and not isinstance(v, bool) and v >= 2 for v in (a, b)):
        return (int(a), int(b))
    raise ValueError(f"`grid` cells must be two integers >= 2, or ('x', r) with r >= 1; got {grid!r}")


def _norms(norm: str, value: float) -> dict:
    if norm not in ("rms", "max"):
        raise ValueError(f"unknown `norm` {norm!r}; give 'rms' (root mean square at the data) or 'max'")
    return {"rms": value} if norm == "rms" else {"max_deviation": value}


def plan_grid_part(
    x: ArrayLike,
    y: ArrayLike,
    z: ArrayLike,
    *,
    tolerance: float | str = DEFAULT_TOLERANCE,
    norm: str = "rms",
    grid: GridChoice = "auto",
    surface: str = "auto",
    method: str = "auto",
    smoothing: str | float | None = None,
    curvature: float = 0.0,
    mesh: bool = False,
    faces: str = "triangle",
) -> Plan:
    """The spline of gridded data ``z[i, j]`` at ``(x[i], y[j])`` for a part within ``tolerance``
    (see the module docstring); ``mesh``: the part will be a mesh (the data grid then serves);
    ``faces``: the exact faces' layout (``'triangle'`` or ``'cell'``, half as many faces)."""
    from trispline_core import approximate, fit, smooth
    from trispline_core.fitting.knots import uniform

    from .brep import AUTO_EXACT_FACES, MAX_EXACT_FACES, check_surface, choose_surface
    from .brep.exact import check_faces, exact_faces

    surface = check_surface(surface)
    faces = check_faces(faces)
    grid = _check_grid(grid)
    zz = np.asarray(z, dtype=float)
    span = float(np.nanmax(zz) - np.nanmin(zz)) if np.isfinite(zz).any() else 0.0
    T = parse_tolerance(tolerance, span)
    m, n = len(x) - 1, len(y) - 1
    data_faces = exact_faces((m, n), faces)
    if grid == "auto":
        if mesh or data_faces <= AUTO_EXACT_FACES or method == "recursion":
            grid = "data"
            why = (
                "the data grid: a mesh output"
                if mesh
                else "the data grid: --method recursion interpolates it"
                if method == "recursion" and data_faces > AUTO_EXACT_FACES
                else f"the data grid: {data_faces} exact faces <= {AUTO_EXACT_FACES}"
            )
        else:
            grid = "compact"
            why = f"the data grid's {m}×{n} cells would be {data_faces:,} exact faces"
    else:
        why = ""
    share = 1.0 if surface == "exact" else FIT_SHARE
    if grid == "data":
        spline, report = fit(x, y, z, method=method, smoothing=smoothing)
        chosen, grid_why = "data", why or "the data grid, as asked"
        missed = report.rms if norm == "rms" else report.max_deviation
        if why and smoothing is None and method == "auto" and not mesh and missed > T:
            # grid='auto' took the small data grid, but its fit (GCV smoothing where the recursion rang) is
            # farther from the data than the tolerance: on the same grid, the smoothest fit within it (a
            # coarser grid would be nearly as fine as the data, its least squares barely determined)
            gcv = report.smoothing
            spline, report = _smooth_within(x, y, z, norm, T, gcv, curvature)
            grid_why = (
                f"{why}; GCV's smoothing (λ = {gcv:.3g}) deviates by {norm.upper()} {missed:.3g} at the "
                f"data, more than the tolerance {T:.3g}: the largest λ within it"
            )
    if grid == "compact":
        if method == "recursion":
            raise ValueError(
                "method='recursion' interpolates the data grid; a compact grid is fitted by least "
                "squares: give method='auto' (or grid='data')"
            )
        norm_kw = _norms(norm, share * T)
        lam = {} if smoothing in (None, "auto") else {"smoothing": smoothing}
        max_cells = MAX_EXACT_FACES // (exact_faces((1, 1), faces)) if surface == "exact" else None
        spline, report = approximate(x, y, z, max_cells=max_cells, **norm_kw, **lam)
        grid_why = (
            (why + "; " if why else "") + f"the coarsest evenly spaced grid within {norm.upper()} "
            f"{share * T:.3g} at the data" + (f" = {100 * share:g} % of the tolerance" if share < 1 else "")
        )
        chosen = "compact"
    elif grid == "data":
        pass  # fitted above
    elif grid[0] == "x":
        spline, report = smooth(
            x, y, z, knots=grid[1], smoothing="auto" if smoothing is None else smoothing, curvature=curvature
        )
        chosen, grid_why = "refined", f"the data grid refined {grid[1]} times, as asked"
    else:
        knots = (uniform(float(x[0]), float(x[-1]), grid[0]), uniform(float(y[0]), float(y[-1]), grid[1]))
        spline, report = smooth(
            x, y, z, knots=knots, smoothing="auto" if smoothing is None else smoothing, curvature=curvature
        )
        chosen, grid_why = "cells", f"{grid[0]}×{grid[1]} cells, as asked"
    surf, surf_why = ("mesh", "") if mesh else choose_surface(spline, surface, faces)
    check = None
    if surf == "bspline":
        from .brep.bspline import DataCheck

        check = DataCheck(np.asarray(x, dtype=float), np.asarray(y, dtype=float), zz, norm, T, grid=True)
    return Plan(spline, report, chosen, grid_why, surf, surf_why, T, norm, T, check=check, faces=faces)


def _smooth_within(x, y, z, norm: str, T: float, lam_gcv: float, curvature: float):
    """The smoothing fit on the data grid with the largest λ (below GCV's) whose deviation at the data
    (``norm``) is within ``T``: bisection on log λ (the deviation grows with λ; λ → 0 interpolates)."""
    from trispline_core import smooth

    def deviation(rep) -> float:
        return rep.rms if norm == "rms" else rep.max_deviation

    lo, hi = -12.0, math.log10(max(lam_gcv, 1e-12))
    best = smooth(x, y, z, smoothing=10.0**lo, curvature=curvature)
    for _ in range(24):
        if hi - lo < 0.05:
            break
        mid = 0.5 * (lo + hi)
        trial = smooth(x, y, z, smoothing=10.0**mid, curvature=curvature)
        if deviation(trial[1]) <= T:
            lo, best = mid, trial
        else:
            hi = mid
    return best


def plan_scattered_part(
    x: ArrayLike,
    y: ArrayLike,
    z: ArrayLike,
    *,
    tolerance: float | str = DEFAULT_TOLERANCE,
    norm: str = "rms",
    grid: GridChoice = "auto",
    surface: str = "auto",
    smoothing: str | float | None = None,
    mesh: bool = False,
    faces: str = "triangle",
) -> Plan:
    """The spline of scattered points ``(x_k, y_k, z_k)`` for a part within ``tolerance``
    (``faces`` as for :func:`plan_grid_part`)."""
    from trispline_core import approximate_scattered, smooth_scattered
    from trispline_core.fitting.scattered import POINTS_PER_CELL, bounding_box, default_knots

    from .brep import MAX_EXACT_FACES, check_surface, choose_surface
    from .brep.exact import check_faces, exact_faces

    surface = check_surface(surface)
    faces = check_faces(faces)
    grid = _check_grid(grid)
    if grid == "data" or (isinstance(grid, tuple) and grid[0] == "x"):
        raise ValueError("scattered points have no data grid: give grid 'auto', 'compact' or cells (m, n)")
    zz = np.asarray(z, dtype=float)
    span = float(np.nanmax(zz) - np.nanmin(zz))
    T = parse_tolerance(tolerance, span)
    share = 1.0 if surface == "exact" else FIT_SHARE
    notes = []
    if isinstance(grid, tuple):
        spline, report = smooth_scattered(x, y, z, knots=grid, smoothing="auto" if smoothing is None else smoothing)
        chosen, why = "cells", f"{grid[0]}×{grid[1]} cells, as asked"
    else:
        m, n = default_knots(bounding_box(x, y), len(x))
        budget = m * n if surface != "exact" else min(m * n, MAX_EXACT_FACES // exact_faces((1, 1), faces))
        lam = {} if smoothing in (None, "auto") else {"smoothing": smoothing}
        try:
            spline, report = approximate_scattered(x, y, z, max_cells=budget, **_norms(norm, share * T), **lam)
            chosen = "compact"
            why = f"the coarsest evenly spaced grid within {norm.upper()} {share * T:.3g} at the points"
        except ValueError as exc:
            if grid == "compact" or "cannot be met" not in str(exc):
                raise
            spline, report = smooth_scattered(x, y, z, smoothing="auto" if smoothing is None else smoothing)
            chosen = "smoothing"
            why = (
                f"the tolerance is out of reach within {budget:,} cells (noise above it?): the smoothing fit on "
                f"about {POINTS_PER_CELL:g} points per cell instead"
            )
            notes.append(str(exc))
    surf, surf_why = ("mesh", "") if mesh else choose_surface(spline, surface, faces)
    check = None
    if surf == "bspline":
        from .brep.bspline import DataCheck

        check = DataCheck(np.asarray(x, dtype=float), np.asarray(y, dtype=float), zz, norm, T)
    return Plan(spline, report, chosen, why, surf, surf_why, T, norm, T, notes, check, (x, y), faces=faces)


def make_part(
    x: ArrayLike,
    y: ArrayLike,
    z: ArrayLike,
    *,
    base: float | None = None,
    tolerance: float | str = DEFAULT_TOLERANCE,
    norm: str = "rms",
    grid: GridChoice = "auto",
    surface: str = "auto",
    method: str = "auto",
    smoothing: str | float | None = None,
    curvature: float = 0.0,
    scattered: bool = False,
    faces: str = "triangle",
) -> Any:
    """The OCC part of the data within ``tolerance``: a solid down to ``base`` if given, else the surface.

    Gridded data ``z[i, j]`` at ``(x[i], y[j])``, or with ``scattered=True`` points
    ``(x_k, y_k, z_k)``.  The spline grid, the fit and the surface (exact or B-spline) are
    chosen as the module docstring says; ``faces='cell'`` lays the exact faces out one per cell
    (half as many: the 344×403 DEM at RMS 1 % of its range is 14,435 faces instead of 28,865).  Returns the shape of
    :func:`~trispline_cad.brep.make_brep` (with its ``deviation``), with one attribute more,
    ``plan`` (:class:`Plan`: the spline, its report, and why each choice was made).

    >>> import numpy as np                                             # doctest: +SKIP
    >>> from trispline_cad.parts import make_part                      # doctest: +SKIP
    >>> solid = make_part(x, y, dem, base=0, tolerance="1%")           # doctest: +SKIP
    >>> solid.plan.summary()                                           # doctest: +SKIP
    """
    from .brep import make_brep

    if scattered:
        plan = plan_scattered_part(
            x, y, z, tolerance=tolerance, norm=norm, grid=grid, surface=surface, smoothing=smoothing, faces=faces
        )
    else:
        plan = plan_grid_part(
            x,
            y,
            z,
            tolerance=tolerance,
            norm=norm,
            grid=grid,
            surface=surface,
            method=method,
            smoothing=smoothing,
            curvature=curvature,
            faces=faces,
        )
    shape = make_brep(plan.spline, base, plan.surface, plan.bspline_tolerance, check=plan.check, faces=faces)
    shape.plan = plan
    return shape
