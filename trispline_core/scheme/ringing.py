"""How far a spline leaves the range of its data: the recursion's ringing, measured.

The paper's recursion is only marginally stable: noise in ``z`` (or in the
boundary data) is carried across the grid without decay, and the surface
overshoots the data between the nodes.  :func:`surface_range` bounds the
surface exactly by the convex-hull property of the Bernstein–Bézier form: on
every triangle the cubic lies between the smallest and the largest of its ten
Bézier ordinates (one parallel compiled pass over the cells, memory O(rows)).
:func:`overshoot` turns that into a fraction of the data range, and
:func:`warn_if_ringing` issues :class:`~trispline_core.RecursionRingingWarning`
above :data:`RINGING_THRESHOLD`.

Only ordinates beyond the data's range change the overshoot, so :func:`overshoot`
computes them only where a cheap bound says they may lie: a cell's ordinates lie
within its four node values' range widened by ``2/3 max(h|S10|, k|S01|) + hk|S11|/6``
(:func:`_rows_to_check`, a few operations per cell, no ordinates).  On smooth data
that leaves a handful of cells near the data's extremes; the number reported is
bit-identical to the full pass's (the same sums, in the same order, on every cell
that can matter).  After the recursion, the march's per-row statistics (the range
of z and the largest |S10|, |S01|, |S11| of each node row, :data:`.recursion.ROW_STATS`)
give the same bound a cell row at a time (:func:`rows_from_stats`, O(rows)): no pass
over the four arrays, and only the rows it flags see the bound cell by cell.

The bound is an upper bound of the true overshoot (the control net lies
outside the surface by O(h²) of the second derivatives), exact at the nodes
and tight on fine grids.
"""

from __future__ import annotations

import math
import warnings

import numba as nb
import numpy as np

from ..compiled import njit
from ..errors import RecursionRingingWarning
from ..evaluator.kernels import serialised
from .patches import BERNSTEIN, MONOMIALS, fill_local_data

__all__ = [
    "surface_range",
    "overshoot",
    "warn_if_ringing",
    "row_bounds",
    "rows_from_stats",
    "RINGING_THRESHOLD",
    "RINGING_ADVICE",
]

#: Overshoot (fraction of the data range, Bézier bound) above which a recursion fit
#: warns and ``trispline build --method auto`` falls back to smoothing.  Chosen by
#: measurement (bound; true overshoot sampled 8× per cell in brackets): smooth data
#: stay well below it: Franke 33² 0.59 % (0.33 %), 65² 0.10 %, 257² 0.008 %; sin·cos on
#: 33²…257² ≤ 1.4 %; cubics 0; the bundled demo grid 0.91 % (0.44 %); the examples' grids
#: ≤ 2.5 % (terrain_plaque, 1.2 % true; the worst of 30 seeds of its terrain).  Noise rings far
#: above it: Franke + 1 % noise 30 % on 33², 53 % on 65², 133 % on 257²; + 0.3 % noise 8–39 %;
#: a random grid > 100 %.  Under-resolved smooth data can reach it (Franke 17² 3.2 %,
#: sin(5x)·cos(6y) on 17² 10 %): there the recursion's surface does overshoot (2–4 % true).
RINGING_THRESHOLD = 0.05

#: What to do instead, named in the warning (and the CLI's fallback).
RINGING_ADVICE = 'method="global", smoothing="auto"'

#: Bézier ordinates from the ten local data: ``b = _ORDINATES @ d``.
_ORDINATES = np.ascontiguousarray(BERNSTEIN @ MONOMIALS)


#: Largest row sum of ``|_ORDINATES|`` over the derivative data ``A, B`` (columns 3–8) and
#: over ``C`` (column 9): every ordinate lies within ``_A_B * max|A, B| + _C * |C|`` of the
#: triangle's node values' range (the columns of F sum to 1 in every row; see :func:`_range_pruned`).
_A_B = float(np.abs(_ORDINATES[:, 3:9]).sum(axis=1).max())
_C = float(np.abs(_ORDINATES[:, 9]).max())
#: Relative allowance for rounding in the cheap bound (the ordinates' own rounding and
#: the F columns' 1e-16 deviations from a convex combination are far below it).
_SLACK = 1e-12


