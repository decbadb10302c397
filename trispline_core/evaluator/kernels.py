"""Compiled evaluation kernels (numba): locate the cell, evaluate a patch or its derivatives.

These are the hot loops behind :class:`~trispline_core.TriSpline` evaluation
(the recursion's own kernels are in :mod:`trispline_core.scheme.recursion`).
Every kernel is compiled once and cached on disk (``cache=True``), so a fresh
process loads machine code instead of compiling.  The tests check each
kernel against a straightforward Python loop of the paper's formulas.

Threads: numba's ``workqueue`` threading layer aborts the whole process when two
threads launch parallel kernels at once ("Concurrent access has been detected").
:func:`evaluate`, :func:`evaluate_grid` and :func:`evaluate_with_gradient` therefore
take one lock around the launch whenever the layer is, or may turn out to be,
``workqueue`` (before the first launch numba has not chosen yet); with ``omp`` or
``tbb``, both thread-safe, they run concurrently.
"""

from __future__ import annotations

import functools
import threading

import numba as nb
import numpy as np
from llvmlite import ir
from numba.core import cgutils, types
from numba.extending import intrinsic

from ..compiled import njit

__all__ = [
    "evaluate",
    "evaluate_grid",
    "evaluate_with_gradient",
    "evaluate_packed",
    "evaluate_with_gradient_packed",
    "pack_parameters",
]

_JIT = dict(cache=True, nogil=True, error_model="numpy")


# --------------------------------------------------------------------------- evaluation


@njit(inline="always", **_JIT)
def _locate(nodes, q, uniform):
    """Index c of the cell holding ``q``: the largest c with ``nodes[c] <= q``, clamped
    to the first/last cell (a point on a node line belongs to the cell on its right)."""
    last = nodes.shape[0] - 2
    if uniform:
        g = (q - nodes[0]) / (nodes[last + 1] - nodes[0]) * (last + 1)
        g = min(max(g, 0.0), float(last))  # clamp in float: no int overflow far outside
        c = int(g)
        # the guess may be one off by rounding: apply the same rule as the search below
        if c > 0 and q < nodes[c]:
            c -= 1
        elif c < last and q >= nodes[c + 1]:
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


@njit(inline="always", **_JIT)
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
        return (
            u,
            v,
            h,
            k,
            True,
            z[i, j],
            z[i, j + 1],
            z[i + 1, j + 1],
            h * sx[i, j],
            h * sx[i, j + 1],
            h * sx[i + 1, j + 1],
            k * sy[i, j],
            k * sy[i, j + 1],
            k * sy[i + 1, j + 1],
            C,
        )
    return (
        v,
        u,
        k,
        h,
        False,
        z[i, j],
        z[i + 1, j],
        z[i + 1, j + 1],
        k * sy[i, j],
        k * sy[i + 1, j],
        k * sy[i + 1, j + 1],
        h * sx[i, j],
        h * sx[i + 1, j],
        h * sx[i + 1, j + 1],
        C,
    )


