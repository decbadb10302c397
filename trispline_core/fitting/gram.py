"""The preconditioner's Gram product ``Bᵀ W B q`` of the march, as one fast kernel.

:mod:`.cg` preconditions its conjugate gradients with an inner solve on
the Gram matrix of the (scaled) march, so this product runs some 4 000 times in a
1001²-node fit.  It is the arithmetic of ``march_kernel`` followed by
``march_adjoint`` (both in :mod:`.march`; the tests compare it with the dense
product), reorganised because both are bound by the latency of their
recurrences, not by memory:

* the three recurrences of a column (the twist chain, (5) across, (6) up) run in
  one loop over its rows (``_g_row``), and two neighbouring columns run in the
  same loop one row apart (column i + 1 at row j − 1 needs column i up to row
  j − 1 only), so four dependency chains overlap;
* the reverse sweep does the same (``_r_row``), with the gradients of S01 and of
  the twists of columns i, i − 1, i − 2 in three rotating rows (column c in row
  c % 3), since a column's gradient receives contributions only from itself and
  from the column to its right.

It may use fast-math (contraction, reassociation): a preconditioner only has to be
a fixed SPD operator.  The reorganisation is several times faster than the
straightforward version (``benchmarks/bench_noisy.py --iterative --huge`` times the
whole solve).
"""

from __future__ import annotations

import numpy as np

from ..compiled import njit
from .march import left_column, steps
from .seeds import SX, SY

__all__ = ["gram_kernel"]

_JIT = dict(cache=True, nogil=True, error_model="numpy")
_FAST = dict(_JIT, fastmath=True)


@njit(inline="always", **_FAST)
def _g_seed(i, kind, fj, col_ptr, col_idx, q, sx, sy, t):
    for p in range(col_ptr[i], col_ptr[i + 1]):
        a = col_idx[p]
        if kind[a] == SX:
            sx[i, fj[a]] = q[a]
        elif kind[a] == SY:
            sy[i, fj[a]] = q[a]
        else:
            t[i, fj[a]] = q[a]


@njit(inline="always", **_FAST)
def _g_bottom(i, h, chain_bottom, sy, t):
    if chain_bottom:
        t[i, 0] = 2.0 * (sy[i, 0] - sy[i - 1, 0]) / h - t[i - 1, 0]
    else:
        sy[i, 0] = sy[i - 1, 0] + 0.5 * h * (t[i - 1, 0] + t[i, 0])


@njit(inline="always", **_FAST)
def _g_row(i, j, hh, kj, sx, sy, t, prev, acc):
    """Twist, (5) and (6) at interior node (i, j); returns the chains' new values."""
    tw = (-t[i - 1, j - 1] - 0.5 * t[i - 1, j]) - 0.5 * prev
    t[i, j] = tw
    sy[i, j] = sy[i - 1, j] + hh * (t[i - 1, j] + tw)
    acc += 0.5 * kj * (prev + tw)
    sx[i, j] = acc
    return tw, acc


@njit(inline="always", **_FAST)
def _g_top(i, h, kn, n, swap, sx, sy, t):
    r = sx[i, n - 1] / kn + sy[i - 1, n] / h - t[i - 1, n - 1]
    if swap:
        sy[i, n] = h * (r - sx[i, n] / kn)
    else:
        sx[i, n] = kn * (r - sy[i, n] / h)


@njit(inline="always", **_FAST)
def _r_weigh(i, m, n, wx, wy, wtx, wty, sx, sy, t, gx, gy, gt):
    for j in range(n + 1):
        gx[j] = wx[i] * sx[i, j]
        gy[j] += wy[j] * sy[i, j]
    if i < m:
        for j in range(n):
            gt[j] += wtx[i] * wty[j] * t[i, j]


@njit(inline="always", **_FAST)
def _r_top(h, kn, n, swap, gx, gy, gyp, gtp):
    if swap:
        gr = h * gy[n]
        gx[n] -= gr / kn
    else:
        gr = kn * gx[n]
        gy[n] -= gr / h
    gx[n - 1] += gr / kn
    gyp[n] += gr / h
    gtp[n - 1] -= gr