@njit(inline="always", cache=True, nogil=True)
def _min(a, b):
    return a if a < b else b


@njit(inline="always", cache=True, nogil=True)
def _max(a, b):
    return a if a > b else b


@njit(cache=True, nogil=True, parallel=True)
def _rows_to_check(x, y, z, sx, sy, sxy, tlo, thi, a_b, c_coef, slack):
    """Per cell row ``i``: how many of its cells may have ordinates below ``tlo`` or above ``thi``.

    The cheap bound, per cell (both triangles): every ordinate lies in ``[min F − e, max F + e]``,
    ``e = a_b · max|A, B| + c_coef · |C|`` over the cell's four nodes (F, A, B, C the local data
    of :mod:`.patches`; the F columns of each ordinate sum to 1), widened by ``slack`` relative
    for rounding.  NaN in a cell's data counts it.
    """
    m = x.shape[0] - 1
    n = y.shape[0] - 1
    count = np.zeros(m, np.int64)
    for i in nb.prange(m):
        h = x[i + 1] - x[i]
        z0, z1, a0, a1, b0, b1, c0 = z[i], z[i + 1], sx[i], sx[i + 1], sy[i], sy[i + 1], sxy[i]
        # the cell's left node column (j) is the previous cell's right one (j + 1)
        chk_l = z0[0] + z1[0] + a0[0] + a1[0] + b0[0] + b1[0]
        zl_min = _min(z0[0], z1[0])
        zl_max = _max(z0[0], z1[0])
        al = h * _max(abs(a0[0]), abs(a1[0]))
        bl = _max(abs(b0[0]), abs(b1[0]))
        c = 0
        for j in range(n):
            k = y[j + 1] - y[j]
            zr0 = z0[j + 1]
            zr1 = z1[j + 1]
            # NaN in any of the cell's data (a sum of finite values never is NaN) counts the
            # cell: _min/_max do not propagate NaN
            chk_r = zr0 + zr1 + a0[j + 1] + a1[j + 1] + b0[j + 1] + b1[j + 1]
            chk = chk_l + chk_r + c0[j]
            zr_min = _min(zr0, zr1)
            zr_max = _max(zr0, zr1)
            ar = h * _max(abs(a0[j + 1]), abs(a1[j + 1]))
            br = _max(abs(b0[j + 1]), abs(b1[j + 1]))
            fmin = _min(zl_min, zr_min)
            fmax = _max(zl_max, zr_max)
            e = a_b * _max(_max(al, ar), k * _max(bl, br)) + c_coef * abs(h * k * c0[j])
            e += slack * (_max(abs(fmin), abs(fmax)) + e)
            zl_min, zl_max, al, bl, chk_l = zr_min, zr_max, ar, br, chk_r
            if chk != chk or not (fmin - e >= tlo and fmax + e <= thi):
                c += 1
        count[i] = c
    return count


@njit(inline="always", cache=True, nogil=True)
def _cell_may_cross(z, sx, sy, sxy, i, j, h, k, tlo, thi, a_b, c_coef, slack):
    """The cheap bound of :func:`_rows_to_check` for one cell (True: compute its ordinates)."""
    f00, f01, f10, f11 = z[i, j], z[i, j + 1], z[i + 1, j], z[i + 1, j + 1]
    chk = (
        f00
        + f01
        + f10
        + f11
        + sx[i, j]
        + sx[i, j + 1]
        + sx[i + 1, j]
        + sx[i + 1, j + 1]
        + sy[i, j]
        + sy[i, j + 1]
        + sy[i + 1, j]
        + sy[i + 1, j + 1]
        + sxy[i, j]
    )
    fmin = _min(_min(f00, f01), _min(f10, f11))
    fmax = _max(_max(f00, f01), _max(f10, f11))
    a = h * _max(_max(abs(sx[i, j]), abs(sx[i, j + 1])), _max(abs(sx[i + 1, j]), abs(sx[i + 1, j + 1])))
    b = k * _max(_max(abs(sy[i, j]), abs(sy[i, j + 1])), _max(abs(sy[i + 1, j]), abs(sy[i + 1, j + 1])))
    e = a_b * _max(a, b) + c_coef * abs(h * k * sxy[i, j])
    e += slack * (_max(abs(fmin), abs(fmax)) + e)
    return chk != chk or not (fmin - e >= tlo and fmax + e <= thi)


