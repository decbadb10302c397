"""Scattered points ``(x_k, y_k, z_k)`` to the same C¹ spline: least squares on a spline grid.

Survey and probe points, scans and LiDAR clouds need no gridding first: the data term of
:mod:`.least_squares` is a sum over points wherever they are (:class:`.data_term.DataTerm`),
so the fit to scattered points is the same least squares plus λ·energy on evenly spaced
knots, with the cells that hold no point filled by the energy (and the curvature term of
:data:`.least_squares.VOID_CURVATURE` where the gap is wide).  Cost: one compiled pass over
the points (about 100 flops each) plus the spline's own solve; memory: the spline's size
plus chunks of :data:`CHUNK` points.

Points can be numpy arrays or dask arrays (``pip install trispline[dask]``): the data term is
then accumulated chunk by chunk by dask (``map_blocks`` and a tree reduction of the sums) and
solved once; the residuals are a second pass the same way.  Nothing of the points is held
beyond a chunk at a time (numpy input: the arrays themselves).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from .._blas import one_blas_thread
from .._types import ArrayLike, Knots, Smoothing, Weights
from ..evaluator.spline import TriSpline
from .data_term import DataTerm, SplineGrid
from .report import FitReport

__all__ = [
    "smooth_scattered",
    "approximate_scattered",
    "CHUNK",
    "POINTS_PER_CELL",
    "MAX_DEFAULT_CELLS",
    "check_points",
    "bounding_box",
    "default_knots",
    "accumulate",
    "deviations",
    "is_dask",
    "gcv_on_tiles",
    "TILE_GCV_FROM",
    "TILE_CELLS",
    "TILES",
]

#: Points handled at a time (temporaries of a few tens of bytes per point).
CHUNK = 1_000_000
#: The default spline grid holds about this many points per cell (evenly spaced, square cells).
#: Measured (``benchmarks/bench_scattered.py``, hold-out RMS of the GCV fit): 2 points per cell would
#: be more accurate on rough data (20 000 noisy DEM points: 16.1 m against 19.5 m, GMT ``surface``
#: 17.8 m; 10⁶ noisy Franke points: a third of the error), but on 10⁶ noise-free Franke points its
#: 707² grid (about 13 % of the cells empty, against 2 % at 4 per cell) did not converge at GCV's
#: small λ (ConvergenceError after 230 s), where 4 per cell fits to 1e-8 in 10 s.
POINTS_PER_CELL = 4.0
#: ... and at most this many cells (memory: about 0.7 KB per cell for the normal equations).
MAX_DEFAULT_CELLS = 1_000_000


def is_dask(a) -> bool:
    return type(a).__module__.split(".")[0] == "dask"


def _as_points(value, name: str, n: int | None = None, trailing: bool = False):
    """``value`` as float64 (numpy) or as is (dask), with its shape checked."""
    from .._validation import as_float_array

    if is_dask(value):
        arr = value.astype(float)
    else:
        arr = as_float_array(value, name)
    ok = arr.ndim == 1 or (trailing and arr.ndim == 2)
    if not ok or (n is not None and arr.shape[0] != n):
        want = f"({n},)" if not trailing else f"({n},) or ({n}, d)"
        raise ValueError(f"`{name}` must have shape {want} (one value per point), got {arr.shape}")
    return arr


def check_points(x, y, z, weights=None):
    """The points as arrays, shapes checked; numpy input also checked finite (NaN in z marks a
    point without data: weight 0), dask input checked as it is read."""
    x = _as_points(x, "x")
    n = x.shape[0]
    if n is not None and not isinstance(n, (int, np.integer)):
        n = None
    y = _as_points(y, "y", n)
    z = _as_points(z, "z", n, trailing=True)
    w = None if weights is None else _as_points(weights, "weights", n)
    if not is_dask(x):
        for arr, name in ((x, "x"), (y, "y")):
            bad = np.flatnonzero(~np.isfinite(arr))
            if bad.size:
                raise ValueError(
                    f"`{name}` must be finite; {name}[{bad[0]}] = {float(arr[bad[0]])!r} (drop the "
                    "point, or give it a finite position)"
                )
        if w is not None:
            bad = np.flatnonzero(~(np.isfinite(w) & (w >= 0)))
            if bad.size:
                raise ValueError(f"`weights` must be finite and >= 0; weights[{bad[0]}] = {w[bad[0]]!r}")
    return x, y, z, w


def bounding_box(x, y) -> tuple[float, float, float, float]:
    if is_dask(x):
        import dask

        lo_x, hi_x, lo_y, hi_y = dask.compute(x.min(), x.max(), y.min(), y.max())
        return float(lo_x), float(hi_x), float(lo_y), float(hi_y)
    return float(x.min()), float(x.max()), float(y.min()), float(y.max())


def default_knots(
    box, count: int, points_per_cell: float = POINTS_PER_CELL, max_cells: int = MAX_DEFAULT_CELLS
) -> tuple[int, int]:
    """Cells ``(m, n)`` of square cells over ``box`` holding about ``points_per_cell`` points each."""
    x0, x1, y0, y1 = box
    wx, wy = max(x1 - x0, 1e-300), max(y1 - y0, 1e-300)
    cells = min(max(count / points_per_cell, 4.0), float(max_cells))
    m = max(2, int(round(np.sqrt(cells * wx / wy))))
    n = max(2, int(round(cells / m)))
    return m, n


def _chunk_term(xc, yc, zc, wc, grid: SplineGrid, dims: int, scale: float) -> DataTerm:
    zc = np.asarray(zc, dtype=float).reshape(len(xc), -1)
    wc = np.ones(len(xc)) if wc is None else np.asarray(wc, dtype=float)
    bad = ~np.isfinite(zc).all(axis=1)
    if bad.any():
        wc = np.where(bad, 0.0, wc)
        zc = np.where(np.isfinite(zc), zc, 0.0)
    return DataTerm(grid, dims).add(np.asarray(xc, dtype=float), np.asarray(yc, dtype=float), zc, wc * scale)


def accumulate(x, y, z, w, grid: SplineGrid, scale: float = 1.0) -> DataTerm:
    """The :class:`DataTerm` of the points on ``grid`` with weights ``w·scale`` (None: ``scale``):
    numpy arrays in chunks of :data:`CHUNK`, dask arrays by dask (one task per chunk, sums reduced
    in a tree)."""
    dims = 1 if z.ndim == 1 else int(z.shape[1])
    if is_dask(x):
        import dask
        import dask.array as da

        zz = z if z.ndim == 2 else z[:, None]
        parts = [
            x.to_delayed().ravel(),
            y.rechunk(x.chunks).to_delayed().ravel(),
            zz.rechunk((x.chunks[0], zz.shape[1])).to_delayed().ravel(),
        ]
        wparts = w.rechunk(x.chunks).to_delayed().ravel() if w is not None else [None] * len(parts[0])
        terms = [dask.delayed(_chunk_term)(a, b, c, d, grid, dims, scale) for a, b, c, d in zip(*parts, wparts)]
        while len(terms) > 1:  # a tree of additions: no single task holds them all
            terms = [dask.delayed(_add)(*terms[i : i + 2]) for i in range(0, len(terms), 2)]
        del da
        return terms[0].compute()
    term = DataTerm(grid, dims)
    n = x.shape[0]
    for lo in range(0, n, CHUNK):
        hi = min(n, lo + CHUNK)
        part = _chunk_term(x[lo:hi], y[lo:hi], z[lo:hi], None if w is None else w[lo:hi], grid, dims, scale)
        term = term + part if term.count else part
    return term


def _add(a: DataTerm, b: DataTerm | None = None) -> DataTerm:
    return a if b is None else a + b


def _chunk_deviations(xc, yc, zc, wc, spline):
    zc = np.asarray(zc, dtype=float).reshape(len(xc), -1)
    keep = np.isfinite(zc).all(axis=1)
    if wc is not None:
        keep &= np.asarray(wc) > 0
    fitted = spline(np.asarray(xc, dtype=float), np.asarray(yc, dtype=float), extrapolate=True)
    fitted = fitted.reshape(len(xc), -1)
    length = np.sqrt(np.sum((zc - fitted) ** 2, axis=1))[keep]
    return np.array([float(np.sum(length**2)), float(length.max()) if length.size else 0.0, float(length.size)])


def deviations(x, y, z, w, spline) -> tuple[float, float, int]:
    """``(rms, max, points)`` of ``|S − z|`` over the points with data and weight > 0."""
    if is_dask(x):
        import dask

        zz = z if z.ndim == 2 else z[:, None]
        parts = [
            x.to_delayed().ravel(),
            y.rechunk(x.chunks).to_delayed().ravel(),
            zz.rechunk((x.chunks[0], zz.shape[1])).to_delayed().ravel(),
        ]
        wparts = w.rechunk(x.chunks).to_delayed().ravel() if w is not None else [None] * len(parts[0])
        sums = dask.compute(
            *[dask.delayed(_chunk_deviations)(a, b, c, d, spline) for a, b, c, d in zip(*parts, wparts)]
        )
        total = np.array(sums)
    else:
        n = x.shape[0]
        total = np.array(
            [
                _chunk_deviations(
                    x[lo : lo + CHUNK],
                    y[lo : lo + CHUNK],
                    z[lo : lo + CHUNK],
                    None if w is None else w[lo : lo + CHUNK],
                    spline,
                )
                for lo in range(0, n, CHUNK)
            ]
        )
    ss, mx, cnt = total[:, 0].sum(), total[:, 1].max(), total[:, 2].sum()
    return (float(np.sqrt(ss / cnt)) if cnt else 0.0), float(mx), int(cnt)


# --------------------------------------------------------------------------- the fitting functions


def _knots_for(knots, box, count):
    """``(X, Y)`` knots from ``knots`` (None: :func:`default_knots`; ``(m, n)`` cells over the box; or the
    two axes), checked to cover the points' box."""
    from .knots import resolve_knots, uniform

    x0, x1, y0, y1 = box
    if x1 <= x0 or y1 <= y0:
        raise ValueError(
            f"the points span no area (x in [{x0!r}, {x1!r}], y in [{y0!r}, {y1!r}]): scattered points "
            "need extent in both x and y"
        )
    if knots is None:
        m, n = default_knots(box, count)
        return uniform(x0, x1, m), uniform(y0, y1, n)
    if (
        isinstance(knots, tuple | list)
        and len(knots) == 2
        and all(isinstance(k, int | np.integer) and not isinstance(k, bool) for k in knots)
    ):
        m, n = (int(k) for k in knots)
        if m < 2 or n < 2:
            raise ValueError(f"`knots` as cells (m, n) needs at least 2 cells per axis, got {knots!r}")
        return uniform(x0, x1, m), uniform(y0, y1, n)
    if isinstance(knots, int | np.integer):
        raise TypeError("`knots` of scattered points is None, the cells (m, n) or the two axes (X, Y)")
    return resolve_knots(knots, np.array([x0, x1]), np.array([y0, y1]))


