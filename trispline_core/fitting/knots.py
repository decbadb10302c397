"""The spline grid (the knots): given, refined from the data's, or chosen for a tolerance.

The spline's grid need not be the data's.  ``knots=(X, Y)`` gives it (any spacing,
coarser or finer than the data); an integer ``r`` refines the data grid ``r`` times per
cell (``r - 1`` evenly spaced lines inserted in every cell: accuracy beyond the data's
step, see :func:`~trispline_core.smooth`); :func:`search` finds the coarsest evenly
spaced grid whose least-squares fit meets a tolerance at the data (what
:func:`~trispline_core.approximate` does).

Why evenly spaced grids for the search, and not FITPACK's lines inserted where the
residuals are large: on evenly spaced knots the fit has a locally supported basis and a
fast solve (:mod:`.least_squares`), and on measured data the evenly spaced grid already
needs no more coefficients than FITPACK's adaptive one at the same RMS
(``benchmarks/bench_compact.py`` prints both side by side; ``--uneven`` moves the lines
to equidistribute the residual, FITPACK-style: 1.1 % lower RMS on the real DEM).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from .._validation import as_axis

__all__ = ["resolve_knots", "refine", "uniform", "is_uniform_axis", "search", "coarsest_grid", "KNOT_RTOL"]

#: Relative gap (of the data's extent) by which knots may fall short of covering the data.
KNOT_RTOL = 1e-12


def is_uniform_axis(t: np.ndarray, rtol: float = 1e-9) -> bool:
    steps = np.diff(t)
    return bool(np.ptp(steps) <= rtol * abs(steps.mean()))


def refine(t: np.ndarray, r: int) -> np.ndarray:
    """``t`` with ``r - 1`` evenly spaced points inserted in every interval (``r = 1``: ``t``)."""
    if r == 1:
        return t.copy()
    frac = np.arange(r) / r
    out = (t[:-1, None] + np.diff(t)[:, None] * frac[None, :]).ravel()
    return np.r_[out, t[-1]]


def uniform(lo: float, hi: float, cells: int) -> np.ndarray:
    """``cells + 1`` evenly spaced knots from ``lo`` to ``hi`` (the end exactly ``hi``)."""
    out = lo + (hi - lo) * np.arange(cells + 1.0) / cells
    out[-1] = hi
    return out


def resolve_knots(knots, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """The spline grid ``(X, Y)`` asked for by ``knots`` (None: the data grid itself), checked to
    cover the data ``x``, ``y`` (sorted 1-D coordinates of the data; for scattered data their
    range)."""
    if knots is None:
        return None
    if isinstance(knots, (bool, np.bool_)):
        raise TypeError(
            f"`knots` must be None, a positive integer (refine the data grid) or a pair of axes (X, Y), got {knots!r}"
        )
    if isinstance(knots, (int, np.integer)):
        r = int(knots)
        if r < 1:
            raise ValueError(f"`knots` as an integer refines the data grid r times per cell and must be >= 1, got {r}")
        return refine(x, r), refine(y, r)
    try:
        X, Y = knots
    except (TypeError, ValueError):
        raise TypeError(
            "`knots` must be None, a positive integer (refine the data grid) or a pair of axes "
            f"(X, Y), got {type(knots).__name__}"
        ) from None
    X, Y = as_axis(X, "knots[0]"), as_axis(Y, "knots[1]")
    for t, data, name, what in ((X, x, "knots[0]", "x"), (Y, y, "knots[1]", "y")):
        if t.size < 2:
            raise ValueError(f"`{name}` needs at least 2 knots (one cell), got {t.size}")
        span = max(float(data[-1] - data[0]), float(np.abs(data).max()), 1e-300)
        if t[0] > data[0] + KNOT_RTOL * span or t[-1] < data[-1] - KNOT_RTOL * span:
            raise ValueError(
                f"`{name}` = [{float(t[0])!r} … {float(t[-1])!r}] must cover the data's {what} range "
                f"[{float(data[0])!r} … {float(data[-1])!r}]: the spline is defined on its grid only; "
                f"extend the knots to the data's {what} range"
            )
    return X, Y


def search(
    measure: Callable[[int, int], float], target: float, cells_max: tuple[int, int], aspect: float, start: int = 8
) -> tuple[int, int, float, list]:
    """The coarsest ``(m, n)`` cells (ratio ``n/m`` about ``aspect``, at most ``cells_max``) whose
    ``measure(m, n)`` (a deviation at the data, decreasing with the grid's size) is ``<= target``.

    Geometric growth until the target is met, then secant steps on ``log measure`` against
    ``log cells`` and bisection, to within 3 % in cells per axis.  Returns
    ``(m, n, measure, tried)`` with ``tried`` the list of ``(m, n, measure)`` evaluated; the
    finest grid allowed if even that misses the target (the caller reports it).
    """
    M, N = cells_max

    def cells(a: float) -> tuple[int, int]:
        m = int(min(M, max(2, round(a))))
        n = int(min(N, max(2, round(a * aspect))))
        return m, n

    tried: dict[tuple[int, int], float] = {}

    def at(a: float) -> float:
        key = cells(a)
        if key not in tried:
            tried[key] = float(measure(*key))
        return tried[key]

    top = max(M, N / aspect)
    bottom = 2.0 / min(1.0, aspect)  # 2 cells along the shorter axis
    lo, hi = None, None  # cell counts (along x) failing / meeting the target
    a = float(min(max(start, bottom), top))
    while True:
        value = at(a)
        if value <= target:
            hi = a
            if lo is not None or cells(a) == cells(bottom):
                break
            a = max(bottom, a / 2.0)  # met at the first try: look coarser
            continue
        lo = a
        if hi is not None or cells(a) == cells(top):
            break
        a = min(top, a * 2.0)
    if hi is None:  # not even the finest grid allowed
        m, n = cells(top)
        return m, n, tried[(m, n)], [(k[0], k[1], v) for k, v in tried.items()]
    while lo is not None and hi / lo > 1.03 and cells(lo) != cells(hi) and len(tried) < 24:
        flo, fhi = at(lo), at(hi)
        # secant in log-log (deviation ~ cells^-p), kept inside the bracket's middle 80 %
        if flo > 0 and fhi > 0 and flo != fhi:
            p = math.log(flo / fhi) / math.log(hi / lo)
            guess = lo * (flo / target) ** (1.0 / p) if p > 0 else math.sqrt(lo * hi)
        else:
            guess = math.sqrt(lo * hi)
        guess = min(max(guess * 1.01, lo + 0.1 * (hi - lo)), hi - 0.1 * (hi - lo))
        if cells(guess) in (cells(lo), cells(hi)):
            guess = math.sqrt(lo * hi)
            if cells(guess) in (cells(lo), cells(hi)):
                break
        if at(guess) <= target:
            hi = guess
        else:
            lo = guess
    m, n = cells(hi)
    return m, n, tried[(m, n)], [(k[0], k[1], v) for k, v in tried.items()]


def has_wide_gap(xp: np.ndarray, yp: np.ndarray, X: np.ndarray, Y: np.ndarray) -> bool:
    """Whether the points ``(xp, yp)`` leave a gap of at least 3 × 3 cells of the grid ``X × Y``
    (an empty cell whose eight neighbours are empty too; outside the grid counts as empty, so a
    corner of the bounding box without points is a gap)."""
    from scipy.ndimage import binary_erosion

    counts, _, _ = np.histogram2d(xp, yp, bins=[X, Y])
    return bool(binary_erosion(counts == 0, structure=np.ones((3, 3), bool), border_value=1).any())


class ToleranceError(ValueError):
    """The tolerance of :func:`coarsest_grid` is out of reach within the cells allowed."""


def coarsest_grid(
    fit_on: Callable[[np.ndarray, np.ndarray], tuple],
    targets: dict,
    box: tuple[float, float, float, float],
    cells_max: tuple[int, int],
    aspect: float,
    budget: int,
    where: str,
    start: int = 8,
):
    """The coarsest evenly spaced grid over ``box = (x0, x1, y0, y1)`` whose fit meets ``targets``:
    ``(spline, report, why)``, what :func:`~trispline_core.approximate` (``where='data'``) and
    :func:`~trispline_core.approximate_scattered` (``where='points'``) share.

    ``fit_on(X, Y)`` fits on the knots ``X × Y`` and returns ``(spline, report)`` with the report's
    ``rms`` and ``max_deviation`` at the data; ``targets`` maps ``'rms'`` and ``'max_deviation'``
    to a tolerance or None (at least one given); ``cells_max``, ``aspect`` and ``start`` are
    :func:`search`'s.  A tolerance the finest allowed grid misses raises ValueError naming the
    deviation it reaches (a tolerance at or above it is then met: the same grid's fit), as
    :class:`ToleranceError`.
    """
    from .report import round_up

    fits: dict[tuple[int, int], tuple] = {}

    def measure(m: int, n: int) -> float:
        fits[(m, n)] = fit_on(uniform(box[0], box[1], m), uniform(box[2], box[3], n))
        report = fits[(m, n)][1]
        return max(
            report.rms / targets["rms"] if targets["rms"] else 0.0,
            report.max_deviation / targets["max_deviation"] if targets["max_deviation"] else 0.0,
        )

    m, n, value, tried = search(measure, 1.0, cells_max, aspect, start=start)
    spline, report = fits[(m, n)]
    asked = " and ".join(f"{'RMS' if k == 'rms' else 'max'} {v:.4g}" for k, v in targets.items() if v)
    if value > 1.0:
        reach = [
            f"RMS {round_up(report.rms)}" if targets["rms"] else "",
            f"max {round_up(report.max_deviation)}" if targets["max_deviation"] else "",
        ]
        raise ToleranceError(
            f"the tolerance {asked} cannot be met within {budget} cells: the finest allowed spline grid, "
            f"{m}×{n} cells, deviates by {' and '.join(r for r in reach if r)} at the {where}; choose a "
            "tolerance at or above that, or allow more cells (max_cells)"
        )
    why = (
        f"the coarsest evenly spaced spline grid within {asked} at the {where}: {m}×{n} cells "
        f"({len(tried)} grid{'s' * (len(tried) > 1)} tried)"
    )
    return spline, report, why