@njit(cache=True, nogil=True, parallel=True)
def _range_kernel(x, y, z, sx, sy, sxy, L, rows, tlo, thi, a_b, c_coef, slack):
    """``(lo, hi)``: the extreme Bézier ordinates of the triangles that may reach below
    ``tlo`` or above ``thi``; ``(inf, -inf)`` if none may.

    The cheap bound picks the cell rows, then the cells, that need their ordinates:
    the rows are those where ``rows`` is nonzero (from :func:`rows_from_stats`), or, for
    an empty ``rows``, those :func:`_rows_to_check` counts.  The ordinates are computed
    exactly as the full pass computes them (the same operations in the same order:
    ``b = Σ_q L[r, q] d[q]``), so the extremes found are bit-identical to the full pass's
    wherever they lie beyond the thresholds.  ``tlo = inf, thi = -inf`` is the full pass.
    """
    m = x.shape[0] - 1
    n = y.shape[0] - 1
    full = not (tlo <= thi)
    if full:
        count = np.ones(m, np.int64)
    elif rows.shape[0] == m:
        count = rows
    else:
        count = _rows_to_check(x, y, z, sx, sy, sxy, tlo, thi, a_b, c_coef, slack)
    row_lo = np.full(m, np.inf)
    row_hi = np.full(m, -np.inf)
    for i in nb.prange(m):
        if count[i] == 0:
            continue
        h = x[i + 1] - x[i]
        d = np.empty(10)
        lo = np.inf
        hi = -np.inf
        for j in range(n):
            k = y[j + 1] - y[j]
            if full or _cell_may_cross(z, sx, sy, sxy, i, j, h, k, tlo, thi, a_b, c_coef, slack):
                for tri in range(2):
                    fill_local_data(z, sx, sy, sxy, i, j, h, k, tri, d)
                    for r in range(10):
                        b = 0.0
                        for q in range(10):
                            b += L[r, q] * d[q]
                        if b < lo:
                            lo = b
                        if b > hi:
                            hi = b
        row_lo[i] = lo
        row_hi[i] = hi
    lo = np.inf
    hi = -np.inf
    for i in range(m):
        if row_lo[i] < lo:
            lo = row_lo[i]
        if row_hi[i] > hi:
            hi = row_hi[i]
    return lo, hi


_range_launch = serialised(_range_kernel)

#: ``rows`` for :func:`_range_kernel` when there are no row statistics: its own cheap bound.
_NO_ROWS = np.zeros(0, np.int64)


def _range_pruned(x, y, z, sx, sy, sxy, L, tlo, thi, a_b, c_coef, slack, rows=_NO_ROWS):
    """:func:`_range_kernel` (contiguous float64 arrays), launched safely from any thread."""
    return _range_launch(x, y, z, sx, sy, sxy, L, rows, tlo, thi, a_b, c_coef, slack)


def _contiguous(arrays):
    return tuple(np.ascontiguousarray(a, dtype=np.float64) for a in arrays)


def row_bounds(x, y, stats) -> tuple[np.ndarray, np.ndarray]:
    """``(lo, hi)`` per cell row: the cheap bound of :func:`_cell_may_cross`, taken over the
    whole row, from the march's statistics (:data:`.recursion.ROW_STATS`); every ordinate of
    the row's triangles lies in ``[lo, hi]``.

    Every operand of the cell bound is replaced by its extreme over the row: the range of z
    over the two node rows, the largest |S10|, |S01| over them and |S11| over the lower one,
    the longest step ``k``.  Every operation of that bound is monotone in those operands (and
    rounding is monotone), so ``lo`` is at most, and ``hi`` at least, the bound of each cell.
    """
    zlo, zhi, a, b, c = stats
    h = np.diff(x)
    kmax = float(np.diff(y).max())
    fmin = np.minimum(zlo[:-1], zlo[1:])
    fmax = np.maximum(zhi[:-1], zhi[1:])
    e = _A_B * np.maximum(h * np.maximum(a[:-1], a[1:]), kmax * np.maximum(b[:-1], b[1:])) + _C * (h * kmax * c[:-1])
    e = e + _SLACK * (np.maximum(np.abs(fmin), np.abs(fmax)) + e)
    return fmin - e, fmax + e