def _fit(x, y, z, w, X, Y, smoothing, solver, tol, *, why, start, fallback=""):
    """The least-squares fit of the checked points on knots ``X × Y``: spline and report."""
    from .data_term import SplineGrid
    from .functions import least_squares_report, solve_on_knots
    from .knots import is_uniform_axis

    nodes = len(X) * len(Y)
    dims = 1 if z.ndim == 1 else int(z.shape[1])
    if is_uniform_axis(X) and is_uniform_axis(Y):
        raw = accumulate(x, y, z, w, SplineGrid.from_axes(X, Y))
        if raw.count == 0 or not raw.weight > 0:
            raise ValueError("no point carries data (every z is NaN or every weight 0)")
        term, points = raw.scaled(nodes / raw.weight), None  # Σ w = the spline's nodes
    else:
        if is_dask(x):
            raise ValueError("dask points need evenly spaced knots (the uneven solve holds every point)")
        zz = z.reshape(len(x), -1)
        ww = np.ones(len(x)) if w is None else np.asarray(w, dtype=float)
        ww = np.where(np.isfinite(zz).all(axis=1), ww, 0.0)
        if not ww.sum() > 0:
            raise ValueError("no point carries data (every z is NaN or every weight 0)")
        term, points = None, (x, y, np.where(np.isfinite(zz), zz, 0.0), ww * (nodes / ww.sum()))
    model = None
    if smoothing == "auto" and term is not None and (len(X) + 1) * (len(Y) + 1) > TILE_GCV_FROM:
        lam_tiles = gcv_on_tiles(x, y, z, w, term.grid, nodes / raw.weight, tol)
        why = f"{why}; {lam_tiles[2]}"

        def model():
            return lam_tiles[:2]

    if points is None and not is_dask(x) and term.void_cells().any():  # in memory: the curvature by CV
        zz = z.reshape(len(x), -1)
        ww = np.ones(len(x)) if w is None else np.asarray(w, dtype=float)
        ww = np.where(np.isfinite(zz).all(axis=1), ww, 0.0) * (nodes / raw.weight)
        cv_points = (x, y, np.where(np.isfinite(zz), zz, 0.0), ww)
    else:
        cv_points = points
    spline, lam, gcv, info, note = solve_on_knots(X, Y, term, cv_points, smoothing, solver, tol, model)
    why = f"{why}; {note}" if note else why
    rms, mx, used = deviations(x, y, z, w, spline)
    residuals = _residuals(x, y, z, w, spline)
    lo_hi = _data_range(z, dims)
    report = least_squares_report(
        spline,
        lam,
        gcv,
        info,
        smoothing=smoothing,
        why=why,
        fallback=fallback,
        residuals=residuals,
        rms=rms,
        max_deviation=mx,
        voids=0,
        data_range=lo_hi,
        start=start,
    )
    return spline, report