@njit(inline="always", **_JIT)
def _derivative(ns, nt, s, t, hs, ht, F0, F1, F2, A0, A1, A2, B0, B1, B2, C):
    """∂^(ns+nt) P / ∂s^ns ∂t^nt, divided by hs^ns ht^nt (so: a derivative in x, y).

    P is evaluated in the paper's own Hermite form,
    ``P = F0 φ1(t) + F1 φ2(s,t) + F2 φ3(s) + A0 φ4(s,t) + A1 φ6(s,t) + A2 φ8(s)
    + B0 φ5(t) + B1 φ7(s,t) + B2 φ9(s,t) + C φ10(s,t)``, with the basis functions
    and their derivatives written out.  At a node every basis value is exactly
    0 or 1, so values and slopes are reproduced there to the last bit.
    """
    if ns == 0 and nt == 0:
        return (
            F0 * (1 - 3 * t * t + 2 * t * t * t)
            + F1 * (-3 * s * s + 3 * t * t + 2 * s * s * s - 2 * t * t * t)
            + F2 * (s * s * (3 - 2 * s))
            + A0 * (s * (1 - 2 * s + 2 * s * t - t * t))
            + A1 * (s * (s - t) * (s - t))
            + A2 * (s * s * (s - 1))
            + B0 * (t * (1 - t) * (1 - t))
            + B1 * ((s * s - t * t) * (1 - t))
            + B2 * (s * s * (t - 1))
            + C * (s * (1 - t) * (t - s))
        )
    if ns == 1 and nt == 0:
        return (
            F1 * (6 * s * (s - 1))
            + F2 * (6 * s * (1 - s))
            + A0 * (1 - 4 * s + 4 * s * t - t * t)
            + A1 * ((s - t) * (3 * s - t))
            + A2 * (s * (3 * s - 2))
            + B1 * (2 * s * (1 - t))
            + B2 * (2 * s * (t - 1))
            + C * (t - 2 * s - t * t + 2 * s * t)
        ) / hs
    if ns == 0 and nt == 1:
        return (
            F0 * (6 * t * (t - 1))
            + F1 * (6 * t * (1 - t))
            + A0 * (2 * s * (s - t))
            + A1 * (-2 * s * (s - t))
            + B0 * ((1 - t) * (1 - 3 * t))
            + B1 * (-2 * t - s * s + 3 * t * t)
            + B2 * (s * s)
            + C * (s - 2 * s * t + s * s)
        ) / ht
    if ns == 2:
        return (
            F1 * (12 * s - 6)
            + F2 * (6 - 12 * s)
            + A0 * (4 * t - 4)
            + A1 * (6 * s - 4 * t)
            + A2 * (6 * s - 2)
            + B1 * (2 - 2 * t)
            + B2 * (2 * t - 2)
            + C * (2 * t - 2)
        ) / (hs * hs)
    if nt == 2:
        return (
            F0 * (12 * t - 6)
            + F1 * (6 - 12 * t)
            + A0 * (-2 * s)
            + A1 * (2 * s)
            + B0 * (6 * t - 4)
            + B1 * (6 * t - 2)
            + C * (-2 * s)
        ) / (ht * ht)
    return (A0 * (4 * s - 2 * t) + A1 * (2 * t - 4 * s) + B1 * (-2 * s) + B2 * (2 * s) + C * (1 - 2 * t + 2 * s)) / (
        hs * ht
    )


@njit(inline="always", **_JIT)
def _store_value_gradient(out, q, local):
    """``out[0:3, q]`` = value, ∂/∂x, ∂/∂y of the patch given by ``local`` (:func:`_local`'s tuple)."""
    s, t, hs, ht, first, F0, F1, F2, A0, A1, A2, B0, B1, B2, C = local
    out[0, q] = _derivative(0, 0, s, t, hs, ht, F0, F1, F2, A0, A1, A2, B0, B1, B2, C)
    ds = _derivative(1, 0, s, t, hs, ht, F0, F1, F2, A0, A1, A2, B0, B1, B2, C)
    dt = _derivative(0, 1, s, t, hs, ht, F0, F1, F2, A0, A1, A2, B0, B1, B2, C)
    if first:
        out[1, q] = ds
        out[2, q] = dt
    else:
        out[1, q] = dt
        out[2, q] = ds


@njit(inline="always", **_JIT)
def _value_at(x, y, z, sx, sy, sxy, i, j, xp, yp, nu_x, nu_y):
    s, t, hs, ht, first, F0, F1, F2, A0, A1, A2, B0, B1, B2, C = _local(x, y, z, sx, sy, sxy, i, j, xp, yp)
    if first:
        return _derivative(nu_x, nu_y, s, t, hs, ht, F0, F1, F2, A0, A1, A2, B0, B1, B2, C)
    return _derivative(nu_y, nu_x, s, t, hs, ht, F0, F1, F2, A0, A1, A2, B0, B1, B2, C)


