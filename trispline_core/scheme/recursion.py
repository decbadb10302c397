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
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from .._validation import check_choice
from ..compiled import njit
from .boundary import resolve_boundary

__all__ = ["fit_recursion", "march", "march_reference", "march_columns", "march_rows", "ORDERS"]

ORDERS = ("columns", "rows")

_JIT = dict(cache=True, nogil=True, error_model="numpy")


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
def _row_finite(a, i):
    """Whether every entry of row ``i`` of ``a`` is finite (one vectorised pass over the row)."""
    ok = True
    for j in range(a.shape[1]):
        ok &= abs(a[i, j]) < np.inf  # False for ±inf and NaN
    return ok


@njit(inline="always", **_JIT)
def _all_finite(a):
    ok = True
    for i in range(a.shape[0]):
        ok &= _row_finite(a, i)
    return ok


@njit(**_JIT)
def march_columns(x, y, z, sx, sy, sxy):
    """March column by column (x = x_1, x_2, …), filling sx, sy, sxy in place.

    On entry ``sx[:, 0], sxy[:, 0]`` (bottom line) and ``sy[0, :], sxy[0, :]``
    (left line) hold the boundary data.  Returns whether every entry of sx, sy,
    sxy came out finite.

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
    finite = _row_finite(sy, 0) & _row_finite(sxy, 0)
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
        finite &= _row_finite(sxy, i) & _row_finite(sy, i) & _row_finite(sx, i - 1)
    t1 = sxy[m]
    sx1 = sx[m]
    for j in range(1, n + 1):
        sx1[j] = sx1[j - 1] + half_k[j] * (t1[j] + t1[j - 1])
    return finite & _row_finite(sx, m)


@njit(**_JIT)
def march_rows(x, y, z, sx, sy, sxy):
    """March row by row (y = y_1, y_2, …); the same arithmetic as :func:`march_columns`
    (the same expressions on the same operands), so the same numbers, bit for bit.
    Returns whether every entry of sx, sy, sxy came out finite."""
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
    return _all_finite(sx) & _all_finite(sy) & _all_finite(sxy)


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
    """:func:`march` and whether every parameter came out finite: ``(sx, sy, sxy, finite)``."""
    sx, sy, sxy = _start(x, y, sx_bottom, sxy_bottom, sy_left, sxy_left)
    kernel = march_columns if order == "columns" else march_rows
    finite = kernel(x, y, z, sx, sy, sxy)
    return sx, sy, sxy, bool(finite)


def fit_recursion(x, y, z, *, boundary="auto", order: str | None = None):
    """The recursion from the user's options: ``(order, boundary, sx, sy, sxy, finite)``.

    ``x, y, z`` must already be validated; ``order`` is ``'columns'`` (the default,
    also for None) or ``'rows'``, ``boundary`` anything :func:`.boundary.resolve_boundary`
    takes.  Returns the order and the boundary data actually used with the node
    parameters, and whether every parameter came out finite (found by the marching
    kernel itself, so the caller needs no pass of its own over the three arrays;
    a non-finite ``z`` makes a non-finite twist, so it is caught too).
    """
    order = check_choice("columns" if order is None else order, "order", ORDERS)
    b = resolve_boundary(boundary, x, y, z)
    sx, sy, sxy, finite = _march(x, y, z, b["sx_bottom"], b["sxy_bottom"], b["sy_left"], b["sxy_left"], order)
    return order, b, sx, sy, sxy, finite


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
