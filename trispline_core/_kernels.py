"""Compiled kernels (numba): the marching recursion and patch evaluation.

These are the hot loops behind :mod:`._recursion` and :class:`TriSpline`.
Every kernel is compiled once and cached on disk (``cache=True``), so a fresh
process loads machine code instead of compiling.  The tests check each
kernel against a straightforward Python loop of the paper's formulas.
"""

from __future__ import annotations

import numba as nb
import numpy as np

_JIT = dict(cache=True, nogil=True, error_model="numpy")


# --------------------------------------------------------------------------- recursion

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


# --------------------------------------------------------------------------- evaluation

@nb.njit(inline="always", **_JIT)
def _locate(nodes, q, uniform):
    """Index of the cell holding ``q`` (clamped to the first/last cell)."""
    last = nodes.shape[0] - 2
    if uniform:
        c = int((q - nodes[0]) / (nodes[last + 1] - nodes[0]) * (last + 1))
        c = min(max(c, 0), last)
        # one correction step for rounding at cell borders
        if q < nodes[c] and c > 0:
            c -= 1
        elif q > nodes[c + 1] and c < last:
            c += 1
        return c
    lo = 0
    hi = last
    while lo < hi:
        mid = (lo + hi + 1) >> 1
        if nodes[mid] <= q:
            lo = mid
        else:
            hi = mid - 1
    return lo


@nb.njit(inline="always", **_JIT)
def _local(x, y, z, sx, sy, sxy, i, j, xq, yq):
    """Local data of the triangle holding (xq, yq) in cell (i, j).

    Returns ``(s, t, h_s, h_t, first, F0, F1, F2, A0, A1, A2, B0, B1, B2, C)`` with
    ``first`` True for triangle I, where ``(s, t) = (u, v)``; for triangle II
    ``(s, t) = (v, u)``.
    """
    h = x[i + 1] - x[i]
    k = y[j + 1] - y[j]
    u = (xq - x[i]) / h
    v = (yq - y[j]) / k
    C = h * k * sxy[i, j]
    if v >= u:
        return (u, v, h, k, True, z[i, j], z[i, j + 1], z[i + 1, j + 1],
                h * sx[i, j], h * sx[i, j + 1], h * sx[i + 1, j + 1],
                k * sy[i, j], k * sy[i, j + 1], k * sy[i + 1, j + 1], C)
    return (v, u, k, h, False, z[i, j], z[i + 1, j], z[i + 1, j + 1],
            k * sy[i, j], k * sy[i + 1, j], k * sy[i + 1, j + 1],
            h * sx[i, j], h * sx[i + 1, j], h * sx[i + 1, j + 1], C)


@nb.njit(inline="always", **_JIT)
def _derivative(ns, nt, s, t, hs, ht, F0, F1, F2, A0, A1, A2, B0, B1, B2, C):
    """∂^(ns+nt) P / ∂s^ns ∂t^nt, divided by hs^ns ht^nt (so: a derivative in x, y).

    ``P(s, t) = F0 + A0 s + B0 t + c20 s² + C s t + c02 t² + c30 s³ + c21 s² t
    + c12 s t² + c03 t³`` with the coefficients of ``_patches.MONOMIALS``.
    """
    c20 = -3 * F1 + 3 * F2 - 2 * A0 - A2 + B1 - B2 - C
    c02 = -3 * F0 + 3 * F1 - 2 * B0 - B1
    c30 = 2 * F1 - 2 * F2 + A1 + A2
    c21 = 2 * A0 - 2 * A1 - B1 + B2 + C
    c12 = -A0 + A1 - C
    c03 = 2 * F0 - 2 * F1 + B0 + B1
    if ns == 0 and nt == 0:
        return F0 + s * (A0 + s * (c20 + s * c30)) + t * (B0 + t * (c02 + t * c03)) \
            + s * t * (C + s * c21 + t * c12)
    if ns == 1 and nt == 0:
        return (A0 + s * (2 * c20 + 3 * s * c30) + t * (C + 2 * s * c21 + t * c12)) / hs
    if ns == 0 and nt == 1:
        return (B0 + t * (2 * c02 + 3 * t * c03) + s * (C + s * c21 + 2 * t * c12)) / ht
    if ns == 2:
        return (2 * c20 + 6 * s * c30 + 2 * t * c21) / (hs * hs)
    if nt == 2:
        return (2 * c02 + 6 * t * c03 + 2 * s * c12) / (ht * ht)
    return (C + 2 * s * c21 + 2 * t * c12) / (hs * ht)


