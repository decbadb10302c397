"""The paper's recursion: node parameters from boundary data, without solving.

Theorem (Li & Wang 2001).  S is globally C¹ when, for i = 1…m, j = 1…n,

    S11(i,j) = 3 (f_ij − f_{i−1,j} + f_{i−1,j−1} − f_{i,j−1}) / (h_i k_j)
               − S11(i−1,j−1) − ½ S11(i,j−1) − ½ S11(i−1,j)
    S01(i,j) = S01(i−1,j) + ½ h_i [S11(i,j) + S11(i−1,j)]      (i = 1…m, j = 0…n)
    S10(i,j) = S10(i,j−1) + ½ k_j [S11(i,j) + S11(i,j−1)]      (i = 0…m, j = 1…n)

starting from S10, S11 on the bottom line y = y_0 and S01, S11 on the left
line x = x_0.  Marching column by column or row by row performs exactly the
same floating-point operations, so both orders give identical numbers.

:func:`march` is the fast path (the compiled kernels :func:`march_columns` and
:func:`march_rows`, cached on disk); :func:`march_reference` is the same
theorem as a plain Python loop, kept as the test oracle.

Each marching kernel also fills, per node row ``x = x_i``, the five numbers of
:data:`ROW_STATS` (the range of z and the largest |S10|, |S01|, |S11|), folded
into the march while the row is in cache: :mod:`.ringing` bounds the surface
cell row by cell row from them instead of passing over the four arrays again.
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from .._validation import _EXPONENT as _INF  # the bits of inf: ±inf and NaN have `bits & _MAGNITUDE` >= it
from .._validation import _MAGNITUDE, check_choice  # all bits but the sign: magnitudes ordered as integers
from ..compiled import njit
from .boundary import resolve_boundary

__all__ = ["fit_recursion", "march", "march_reference", "march_columns", "march_rows", "ORDERS", "ROW_STATS"]

ORDERS = ("columns", "rows")

_JIT = dict(cache=True, nogil=True, error_model="numpy")

#: What the rows of the marching kernels' ``stats`` hold, per node row i (``stats[:, i]``).
ROW_STATS = ("min z", "max z", "max |sx|", "max |sy|", "max |sxy|")


# --------------------------------------------------------------------------- compiled kernels


@njit(inline="always", **_JIT)
def _twist(z, sxy, i, j, h, k):
    """Theorem, first line: S11(i, j) from the three twists behind it.

    The twist below, ``S11(i, j−1)``, is subtracted last: marching by columns it
    is the value computed one step before, so the dependency chain between steps
    is one multiply and one subtract (twice as fast as the paper's order of terms).
    Both marching orders use this same expression, so they agree bit for bit.
    """
    return (
        (3.0 * (z[i, j] - z[i - 1, j] + z[i - 1, j - 1] - z[i, j - 1]) / (h * k) - sxy[i - 1, j - 1])
        - 0.5 * sxy[i - 1, j]
    ) - 0.5 * sxy[i, j - 1]


@njit(inline="always", **_JIT)
def _magnitude(bits):
    """``max |v|`` over a row of float64 bits, as bits, found on the integers (one vectorised
    pass; at least :data:`_INF` exactly when the row holds ±inf or NaN)."""
    best = np.uint64(0)
    for j in range(bits.shape[0]):
        v = bits[j] & _MAGNITUDE
        best = v if v > best else best
    return best


@njit(cache=True, nogil=True, fastmath=True)
def _range(row):
    """``(min, max)`` of a row of finite values (``fastmath`` runs the reductions in SIMD
    lanes, where min and max are exact in any order; meaningless if the row holds NaN)."""
    lo = np.inf
    hi = -np.inf
    for j in range(row.shape[0]):
        lo = min(lo, row[j])
        hi = max(hi, row[j])
    return lo, hi


@njit(inline="always", **_JIT)
def _row_stats(z, syb, tb, stats, bits, i):
    """Statistics of node row ``i`` but its |S10| (z range, max |S01|, max |S11|; ``bits`` is
    ``stats`` viewed as uint64); returns the larger magnitude, as bits (at least
    :data:`_INF` when one of those parameters is not finite)."""
    lo, hi = _range(z[i])
    stats[0, i] = lo
    stats[1, i] = hi
    b = _magnitude(syb[i])
    c = _magnitude(tb[i])
    bits[3, i] = b
    bits[4, i] = c
    return max(b, c)


@njit(inline="always", **_JIT)
def _sx_stat(sxb, bits, i):
    """max |S10| of node row ``i`` into ``bits``; returns it (as bits)."""
    a = _magnitude(sxb[i])
    bits[2, i] = a
    return a


@njit(**_JIT)
def node_row_stats(z, sx, sy, sxy, stats):
    """Fill ``stats`` (``(5, m+1)``, rows :data:`ROW_STATS`) from finished parameter arrays;
    returns whether every parameter is finite."""
    bits = stats.view(np.uint64)
    sxb, syb, tb = sx.view(np.uint64), sy.view(np.uint64), sxy.view(np.uint64)
    big = np.uint64(0)
    for i in range(z.shape[0]):
        big = max(big, max(_row_stats(z, syb, tb, stats, bits, i), _sx_stat(sxb, bits, i)))
    return big < _INF


@njit(**_JIT)
def march_columns(x, y, z, sx, sy, sxy, stats):
    """March column by column (x = x_1, x_2, …), filling sx, sy, sxy in place.

    On entry ``sx[:, 0], sxy[:, 0]`` (bottom line) and ``sy[0, :], sxy[0, :]``
    (left line) hold the boundary data.  Returns whether every entry of sx, sy,
    sxy came out finite, and fills ``stats`` (``(5, m+1)`` float64, :data:`ROW_STATS`)
    as each node row is finished; the largest magnitudes found there on the float's
    bits also tell whether the row is finite, so the check costs nothing more.

    One pass per grid line ``x = x_i``: its twists, its S01 and the S10 of the line
    before (now final) are computed together, so each array is streamed once; the
    twist chain along the line and the S10 running sum are independent dependency
    chains that overlap.  Every value is the theorem's expression, in the same
    order of operations as :func:`march_rows`: ``½ h`` and ``½ k`` are exact
    (a power of two), so ``0.5 * h * a`` is ``(½ h) · a`` either way.
    """
    m = x.shape[0] - 1
    n = y.shape[0] - 1
    k = np.empty(n + 1)
    half_k = np.empty(n + 1)
    k[0] = 0.0
    half_k[0] = 0.0
    for j in range(1, n + 1):
        k[j] = y[j] - y[j - 1]
        half_k[j] = 0.5 * k[j]
    bits = stats.view(np.uint64)
    sxb, syb, tb = sx.view(np.uint64), sy.view(np.uint64), sxy.view(np.uint64)
    big = _row_stats(z, syb, tb, stats, bits, 0)
    for i in range(1, m + 1):
        h = x[i] - x[i - 1]
        half_h = 0.5 * h
        z1 = z[i]
        z0 = z[i - 1]
        t1 = sxy[i]
        t0 = sxy[i - 1]
        sy1 = sy[i]
        sy0 = sy[i - 1]
        sx0 = sx[i - 1]
        sy1[0] = sy0[0] + half_h * (t1[0] + t0[0])
        below = t1[0]
        run = sx0[0]
        for j in range(1, n + 1):
            t = ((3.0 * (z1[j] - z0[j] + z0[j - 1] - z1[j - 1]) / (h * k[j]) - t0[j - 1]) - 0.5 * t0[j]) - 0.5 * below
            t1[j] = t
            below = t
            sy1[j] = sy0[j] + half_h * (t + t0[j])
            run = run + half_k[j] * (t0[j] + t0[j - 1])
            sx0[j] = run
        # row i is final now, and S10 of row i − 1: their statistics while they are in cache
        big = max(big, max(_row_stats(z, syb, tb, stats, bits, i), _sx_stat(sxb, bits, i - 1)))
    t1 = sxy[m]
    sx1 = sx[m]
    for j in range(1, n + 1):
        sx1[j] = sx1[j - 1] + half_k[j] * (t1[j] + t1[j - 1])
    return max(big, _sx_stat(sxb, bits, m)) < _INF


@njit(**_JIT)
def march_rows(x, y, z, sx, sy, sxy, stats):
    """March row by row (y = y_1, y_2, …); the same arithmetic as :func:`march_columns`
    (the same expressions on the same operands), so the same numbers, bit for bit.
    Returns whether every entry of sx, sy, sxy came out finite; fills ``stats`` as
    :func:`march_columns` does (one pass after the march)."""
    m = x.shape[0] - 1
    n = y.shape[0] - 1
    for j in range(1, n + 1):
        k = y[j] - y[j - 1]
        for i in range(1, m + 1):
            sxy[i, j] = _twist(z, sxy, i, j, x[i] - x[i - 1], k)
        for i in range(m + 1):
            sx[i, j] = sx[i, j - 1] + 0.5 * k * (sxy[i, j] + sxy[i, j - 1])
        for i in range(1, m + 1):
            sy[i, j - 1] = sy[i - 1, j - 1] + 0.5 * (x[i] - x[i - 1]) * (sxy[i, j - 1] + sxy[i - 1, j - 1])
    for i in range(1, m + 1):
        sy[i, n] = sy[i - 1, n] + 0.5 * (x[i] - x[i - 1]) * (sxy[i, n] + sxy[i - 1, n])
    return node_row_stats(z, sx, sy, sxy, stats)


def _start(x, y, sx_bottom, sxy_bottom, sy_left, sxy_left):
    shape = (len(x), len(y))
    sx = np.empty(shape)
    sy = np.empty(shape)
    sxy = np.empty(shape)
    sx[:, 0] = sx_bottom
    sxy[:, 0] = sxy_bottom
    sy[0, :] = sy_left
    sxy[0, :] = sxy_left
    return sx, sy, sxy


def march(x, y, z, sx_bottom, sxy_bottom, sy_left, sxy_left, order: Literal["columns", "rows"] = "columns"):
    """Node parameters ``(sx, sy, sxy)``, each ``(m+1, n+1)``, by the recursion.

    Inputs must already be validated float64 arrays (see :class:`TriSpline`).
    """
    return _march(x, y, z, sx_bottom, sxy_bottom, sy_left, sxy_left, order)[:3]


def _march(x, y, z, sx_bottom, sxy_bottom, sy_left, sxy_left, order):
    """:func:`march`, whether every parameter came out finite and the node rows' statistics
    (:data:`ROW_STATS`): ``(sx, sy, sxy, finite, stats)``."""
    sx, sy, sxy = _start(x, y, sx_bottom, sxy_bottom, sy_left, sxy_left)
    stats = np.empty((len(ROW_STATS), len(x)))
    kernel = march_columns if order == "columns" else march_rows
    finite = kernel(x, y, z, sx, sy, sxy, stats)
    return sx, sy, sxy, bool(finite), stats


def fit_recursion(x, y, z, *, boundary="auto", order: str | None = None):
    """The recursion from the user's options: ``(order, boundary, sx, sy, sxy, finite, stats)``.

    ``x, y, z`` must already be validated; ``order`` is ``'columns'`` (the default,
    also for None) or ``'rows'``, ``boundary`` anything :func:`.boundary.resolve_boundary`
    takes.  Returns the order and the boundary data actually used with the node
    parameters, and whether every parameter came out finite (found by the marching
    kernel itself, so the caller needs no pass of its own over the three arrays;
    a non-finite ``z`` makes a non-finite twist, so it is caught too), and the node rows'
    statistics (:data:`ROW_STATS`, meaningful when every parameter is finite) for
    :func:`.ringing.overshoot`.
    """
    order = check_choice("columns" if order is None else order, "order", ORDERS)
    b = resolve_boundary(boundary, x, y, z)
    sx, sy, sxy, finite, stats = _march(x, y, z, b["sx_bottom"], b["sxy_bottom"], b["sy_left"], b["sxy_left"], order)
    return order, b, sx, sy, sxy, finite, stats


def march_reference(x, y, z, sx_bottom, sxy_bottom, sy_left, sxy_left):
    """The theorem's three lines as a Python loop (slow; the tests' oracle)."""
    m, n = len(x) - 1, len(y) - 1
    sx, sy, sxy = _start(x, y, sx_bottom, sxy_bottom, sy_left, sxy_left)
    for i in range(1, m + 1):
        for j in range(1, n + 1):
            h, k = x[i] - x[i - 1], y[j] - y[j - 1]
            sxy[i, j] = (
                3 * (z[i, j] - z[i - 1, j] + z[i - 1, j - 1] - z[i, j - 1]) / (h * k)
                - sxy[i - 1, j - 1]
                - 0.5 * sxy[i, j - 1]
                - 0.5 * sxy[i - 1, j]
            )
    for j in range(n + 1):
        for i in range(1, m + 1):
            sy[i, j] = sy[i - 1, j] + 0.5 * (x[i] - x[i - 1]) * (sxy[i, j] + sxy[i - 1, j])
    for i in range(m + 1):
        for j in range(1, n + 1):
            sx[i, j] = sx[i, j - 1] + 0.5 * (y[j] - y[j - 1]) * (sxy[i, j] + sxy[i, j - 1])
    return sx, sy, sxy