@njit(parallel=True, **_JIT)
def _evaluate_parallel(x, y, z, sx, sy, sxy, xq, yq, nu_x, nu_y, ux, uy, out):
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
        out[p] = _value_at(x, y, z, sx, sy, sxy, _locate(x, xp, ux), _locate(y, yp, uy), xp, yp, nu_x, nu_y)


@njit(**_JIT)
def _axis_cells(nodes, q, uniform):
    """Cell index (−1 for NaN) and local coordinate of every query on one axis."""
    cell = np.empty(q.shape[0], dtype=np.int64)
    local = np.empty(q.shape[0])
    for a in range(q.shape[0]):
        if np.isfinite(q[a]):
            c = _locate(nodes, q[a], uniform)
            cell[a] = c
            local[a] = (q[a] - nodes[c]) / (nodes[c + 1] - nodes[c])
        else:
            cell[a] = -1
            local[a] = np.nan
    return cell, local


@njit(parallel=True, **_JIT)
def _evaluate_grid_parallel(x, y, z, sx, sy, sxy, xq, yq, nu_x, nu_y, ux, uy, out):
    """``out[a, b]`` = the derivative at ``(xq[a], yq[b])``; cells located once per axis."""
    ic, uq = _axis_cells(x, xq, ux)
    jc, vq = _axis_cells(y, yq, uy)
    for a in nb.prange(xq.shape[0]):
        i = ic[a]
        if i < 0:
            out[a, :] = np.nan
            continue
        u = uq[a]
        h = x[i + 1] - x[i]
        for b in range(yq.shape[0]):
            j = jc[b]
            if j < 0:
                out[a, b] = np.nan
                continue
            v = vq[b]
            k = y[j + 1] - y[j]
            C = h * k * sxy[i, j]
            if v >= u:
                out[a, b] = _derivative(
                    nu_x,
                    nu_y,
                    u,
                    v,
                    h,
                    k,
                    z[i, j],
                    z[i, j + 1],
                    z[i + 1, j + 1],
                    h * sx[i, j],
                    h * sx[i, j + 1],
                    h * sx[i + 1, j + 1],
                    k * sy[i, j],
                    k * sy[i, j + 1],
                    k * sy[i + 1, j + 1],
                    C,
                )
            else:
                out[a, b] = _derivative(
                    nu_y,
                    nu_x,
                    v,
                    u,
                    k,
                    h,
                    z[i, j],
                    z[i + 1, j],
                    z[i + 1, j + 1],
                    k * sy[i, j],
                    k * sy[i + 1, j],
                    k * sy[i + 1, j + 1],
                    h * sx[i, j],
                    h * sx[i + 1, j],
                    h * sx[i + 1, j + 1],
                    C,
                )


@njit(parallel=True, **_JIT)
def _evaluate_with_gradient_parallel(x, y, z, sx, sy, sxy, xq, yq, ux, uy, out):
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
        _store_value_gradient(out, p, _local(x, y, z, sx, sy, sxy, i, j, xp, yp))


# --------------------------------------------------------------------------- packed node parameters
# Scattered points land in random cells: with z, sx, sy, sxy in four arrays a point's cell reads
# eight separate places in memory (two nodes in each of two rows, in four arrays).  Packed per
# node, ``p[i, j] = (z, sx, sy, sxy)`` of node (i, j), the cell's four nodes are two runs of
# 64 contiguous bytes.  The kernels below are the ones above on that layout: the same
# expressions on the same numbers, so the same results bit for bit.


@njit(**_JIT)
def _pack_into(z, sx, sy, sxy, p):
    for i in range(z.shape[0]):
        for j in range(z.shape[1]):
            p[i, j, 0] = z[i, j]
            p[i, j, 1] = sx[i, j]
            p[i, j, 2] = sy[i, j]
            p[i, j, 3] = sxy[i, j]