@nb.njit(inline="always", **_JIT)
def _value_at(x, y, z, sx, sy, sxy, i, j, xp, yp, nu_x, nu_y):
    s, t, hs, ht, first, F0, F1, F2, A0, A1, A2, B0, B1, B2, C = _local(
        x, y, z, sx, sy, sxy, i, j, xp, yp)
    if first:
        return _derivative(nu_x, nu_y, s, t, hs, ht, F0, F1, F2, A0, A1, A2, B0, B1, B2, C)
    return _derivative(nu_y, nu_x, s, t, hs, ht, F0, F1, F2, A0, A1, A2, B0, B1, B2, C)


@nb.njit(parallel=True, **_JIT)
def evaluate(x, y, z, sx, sy, sxy, xq, yq, nu_x, nu_y, ux, uy, out):
    """``out[p] = ∂^(nu_x+nu_y) S / ∂x^nu_x ∂y^nu_y`` at ``(xq[p], yq[p])``.

    Points are assumed inside the grid (or extrapolation wanted); NaN in gives
    NaN out.
    """
    for p in nb.prange(xq.shape[0]):
        xp = xq[p]
        yp = yq[p]
        if not (np.isfinite(xp) and np.isfinite(yp)):
            out[p] = np.nan
            continue
        out[p] = _value_at(x, y, z, sx, sy, sxy, _locate(x, xp, ux), _locate(y, yp, uy),
                           xp, yp, nu_x, nu_y)


@nb.njit(parallel=True, **_JIT)
def evaluate_grid(x, y, z, sx, sy, sxy, xq, yq, nu_x, nu_y, ux, uy, out):
    """``out[a, b]`` = the derivative at ``(xq[a], yq[b])``: cells located once per axis."""
    jq = np.empty(yq.shape[0], dtype=np.int64)
    for b in range(yq.shape[0]):
        jq[b] = _locate(y, yq[b], uy) if np.isfinite(yq[b]) else -1
    for a in nb.prange(xq.shape[0]):
        xp = xq[a]
        if not np.isfinite(xp):
            out[a, :] = np.nan
            continue
        i = _locate(x, xp, ux)
        for b in range(yq.shape[0]):
            if jq[b] < 0:
                out[a, b] = np.nan
            else:
                out[a, b] = _value_at(x, y, z, sx, sy, sxy, i, jq[b], xp, yq[b], nu_x, nu_y)


@nb.njit(parallel=True, **_JIT)
def evaluate_with_gradient(x, y, z, sx, sy, sxy, xq, yq, ux, uy, out):
    """``out[0] = S``, ``out[1] = ∂S/∂x``, ``out[2] = ∂S/∂y`` in one pass."""
    for p in nb.prange(xq.shape[0]):
        xp = xq[p]
        yp = yq[p]
        if not (np.isfinite(xp) and np.isfinite(yp)):
            out[0, p] = np.nan
            out[1, p] = np.nan
            out[2, p] = np.nan
            continue
        i = _locate(x, xp, ux)
        j = _locate(y, yp, uy)
        s, t, hs, ht, first, F0, F1, F2, A0, A1, A2, B0, B1, B2, C = _local(
            x, y, z, sx, sy, sxy, i, j, xp, yp)
        c20 = -3 * F1 + 3 * F2 - 2 * A0 - A2 + B1 - B2 - C
        c02 = -3 * F0 + 3 * F1 - 2 * B0 - B1
        c30 = 2 * F1 - 2 * F2 + A1 + A2
        c21 = 2 * A0 - 2 * A1 - B1 + B2 + C
        c12 = -A0 + A1 - C
        c03 = 2 * F0 - 2 * F1 + B0 + B1
        out[0, p] = F0 + s * (A0 + s * (c20 + s * c30)) + t * (B0 + t * (c02 + t * c03)) \
            + s * t * (C + s * c21 + t * c12)
        ds = (A0 + s * (2 * c20 + 3 * s * c30) + t * (C + 2 * s * c21 + t * c12)) / hs
        dt = (B0 + t * (2 * c02 + 3 * t * c03) + s * (C + s * c21 + 2 * t * c12)) / ht
        if first:
            out[1, p] = ds
            out[2, p] = dt
        else:
            out[1, p] = dt
            out[2, p] = ds
