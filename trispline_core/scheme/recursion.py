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

import numba as nb
import numpy as np

from .._validation import check_choice
from .boundary import resolve_boundary

__all__ = ["fit_recursion", "march", "march_reference", "march_columns", "march_rows", "ORDERS"]

ORDERS = ("columns", "rows")

_JIT = dict(cache=True, nogil=True, error_model="numpy")


# --------------------------------------------------------------------------- compiled kernels

@nb.njit(inline="always", **_JIT)
def _twist(z, sxy, i, j, h, k):
    """Theorem, first line: S11(i, j) from the three twists behind it.

    The twist below, ``S11(i, j−1)``, is subtracted last: marching by columns it
    is the value computed one step before, so the dependency chain between steps
    is one multiply and one subtract (twice as fast as the paper's order of terms).
    Both marching orders use this same expression, so they agree bit for bit.
    """
    return (((3.0 * (z[i, j] - z[i - 1, j] + z[i - 1, j - 1] - z[i, j - 1]) / (h * k)
              - sxy[i - 1, j - 1]) - 0.5 * sxy[i - 1, j]) - 0.5 * sxy[i, j - 1])


@nb.njit(**_JIT)
def march_columns(x, y, z, sx, sy, sxy):
    """March column by column (x = x_1, x_2, …), filling sx, sy, sxy in place.

    On entry ``sx[:, 0], sxy[:, 0]`` (bottom line) and ``sy[0, :], sxy[0, :]``
    (left line) hold the boundary data.
    """
    m = x.shape[0] - 1
    n = y.shape[0] - 1
    for i in range(1, m + 1):
        h = x[i] - x[i - 1]
        for j in range(1, n + 1):
            sxy[i, j] = _twist(z, sxy, i, j, h, y[j] - y[j - 1])
        for j in range(n + 1):
            sy[i, j] = sy[i - 1, j] + 0.5 * h * (sxy[i, j] + sxy[i - 1, j])
        for j in range(1, n + 1):
            sx[i - 1, j] = sx[i - 1, j - 1] + 0.5 * (y[j] - y[j - 1]) * (sxy[i - 1, j] + sxy[i - 1, j - 1])
    for j in range(1, n + 1):
        sx[m, j] = sx[m, j - 1] + 0.5 * (y[j] - y[j - 1]) * (sxy[m, j] + sxy[m, j - 1])


@nb.njit(**_JIT)
def march_rows(x, y, z, sx, sy, sxy):
    """March row by row (y = y_1, y_2, …); the same arithmetic as :func:`march_columns`."""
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


def march(x, y, z, sx_bottom, sxy_bottom, sy_left, sxy_left,
          order: Literal["columns", "rows"] = "columns"):
    """Node parameters ``(sx, sy, sxy)``, each ``(m+1, n+1)``, by the recursion.

    Inputs must already be validated float64 arrays (see :class:`TriSpline`).
    """
    sx, sy, sxy = _start(x, y, sx_bottom, sxy_bottom, sy_left, sxy_left)
    kernel = march_columns if order == "columns" else march_rows
    kernel(x, y, z, sx, sy, sxy)
    return sx, sy, sxy


def fit_recursion(x, y, z, *, boundary="auto", order: str | None = None):
    """The recursion from the user's options: ``(order, boundary, sx, sy, sxy)``.

    ``x, y, z`` must already be validated; ``order`` is ``'columns'`` (the default,
    also for None) or ``'rows'``, ``boundary`` anything :func:`.boundary.resolve_boundary`
    takes.  Returns the order and the boundary data actually used with the node
    parameters.
    """
    order = check_choice("columns" if order is None else order, "order", ORDERS)
    b = resolve_boundary(boundary, x, y, z)
    sx, sy, sxy = march(x, y, z, b["sx_bottom"], b["sxy_bottom"], b["sy_left"], b["sxy_left"], order)
    return order, b, sx, sy, sxy


def march_reference(x, y, z, sx_bottom, sxy_bottom, sy_left, sxy_left):
    """The theorem's three lines as a Python loop (slow; the tests' oracle)."""
    m, n = len(x) - 1, len(y) - 1
    sx, sy, sxy = _start(x, y, sx_bottom, sxy_bottom, sy_left, sxy_left)
    for i in range(1, m + 1):
        for j in range(1, n + 1):
            h, k = x[i] - x[i - 1], y[j] - y[j - 1]
            sxy[i, j] = (3 * (z[i, j] - z[i - 1, j] + z[i - 1, j - 1] - z[i, j - 1]) / (h * k)
                         - sxy[i - 1, j - 1] - 0.5 * sxy[i, j - 1] - 0.5 * sxy[i - 1, j])
    for j in range(n + 1):
        for i in range(1, m + 1):
            sy[i, j] = sy[i - 1, j] + 0.5 * (x[i] - x[i - 1]) * (sxy[i, j] + sxy[i - 1, j])
    for i in range(m + 1):
        for j in range(1, n + 1):
            sx[i, j] = sx[i, j - 1] + 0.5 * (y[j] - y[j - 1]) * (sxy[i, j] + sxy[i, j - 1])
    return sx, sy, sxy