def pack_parameters(z, sx, sy, sxy) -> np.ndarray:
    """``(m+1, n+1, 4)`` array of ``(z, sx, sy, sxy)`` per node.

    Allocated by numpy (measured: 5× faster to fill than an array numba allocates, whose
    fresh pages fault one by one), filled by one compiled pass.
    """
    p = np.empty(z.shape + (4,))
    _pack_into(z, sx, sy, sxy, p)
    return p


@njit(inline="always", **_JIT)
def _local_packed(x, y, p, i, j, xq, yq):
    """:func:`_local` reading the packed parameters ``p``."""
    h = x[i + 1] - x[i]
    k = y[j + 1] - y[j]
    u = (xq - x[i]) / h
    v = (yq - y[j]) / k
    a = p[i, j]
    d = p[i + 1, j + 1]
    C = h * k * a[3]
    if v >= u:
        b = p[i, j + 1]
        return (u, v, h, k, True, a[0], b[0], d[0], h * a[1], h * b[1], h * d[1], k * a[2], k * b[2], k * d[2], C)
    c = p[i + 1, j]
    return (v, u, k, h, False, a[0], c[0], d[0], k * a[2], k * c[2], k * d[2], h * a[1], h * c[1], h * d[1], C)


# Scattered points fall in cells all over the grid: each point's four nodes are a cache miss
# (about 100 ns), and one point's arithmetic is too long for the processor to reach the next
# points' loads on its own.  The packed kernels therefore locate each point _AHEAD points
# before they evaluate it and prefetch its nodes, so the misses of _AHEAD points overlap;
# the located cells wait in a small ring.  The numbers are the same, bit for bit.

#: Points per parallel chunk of the packed kernels ...
_CHUNK = 4096
#: ... and how many points ahead each chunk locates cells and prefetches their nodes (chosen
#: by measurement, docs/measurements.md "Speed of the core").
_AHEAD = 8


@intrinsic
def _prefetch(typingctx, arr, i, j):
    """Hint the processor to load ``arr[i, j]`` into cache (``llvm.prefetch``: read, keep)."""
    sig = types.void(arr, i, j)

    def codegen(context, builder, signature, args):
        aryty = signature.args[0]
        ary = context.make_array(aryty)(context, builder, args[0])
        zero = context.get_constant(types.intp, 0)
        ptr = cgutils.get_item_pointer(context, builder, aryty, ary, [args[1], args[2], zero], wraparound=False)
        i8p = ir.IntType(8).as_pointer()
        i32 = ir.IntType(32)
        fnty = ir.FunctionType(ir.VoidType(), [i8p, i32, i32, i32])
        fn = cgutils.get_or_insert_function(builder.module, fnty, "llvm.prefetch.p0i8")
        builder.call(fn, [builder.bitcast(ptr, i8p), ir.Constant(i32, 0), ir.Constant(i32, 3), ir.Constant(i32, 1)])
        return context.get_dummy_value()

    return sig, codegen


@njit(inline="always", **_JIT)
def _locate_ahead(x, y, p, xq, yq, r, ux, uy, ring_i, ring_j):
    """Locate point ``r``'s cell into the ring (``-1``: a non-finite point) and prefetch its nodes."""
    xp = xq[r]
    yp = yq[r]
    slot = r % _AHEAD
    if not (np.isfinite(xp) and np.isfinite(yp)):
        ring_i[slot] = -1
        return
    i = _locate(x, xp, ux)
    j = _locate(y, yp, uy)
    ring_i[slot] = i
    ring_j[slot] = j
    _prefetch(p, i, j)
    _prefetch(p, i, j + 1)
    _prefetch(p, i + 1, j)
    _prefetch(p, i + 1, j + 1)


