"""The paper's recursion: node parameters from boundary data, without solving.

Theorem (Li & Wang 2001).  S is globally C¹ when, for i = 1…m, j = 1…n,

    S11(i,j) = 3 (f_ij − f_{i−1,j} + f_{i−1,j−1} − f_{i,j−1}) / (h_i k_j)
               − S11(i−1,j−1) − ½ S11(i,j−1) − ½ S11(i−1,j)
    S01(i,j) = S01(i−1,j) + ½ h_i [S11(i,j) + S11(i−1,j)]      (i = 1…m, j = 0…n)
    S10(i,j) = S10(i,j−1) + ½ k_j [S11(i,j) + S11(i,j−1)]      (i = 0…m, j = 1…n)

starting from S10, S11 on the bottom line y = y_0 and S01, S11 on the left
line x = x_0.  Marching column by column or row by row performs exactly the
same floating-point operations, so both orders give identical numbers.

:func:`march` is the fast path (compiled); :func:`march_reference` is the
same theorem as a plain Python loop, kept as the test oracle.
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from ..evaluator import kernels as _kernels

__all__ = ["march", "march_reference", "ORDERS"]

ORDERS = ("columns", "rows")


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
    kernel = _kernels.march_columns if order == "columns" else _kernels.march_rows
    kernel(x, y, z, sx, sy, sxy)
    return sx, sy, sxy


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