def _data_range(z, dims):
    if is_dask(z):
        import dask
        import dask.array as da

        zz = z if z.ndim == 2 else z[:, None]
        lo, hi = dask.compute(da.nanmin(zz, axis=0), da.nanmax(zz, axis=0))
    else:
        zz = z.reshape(len(z), -1)
        lo, hi = np.nanmin(zz, axis=0), np.nanmax(zz, axis=0)
    return np.stack([np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)], axis=1).reshape(dims, 2)


def _residuals(x, y, z, w, spline):
    """``z − S(x, y)`` per point (NaN where no data): an array for numpy points, a lazy dask array for dask ones."""

    def block(xc, yc, zc, wc=None):
        fitted = spline(np.asarray(xc, dtype=float), np.asarray(yc, dtype=float), extrapolate=True)
        out = np.asarray(zc, dtype=float) - fitted.reshape(np.shape(zc))
        if wc is not None:
            out = np.where((np.asarray(wc) > 0).reshape((-1,) + (1,) * (out.ndim - 1)), out, np.nan)
        return out

    if is_dask(x):
        import dask.array as da

        zz = z.rechunk((x.chunks[0],) + z.chunks[1:]) if z.ndim == 2 else z.rechunk(x.chunks)
        args = [x, y.rechunk(x.chunks), zz] + ([] if w is None else [w.rechunk(x.chunks)])
        if z.ndim == 2:
            return da.map_blocks(
                lambda a, b, c, *d: block(a, b, c, *d), *[a if a.ndim == 2 else a[:, None] for a in args], dtype=float
            )
        return da.map_blocks(block, *args, dtype=float)
    return np.concatenate(
        [
            block(x[lo : lo + CHUNK], y[lo : lo + CHUNK], z[lo : lo + CHUNK], None if w is None else w[lo : lo + CHUNK])
            for lo in range(0, len(x), CHUNK)
        ]
    )