@njit(inline="always", **_JIT)
def _packed_point(x, y, p, xq, yq, q, i, j, nu_x, nu_y, gradient, out):
    """Point ``q`` in cell ``(i, j)``: ``out[0, q]`` the derivative ``(nu_x, nu_y)``, or with
    ``gradient`` the value and both slopes in ``out[0:3, q]``."""
    local = _local_packed(x, y, p, i, j, xq[q], yq[q])
    if gradient:
        _store_value_gradient(out, q, local)
        return
    s, t, hs, ht, first, F0, F1, F2, A0, A1, A2, B0, B1, B2, C = local
    if first:
        out[0, q] = _derivative(nu_x, nu_y, s, t, hs, ht, F0, F1, F2, A0, A1, A2, B0, B1, B2, C)
    else:
        out[0, q] = _derivative(nu_y, nu_x, s, t, hs, ht, F0, F1, F2, A0, A1, A2, B0, B1, B2, C)


@njit(parallel=True, **_JIT)
def _evaluate_packed_rows(x, y, p, xq, yq, nu_x, nu_y, ux, uy, gradient, out):
    """:func:`_evaluate_parallel` (``out`` of one row) or, with ``gradient``,
    :func:`_evaluate_with_gradient_parallel` (three rows) on the packed parameters ``p``:
    cells located and their nodes prefetched :data:`_AHEAD` points ahead."""
    size = xq.shape[0]
    for chunk in nb.prange((size + _CHUNK - 1) // _CHUNK):
        lo = chunk * _CHUNK
        hi = min(lo + _CHUNK, size)
        ring_i = np.empty(_AHEAD, np.intp)
        ring_j = np.empty(_AHEAD, np.intp)
        for r in range(lo, min(lo + _AHEAD, hi)):
            _locate_ahead(x, y, p, xq, yq, r, ux, uy, ring_i, ring_j)
        for q in range(lo, hi):
            slot = q % _AHEAD
            i = ring_i[slot]
            j = ring_j[slot]
            if q + _AHEAD < hi:
                _locate_ahead(x, y, p, xq, yq, q + _AHEAD, ux, uy, ring_i, ring_j)
            if i < 0:
                for row in range(out.shape[0]):
                    out[row, q] = np.nan
                continue
            _packed_point(x, y, p, xq, yq, q, i, j, nu_x, nu_y, gradient, out)


# --------------------------------------------------------------------------- thread safety

_LAUNCH = threading.Lock()
_safe_layer = False  # True once numba runs a thread-safe layer (omp, tbb)


def _needs_lock() -> bool:
    global _safe_layer
    if _safe_layer:
        return False
    try:
        layer = nb.threading_layer()
    except ValueError:  # no parallel launch yet: the layer is not chosen
        return True
    _safe_layer = layer != "workqueue"
    return not _safe_layer


def serialised(kernel):
    """``kernel`` (a ``parallel=True`` dispatcher), launched under :data:`_LAUNCH` when
    the threading layer is not thread-safe (see the module docstring)."""

    @functools.wraps(kernel.py_func)
    def launch(*args):
        if _needs_lock():
            with _LAUNCH:
                return kernel(*args)
        return kernel(*args)

    launch.kernel = kernel
    return launch


evaluate = serialised(_evaluate_parallel)
evaluate_grid = serialised(_evaluate_grid_parallel)
evaluate_with_gradient = serialised(_evaluate_with_gradient_parallel)
_packed_launch = serialised(_evaluate_packed_rows)


def evaluate_packed(x, y, p, xq, yq, nu_x, nu_y, ux, uy, out):
    """``out[q]`` = the derivative ``(nu_x, nu_y)`` at point q, from the packed parameters ``p``."""
    _packed_launch(x, y, p, xq, yq, nu_x, nu_y, ux, uy, False, out[np.newaxis])  # a view, whatever its strides


def evaluate_with_gradient_packed(x, y, p, xq, yq, ux, uy, out):
    """``out[:, q]`` = value, ∂/∂x, ∂/∂y at point q (``out`` is ``(3, len(xq))``), from ``p``."""
    _packed_launch(x, y, p, xq, yq, 0, 0, ux, uy, True, out)
