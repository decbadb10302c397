"""The generalised march: the C¹ space (node values fixed) as an affine map of its seeds.

The C¹ space (node values fixed) is parametrised by its 3m + 3n + 2 free side
values q through a *generalised march*: the paper's recursion in the interior
plus the freedoms that the recursion's extra boundary equations take away.
Unknowns are ``sx = S10``, ``sy = S01`` at the nodes and the twist ``t`` of each
cell; the exact C¹ conditions are (derived symbolically from the patches; the
tests check the march against :func:`.energy.c1_rows` and :func:`.energy.twist_map`)

* (5) vertical edge ``x = x_i`` from node (i, j) up, ``i = 1…m−1, j = 0…n−1``:
  ``sy(i,j) = sy(i−1,j) + ½ h_i (t(i−1,j) + t(i,j))``;
* (6) horizontal edge ``y = y_j`` from node (i, j) right, ``i = 0…m−1, j = 1…n−1``:
  ``sx(i,j) = sx(i,j−1) + ½ k_j (t(i,j−1) + t(i,j))``;
* (7) diagonal of cell (i−1, j−1), ``i = 1…m, j = 1…n``:
  ``sx(i,j)/k_j + sy(i,j)/h_i = R(i,j) := 3 Δf/(h_i k_j) + sx(i,j−1)/k_j + sy(i−1,j)/h_i − t(i−1,j−1)``.

Marching column by column, every node is solved from nodes already known:

* interior node (``0 < i < m, 0 < j < n``): (5), (6), (7) give the paper's twist
  ``t(i,j) = 3Δf/(hk) − t(i−1,j−1) − ½ t(i,j−1) − ½ t(i−1,j)`` (the S10 and S01
  terms of (7) cancel against (5) and (6), so the twists need nothing else),
  then sy by (5) and sx by (6);
* bottom row: ``sx(i,0)``, ``t(i,0)`` free, sy by (5); ``sy(0,0), sy(m,0)`` free too;
* left column: ``sy(0,j)``, ``t(0,j)`` free, sx by (6); ``sx(0,n)`` free;
* right column ``(m, j), j ≥ 1``: ``sx(m,j)`` free, ``sy(m,j)`` by (7);
* top row ``(i, n), 0 < i < m``: ``sy(i,n)`` free, ``sx(i,n)`` by (7).

So ``p = march(z, q)`` is affine, exactly C¹ and interpolating for *every* q,
``p = p0(z) + B q`` with ``B q = march(0, q)``.  The energy E of :mod:`.energy`
is minimised over q by conjugate gradients on ``Bᵀ H B q = −Bᵀ H p0`` with
matrix-free products: :func:`march_kernel`, :func:`march_adjoint` and the
per-triangle / per-edge energy kernel :func:`.energy_kernels.energy_apply` (no global
matrix); :mod:`.cg` runs them.
Prescribed side derivatives change the seeds and three rules of the march
(:class:`.seeds.Seeds`), never the interior, so slopes cost nothing extra.
"""

from __future__ import annotations

import numpy as np

from ..compiled import njit

__all__ = ["march_kernel", "march_adjoint", "steps", "left_column"]

_JIT = dict(cache=True, nogil=True, error_model="numpy")


@njit(inline="always", **_JIT)
def steps(y):
    """``k[j] = y[j] − y[j−1]`` for j ≥ 1 (``k[0]`` unused)."""
    n = y.shape[0] - 1
    k = np.empty(n + 1)
    for j in range(1, n + 1):
        k[j] = y[j] - y[j - 1]
    return k


@njit(inline="always", **_JIT)
def left_column(chain_left, k, sx, t):
    """The march's column 0: S10 up by (6) from the twists, or (S10 given on the left
    side) the twists from S10."""
    for j in range(1, k.shape[0] - 1):
        if chain_left:
            t[0, j] = 2.0 * (sx[0, j] - sx[0, j - 1]) / k[j] - t[0, j - 1]
        else:
            sx[0, j] = sx[0, j - 1] + 0.5 * k[j] * (t[0, j - 1] + t[0, j])


@njit(inline="always", **_JIT)
def _source(z, i, j, h, kj):
    """The data's term ``3 Δf / (h k)`` of the twist of cell (i−1, j−1)."""
    return 3.0 * (z[i, j] - z[i - 1, j] + z[i - 1, j - 1] - z[i, j - 1]) / (h * kj)