@njit(inline="always", **_FAST)
def _r_row(j, hh, kj, gx, gy, gt, gyp, gtp, state):
    """Reverse of (6), (5) and the twist chain at row j of one column (descending j).

    ``state = (acc, carry, cnext, pend)`` comes from row j + 1: ``acc`` the running
    sum of the S10 gradients above (the transpose of (6)'s prefix sum), ``carry``
    what the twist chain passes down (−½ of the twist gradient above), ``cnext``
    (6)'s share for this row's twist from row j + 1, ``pend`` the twist gradient
    owed to the left column's row j (``t(i−1, j)`` enters the twist above).  Each
    entry of the left column's rows is written once, at its own j.
    """
    acc, carry, cnext, pend = state
    acc += gx[j]
    c = 0.5 * kj * acc
    g = gy[j]
    gyp[j] += g
    base = gt[j] + c + cnext + hh * g
    gtw = base + carry
    gtp[j] += hh * g - 0.5 * gtw + pend
    return acc, -0.5 * base - 0.5 * carry, c, -gtw


@njit(inline="always", **_FAST)
def _r_bottom(h, chain_bottom, gx, gy, gt, gyp, gtp, state):
    acc, carry, cnext, pend = state
    gtp[0] += pend
    gx[0] += acc
    gt[0] += cnext + carry
    if chain_bottom:
        g = gt[0]
        gy[0] += 2.0 * g / h
        gyp[0] -= 2.0 * g / h
        gtp[0] -= g
    else:
        g = gy[0]
        gyp[0] += g
        gtp[0] += 0.5 * h * g
        gt[0] += 0.5 * h * g


@njit(inline="always", **_FAST)
def _r_extract(i, kind, fj, col_ptr, col_idx, gx, gy, gt, out):
    for p in range(col_ptr[i], col_ptr[i + 1]):
        a = col_idx[p]
        if kind[a] == SX:
            out[a] = gx[fj[a]]
        elif kind[a] == SY:
            out[a] = gy[fj[a]]
        else:
            out[a] = gt[fj[a]]
    for j in range(gy.shape[0]):
        gy[j] = 0.0
        gt[j] = 0.0