@one_blas_thread
def smooth_scattered(
    x: ArrayLike,
    y: ArrayLike,
    z: ArrayLike,
    *,
    smoothing: Smoothing = "auto",
    weights: Weights = None,
    knots: Knots = None,
    solver: str = "auto",
    tol: float | None = None,
) -> tuple[TriSpline, FitReport]:
    """C¹ piecewise-cubic smoothing spline of scattered points: least squares plus λ·energy.

    Minimises ``Σ_k w_k (S(x_k, y_k) − z_k)² + λ E(S)`` over the paper's C¹ space on evenly
    spaced knots (or the caller's), E the energy of :func:`~trispline_core.smooth` in grid
    units of the spline grid and the weights normalised to sum to its node count, so λ is a
    pure number (units of x, y, z and of the weights change nothing but the scale).  Cells
    without points are filled by the energy (with the curvature term where the gap is wide).

    Parameters
    ----------
    x, y : (N,) array_like or dask arrays
        Point coordinates (finite).
    z : (N,) or (N, d) array_like or dask array
        Values (vectors with a trailing axis); NaN marks a point without data.
    smoothing : float >= 0 or 'auto', optional
        λ, or ``'auto'`` (default): λ by generalised cross-validation of the fit (the trace of the
        influence matrix by 16 Rademacher probes).
    weights : (N,) array_like, optional
        Point weights >= 0 (None: all 1).
    knots : None, (m, n) or (X, Y), optional
        The spline grid: None (default) square cells over the points' bounding box, about
        :data:`POINTS_PER_CELL` points each (at most :data:`MAX_DEFAULT_CELLS`); ``(m, n)`` cells
        over the box; or the axes ``(X, Y)``, which must cover the points (unevenly spaced axes
        are solved directly and need numpy points).
    solver : {'auto', 'direct', 'iterative'}, optional
        The least-squares solve (:mod:`trispline_core.fitting.least_squares`).

    Returns
    -------
    spline : TriSpline
    report : FitReport
        ``rms`` and ``max_deviation`` at the points; ``residuals`` per point (a dask array for
        dask input).

    Examples
    --------
    >>> import numpy as np
    >>> from trispline_core import smooth_scattered
    >>> rng = np.random.default_rng(0)
    >>> x, y = rng.uniform(0, 1, (2, 4000))
    >>> z = np.sin(3 * x) * np.cos(2 * y) + 0.01 * rng.standard_normal(x.size)
    >>> s, report = smooth_scattered(x, y, z)
    >>> bool(abs(s(0.5, 0.5) - np.sin(1.5) * np.cos(1.0)) < 0.01), report.smoothing_by
    (True, 'gcv')
    """
    import time

    from .problem import check_smoothing

    start = time.perf_counter()
    x, y, z, w = check_points(x, y, z, weights)
    smoothing = check_smoothing(smoothing)
    if smoothing is None:
        raise ValueError("smooth_scattered() needs `smoothing`: a λ >= 0 or 'auto' (GCV)")
    box = bounding_box(x, y)
    X, Y = _knots_for(knots, box, int(x.shape[0]))
    why = f"scattered points on a spline grid of {len(X) - 1}×{len(Y) - 1} cells" + (
        f" (about {POINTS_PER_CELL:g} points per cell)" if knots is None else ""
    )
    return _fit(x, y, z, w, X, Y, smoothing, solver, tol, why=why, start=start)