@njit(**_JIT)
def march_kernel(x, y, z, sx, sy, t, rules, source=True):
    """Fill the dependent node parameters in place (the seeds already set).

    ``t`` is ``(m+1, n+1)``; ``t[:m, :n]`` are the cell twists, the last row and
    column are left untouched.  ``z`` enters only through ``3Δf/(hk)`` (skipped
    with ``source=False``: the homogeneous march ``B q``).  ``rules`` is
    ``(chain_bottom, chain_left, swap_right, swap_top)`` of :class:`.seeds.Seeds`.

    In the interior the twists follow the paper's recursion alone (the S10 and S01
    terms of (7) cancel against (5) and (6)), so each column is three short loops:
    the twist chain (one multiply-add deep), S01 by (5) across and S10 by (6) up.
    """
    chain_bottom, chain_left, swap_right, swap_top = rules
    m = x.shape[0] - 1
    n = y.shape[0] - 1
    k = steps(y)
    a = np.zeros(n + 1)
    left_column(chain_left, k, sx, t)
    for i in range(1, m + 1):
        h = x[i] - x[i - 1]
        if i == m:
            for j in range(1, n + 1):
                r = sx[i, j - 1] / k[j] + sy[i - 1, j] / h - t[i - 1, j - 1]
                if source:
                    r += _source(z, i, j, h, k[j])
                if swap_right[j]:
                    sx[i, j] = k[j] * (r - sy[i, j] / h)
                else:
                    sy[i, j] = h * (r - sx[i, j] / k[j])
            break
        hh = 0.5 * h
        if chain_bottom:  # S01 given on the bottom side: (5) gives the twist instead
            t[i, 0] = 2.0 * (sy[i, 0] - sy[i - 1, 0]) / h - t[i - 1, 0]
        else:
            sy[i, 0] = sy[i - 1, 0] + hh * (t[i - 1, 0] + t[i, 0])
        if source:
            for j in range(1, n):
                a[j] = _source(z, i, j, h, k[j])
        prev = t[i, 0]
        for j in range(1, n):
            b = a[j] - t[i - 1, j - 1] - 0.5 * t[i - 1, j]
            prev = b - 0.5 * prev
            t[i, j] = prev
        for j in range(1, n):
            sy[i, j] = sy[i - 1, j] + hh * (t[i - 1, j] + t[i, j])
        acc = sx[i, 0]
        for j in range(1, n):
            acc += 0.5 * k[j] * (t[i, j - 1] + t[i, j])
            sx[i, j] = acc
        r = sx[i, n - 1] / k[n] + sy[i - 1, n] / h - t[i - 1, n - 1]
        if source:
            r += _source(z, i, n, h, k[n])
        if swap_top[i]:
            sy[i, n] = h * (r - sx[i, n] / k[n])
        else:
            sx[i, n] = k[n] * (r - sy[i, n] / h)


@njit(**_JIT)
def march_adjoint(x, y, gsx, gsy, gt, rules):
    """Transpose of the homogeneous march (z = 0), in place.

    On entry ``gsx, gsy, gt`` hold a gradient with respect to the marched
    parameters (``gt`` zero outside the cells); on exit their entries at the seed
    positions hold the gradient with respect to the seeds (the other entries are
    overwritten with intermediate values).  :func:`.gram.gram_kernel` is the same
    arithmetic, reorganised for speed.
    """
    chain_bottom, chain_left, swap_right, swap_top = rules
    m = x.shape[0] - 1
    n = y.shape[0] - 1
    k = steps(y)
    for i in range(m, 0, -1):
        h = x[i] - x[i - 1]
        if i == m:
            for j in range(n, 0, -1):
                if swap_right[j]:
                    gr = k[j] * gsx[i, j]
                    gsy[i, j] -= gr / h
                else:
                    gr = h * gsy[i, j]
                    gsx[i, j] -= gr / k[j]
                gsx[i, j - 1] += gr / k[j]
                gsy[i - 1, j] += gr / h
                gt[i - 1, j - 1] -= gr
            continue
        hh = 0.5 * h
        # top node: sx(i,n) = k (r − sy(i,n)/h) (or swapped), r = … + sx(i,n−1)/k + sy(i−1,n)/h − t(i−1,n−1)
        if swap_top[i]:
            gr = h * gsy[i, n]
            gsx[i, n] -= gr / k[n]
        else:
            gr = k[n] * gsx[i, n]
            gsy[i, n] -= gr / h
        gsx[i, n - 1] += gr / k[n]
        gsy[i - 1, n] += gr / h
        gt[i - 1, n - 1] -= gr
        # (6) up the column: sx(i,j) = sx(i,j−1) + k/2 (t(i,j−1) + t(i,j))
        acc = 0.0
        for j in range(n - 1, 0, -1):
            acc += gsx[i, j]
            c = 0.5 * k[j] * acc
            gt[i, j - 1] += c
            gt[i, j] += c
        gsx[i, 0] += acc
        # (5) across: sy(i,j) = sy(i−1,j) + h/2 (t(i−1,j) + t(i,j))
        for j in range(1, n):
            g = gsy[i, j]
            gsy[i - 1, j] += g
            gt[i - 1, j] += hh * g
            gt[i, j] += hh * g
        # the twist chain t(i,j) = a − t(i−1,j−1) − t(i−1,j)/2 − t(i,j−1)/2
        carry = 0.0
        for j in range(n - 1, 0, -1):
            gtw = gt[i, j] + carry
            gt[i - 1, j - 1] -= gtw
            gt[i - 1, j] -= 0.5 * gtw
            carry = -0.5 * gtw
        gt[i, 0] += carry
        # bottom node: sy(i,0) = sy(i−1,0) + h/2 (t(i−1,0) + t(i,0)), or the twist from it
        if chain_bottom:
            g = gt[i, 0]
            gsy[i, 0] += 2.0 * g / h
            gsy[i - 1, 0] -= 2.0 * g / h
            gt[i - 1, 0] -= g
        else:
            g = gsy[i, 0]
            gsy[i - 1, 0] += g
            gt[i - 1, 0] += hh * g
            gt[i, 0] += hh * g
    for j in range(n - 1, 0, -1):
        if chain_left:
            g = gt[0, j]
            gsx[0, j] += 2.0 * g / k[j]
            gsx[0, j - 1] -= 2.0 * g / k[j]
            gt[0, j - 1] -= g
        else:
            g = gsx[0, j]
            gsx[0, j - 1] += g
            gt[0, j - 1] += 0.5 * k[j] * g
            gt[0, j] += 0.5 * k[j] * g