@njit(**_FAST)
def gram_kernel(x, y, kind, fi, fj, col_ptr, col_idx, q, rules, weights, sx, sy, t, out):
    """``out = Bᵀ W B q`` (W = diag(wx_i, wy_j, wtx_i wty_j) on sx, sy and the cell
    twists) in one march and one reverse sweep.

    The same arithmetic as :func:`.march.march_kernel` followed by :func:`.march.march_adjoint`
    (the tests compare them), reorganised for speed, since both are bound by the
    latency of their recurrences: the three recurrences of a column (twists, (5) and
    (6)) run in one loop, and two neighbouring columns run in the same loop one row
    apart (column i + 1 at row j − 1 needs column i up to row j − 1 only), so four
    dependency chains overlap; the reverse sweep does the same with the columns'
    gradients in three rotating row buffers.  ``sx, sy, t`` are reused buffers,
    ``col_ptr, col_idx`` list the seeds of each column (a CSR index over ``fi``).
    """
    chain_bottom, chain_left, swap_right, swap_top = rules
    wx, wy, wtx, wty = weights
    m = x.shape[0] - 1
    n = y.shape[0] - 1
    k = steps(y)
    # ---------------------------------------------------------------- the march
    _g_seed(0, kind, fj, col_ptr, col_idx, q, sx, sy, t)
    left_column(chain_left, k, sx, t)
    i = 1
    while i < m:
        h = x[i] - x[i - 1]
        _g_seed(i, kind, fj, col_ptr, col_idx, q, sx, sy, t)
        _g_bottom(i, h, chain_bottom, sy, t)
        pa, aa = t[i, 0], sx[i, 0]
        if i + 1 < m:  # two columns, one row apart
            h2 = x[i + 1] - x[i]
            _g_seed(i + 1, kind, fj, col_ptr, col_idx, q, sx, sy, t)
            _g_bottom(i + 1, h2, chain_bottom, sy, t)
            pb, ab = t[i + 1, 0], sx[i + 1, 0]
            pa, aa = _g_row(i, 1, 0.5 * h, k[1], sx, sy, t, pa, aa)
            for j in range(2, n):
                pa, aa = _g_row(i, j, 0.5 * h, k[j], sx, sy, t, pa, aa)
                pb, ab = _g_row(i + 1, j - 1, 0.5 * h2, k[j - 1], sx, sy, t, pb, ab)
            pb, ab = _g_row(i + 1, n - 1, 0.5 * h2, k[n - 1], sx, sy, t, pb, ab)
            _g_top(i, h, k[n], n, swap_top[i], sx, sy, t)
            _g_top(i + 1, h2, k[n], n, swap_top[i + 1], sx, sy, t)
            i += 2
        else:
            for j in range(1, n):
                pa, aa = _g_row(i, j, 0.5 * h, k[j], sx, sy, t, pa, aa)
            _g_top(i, h, k[n], n, swap_top[i], sx, sy, t)
            i += 1
    _g_seed(m, kind, fj, col_ptr, col_idx, q, sx, sy, t)
    h = x[m] - x[m - 1]
    for j in range(1, n + 1):
        r = sx[m, j - 1] / k[j] + sy[m - 1, j] / h - t[m - 1, j - 1]
        if swap_right[j]:
            sx[m, j] = k[j] * (r - sy[m, j] / h)
        else:
            sy[m, j] = h * (r - sx[m, j] / k[j])
    # ---------------------------------------------------------------- the reverse sweep
    gx = np.empty((2, n + 1))
    gy = np.zeros((3, n + 1))  # column c's S01 and twist gradients in row c % 3
    gt = np.zeros((3, n + 1))
    _r_weigh(m, m, n, wx, wy, wtx, wty, sx, sy, t, gx[0], gy[m % 3], gt[m % 3])
    for j in range(n, 0, -1):
        a = gx[0]
        if swap_right[j]:
            gr = k[j] * a[j]
            gy[m % 3, j] -= gr / h
        else:
            gr = h * gy[m % 3, j]
            a[j] -= gr / k[j]
        a[j - 1] += gr / k[j]
        gy[(m - 1) % 3, j] += gr / h
        gt[(m - 1) % 3, j - 1] -= gr
    _r_extract(m, kind, fj, col_ptr, col_idx, gx[0], gy[m % 3], gt[m % 3], out)
    i = m - 1
    while i > 0:
        h = x[i] - x[i - 1]
        ca, pa_ = i % 3, (i - 1) % 3
        _r_weigh(i, m, n, wx, wy, wtx, wty, sx, sy, t, gx[0], gy[ca], gt[ca])
        _r_top(h, k[n], n, swap_top[i], gx[0], gy[ca], gy[pa_], gt[pa_])
        sa = (0.0, 0.0, 0.0, 0.0)
        if i - 1 > 0:  # two columns, one row apart
            h2 = x[i - 1] - x[i - 2]
            cb = (i - 2) % 3
            _r_weigh(i - 1, m, n, wx, wy, wtx, wty, sx, sy, t, gx[1], gy[pa_], gt[pa_])
            _r_top(h2, k[n], n, swap_top[i - 1], gx[1], gy[pa_], gy[cb], gt[cb])
            sb = (0.0, 0.0, 0.0, 0.0)
            sa = _r_row(n - 1, 0.5 * h, k[n - 1], gx[0], gy[ca], gt[ca], gy[pa_], gt[pa_], sa)
            for j in range(n - 2, 0, -1):
                sa = _r_row(j, 0.5 * h, k[j], gx[0], gy[ca], gt[ca], gy[pa_], gt[pa_], sa)
                sb = _r_row(j + 1, 0.5 * h2, k[j + 1], gx[1], gy[pa_], gt[pa_], gy[cb], gt[cb], sb)
            sb = _r_row(1, 0.5 * h2, k[1], gx[1], gy[pa_], gt[pa_], gy[cb], gt[cb], sb)
            _r_bottom(h, chain_bottom, gx[0], gy[ca], gt[ca], gy[pa_], gt[pa_], sa)
            _r_extract(i, kind, fj, col_ptr, col_idx, gx[0], gy[ca], gt[ca], out)
            _r_bottom(h2, chain_bottom, gx[1], gy[pa_], gt[pa_], gy[cb], gt[cb], sb)
            _r_extract(i - 1, kind, fj, col_ptr, col_idx, gx[1], gy[pa_], gt[pa_], out)
            i -= 2
        else:
            for j in range(n - 1, 0, -1):
                sa = _r_row(j, 0.5 * h, k[j], gx[0], gy[ca], gt[ca], gy[pa_], gt[pa_], sa)
            _r_bottom(h, chain_bottom, gx[0], gy[ca], gt[ca], gy[pa_], gt[pa_], sa)
            _r_extract(i, kind, fj, col_ptr, col_idx, gx[0], gy[ca], gt[ca], out)
            i -= 1
    a = gx[0]
    _r_weigh(0, m, n, wx, wy, wtx, wty, sx, sy, t, a, gy[0], gt[0])
    for j in range(n - 1, 0, -1):
        if chain_left:
            g = gt[0, j]
            a[j] += 2.0 * g / k[j]
            a[j - 1] -= 2.0 * g / k[j]
            gt[0, j - 1] -= g
        else:
            g = a[j]
            a[j - 1] += g
            gt[0, j - 1] += 0.5 * k[j] * g
            gt[0, j] += 0.5 * k[j] * g
    _r_extract(0, kind, fj, col_ptr, col_idx, a, gy[0], gt[0], out)