@one_blas_thread
def approximate_scattered(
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
    """The C¹ spline on the coarsest evenly spaced grid (square cells over the points) within a tolerance.

    :func:`~trispline_core.approximate` for scattered points: the spline grid grows until
    the deviation at the points meets ``rms`` and/or ``max_deviation`` (units of z), at most
    ``max_cells`` cells (default: one per point); λ = ``smoothing`` fills cells without
    points (default 1e-6, and 1e-3 on grids where the points leave a gap of 3 × 3 cells or
    more: :data:`~trispline_core.fitting.functions.APPROXIMATE_VOID_SMOOTHING`).  Returns
    ``(spline, report)``; a tolerance the finest allowed grid misses raises ValueError naming
    the deviation it reaches.

    >>> import numpy as np
    >>> from trispline_core import approximate_scattered
    >>> rng = np.random.default_rng(1)
    >>> x, y = rng.uniform(0, 2, (2, 3000))
    >>> s, report = approximate_scattered(x, y, np.exp(-x * y), max_deviation=1e-3)
    >>> report.max_deviation <= 1e-3
    True
    """
    import time

    from .functions import (
        APPROXIMATE_SMOOTHING,
        APPROXIMATE_VOID_SMOOTHING,
        _check_cells,
        _check_tolerance,
        _search_with_gaps,
    )
    from .knots import coarsest_grid, has_wide_gap

    start = time.perf_counter()
    targets = {"rms": _check_tolerance(rms, "rms"), "max_deviation": _check_tolerance(max_deviation, "max_deviation")}
    if all(v is None for v in targets.values()):
        raise ValueError(
            "approximate_scattered() needs a tolerance: `rms` and/or `max_deviation` (deviations at the "
            "points, in the units of z)"
        )
    given = smoothing is not None
    if not given:
        smoothing = APPROXIMATE_SMOOTHING
    if not (isinstance(smoothing, float | int) and not isinstance(smoothing, bool) and smoothing > 0):
        raise ValueError(f"`smoothing` of approximate_scattered() must be a λ > 0, got {smoothing!r}")
    x, y, z, w = check_points(x, y, z, weights)
    box = bounding_box(x, y)
    count = int(x.shape[0])
    budget = _check_cells(max_cells, (count, 1))
    aspect = (box[3] - box[2]) / max(box[1] - box[0], 1e-300)
    top_m = max(2, int(np.sqrt(budget / aspect)))
    top_n = max(2, int(budget // top_m))

    def search(gaps: bool):
        def fit_on(X, Y):
            lam = float(smoothing)
            if gaps and not is_dask(x) and has_wide_gap(x, y, X, Y):
                lam = APPROXIMATE_VOID_SMOOTHING
            return _fit(x, y, z, w, X, Y, lam, solver, tol, why="", start=start)

        return coarsest_grid(fit_on, targets, box, (top_m, top_n), aspect, budget, "points")

    spline, report, why = _search_with_gaps(search, given)
    return spline, dataclasses.replace(report, why=why, seconds=time.perf_counter() - start)


#: Spline grids beyond this many node elements choose λ by GCV on tiles of themselves.
TILE_GCV_FROM = 40_000
#: Tiles of ``TILE_CELLS × TILE_CELLS`` cells (GCV there is exact or cheap), at most ``TILES`` of them.
TILE_CELLS = 40
TILES = 4


def gcv_on_tiles(x, y, z, w, grid: SplineGrid, scale: float, tol: float | None = None) -> tuple[float, float, str]:
    """λ by GCV on up to :data:`TILES` tiles of :data:`TILE_CELLS`² cells of ``grid`` (the ones holding
    the most points among evenly placed candidates), each fitted to the points inside it with the
    same cell size and point weights (``w·scale``) as the whole, so λ means the same there; the
    geometric median of their λ.  GCV's λ depends on the noise and on how rough the data are at
    the grid's scale, which a tile of a statistically homogeneous field sees as the whole does.
    Returns ``(λ, mean score, description)``."""
    from .least_squares import gcv_least_squares

    T = min(TILE_CELLS, grid.m, grid.n)
    starts_i = np.unique(np.linspace(0, grid.m - T, 3).round().astype(int))
    starts_j = np.unique(np.linspace(0, grid.n - T, 3).round().astype(int))
    candidates = []
    for i0 in starts_i:
        for j0 in starts_j:
            box = (
                grid.x0 + i0 * grid.h,
                grid.x0 + (i0 + T) * grid.h,
                grid.y0 + j0 * grid.k,
                grid.y0 + (j0 + T) * grid.k,
            )
            candidates.append((i0, j0, box))
    dims = 1 if z.ndim == 1 else int(z.shape[1])
    found = []
    for i0, j0, box in candidates:
        inside = (x >= box[0]) & (x <= box[1]) & (y >= box[2]) & (y <= box[3])
        if is_dask(x):
            import dask

            xs, ys, zs = dask.compute(x[inside], y[inside], z[inside])
            ws = None if w is None else dask.compute(w[inside])[0]
        else:
            xs, ys, zs = x[inside], y[inside], z[inside]
            ws = None if w is None else w[inside]
        found.append((len(xs), box, (np.asarray(xs), np.asarray(ys), np.asarray(zs), ws)))
    found.sort(key=lambda f: -f[0])
    lams, scores = [], []
    for count, box, (xs, ys, zs, ws) in found[:TILES]:
        if count < 6 * T:  # too few points to say anything
            continue
        tile = SplineGrid(box[0], box[2], grid.h, grid.k, T, T)
        term = _chunk_term(xs, ys, zs, ws, tile, dims, scale)
        try:
            lam, score = gcv_least_squares(term)
        except ValueError:  # a tile whose points do not determine a quadratic
            continue
        lams.append(lam)
        scores.append(score)
    if not lams:
        raise ValueError("λ by GCV: no tile of the spline grid holds enough points; give smoothing=λ")
    lam = float(np.exp(np.median(np.log(lams))))
    return lam, float(np.mean(scores)), f"λ by GCV on {len(lams)} tile{'s' * (len(lams) > 1)} of {T}×{T} cells"