def rows_from_stats(x, y, stats, tlo: float, thi: float) -> np.ndarray:
    """Per cell row, 1 where :func:`row_bounds` may leave ``[tlo, thi]`` (int64, length m):
    the rows marked contain every cell :func:`_rows_to_check` counts, and
    :func:`_range_kernel` checks each cell of them."""
    lo, hi = row_bounds(x, y, stats)
    return ((lo < tlo) | (hi > thi)).astype(np.int64)


def surface_range(x, y, z, sx, sy, sxy) -> tuple[float, float]:
    """``(lo, hi)`` with ``lo <= S <= hi`` on the whole grid: the extreme Bézier ordinates.

    Exact bounds (the convex hull property); equal to ``min``/``max`` of
    :meth:`TriSpline.bezier_ordinates` without building that array (every triangle's
    ordinates, one parallel compiled pass).
    """
    lo, hi = _range_pruned(*_contiguous((x, y, z, sx, sy, sxy)), _ORDINATES, np.inf, -np.inf, _A_B, _C, _SLACK)
    return float(lo), float(hi)


def overshoot(x, y, z, sx, sy, sxy, data=None, stats=None) -> float:
    """How far the surface leaves the range of ``data`` (default ``z``), as a fraction of that range.

    ``max(min(data) − min S, max S − max(data), 0) / ptp(data)`` with min S and
    max S bounded by :func:`surface_range` (so this is an upper bound of the
    true overshoot; 0 means the surface stays inside the data's range).  NaN in
    ``data`` is ignored; constant data give 0 or ``inf``.  ``stats``: the march's
    row statistics of these (finite) parameters (:data:`.recursion.ROW_STATS`), which
    spare a pass over the arrays; used only with ``data=None``.
    """
    if data is None and stats is not None:
        dmin, dmax = float(stats[0].min()), float(stats[1].max())
        rows = rows_from_stats(x, y, stats, dmin, dmax)
    else:
        data = z if data is None else data
        dmin, dmax = float(np.nanmin(data)), float(np.nanmax(data))
        rows = _NO_ROWS
    # Only ordinates beyond [dmin, dmax] change the result: the compiled pass computes
    # them exactly where a cheap bound says they may lie (bit-identical to the full pass).
    lo, hi = _range_pruned(*_contiguous((x, y, z, sx, sy, sxy)), _ORDINATES, dmin, dmax, _A_B, _C, _SLACK, rows)
    lo, hi = float(lo), float(hi)
    excess = max(dmin - lo, hi - dmax, 0.0)
    span = dmax - dmin
    if span > 0:
        return excess / span
    return 0.0 if excess <= 1e-12 * max(abs(dmax), 1e-300) else math.inf


def warn_if_ringing(x, y, z, sx, sy, sxy, *, stats=None, stacklevel: int = 2) -> float:
    """The overshoot of a recursion fit; warns (:class:`RecursionRingingWarning`) above the threshold.
    ``stats``: the march's row statistics (see :func:`overshoot`)."""
    value = overshoot(x, y, z, sx, sy, sxy, stats=stats)
    if value > RINGING_THRESHOLD:
        warnings.warn(
            f"the recursion's surface overshoots the data range by {value:.1%} (more than "
            f"{RINGING_THRESHOLD:.0%}): the paper's recursion carries errors in the data and in its boundary "
            f"estimate across the grid without decay, so it rings on measured, noisy or very coarse grids; "
            f"use {RINGING_ADVICE} for them",
            RecursionRingingWarning,
            stacklevel=stacklevel + 1,
        )
    return value
