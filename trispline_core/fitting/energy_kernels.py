"""The energy product ``H p`` as compiled per-triangle / per-edge kernels (no global matrix).

``E = pᵀ H p`` is the energy of :mod:`.energy` (third derivatives plus
Hessian jumps across the edges, weight :data:`.energy.BETA`);
:func:`energy_apply` computes ``H p`` for ``p = (z, S10, S01, twists)`` at the
nodes in three parallel passes: every triangle's monomial coefficients, the
half-gradient weights of every edge term, and the gradient of every
triangle's local data, gathered at the nodes.  The tests compare it with the
assembled matrix ``Gᵀ G`` of :func:`.energy.energy_rows`.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from ..compiled import njit
from ..scheme.patches import MONOMIALS, fill_local_data
from .energy import BETA

__all__ = ["energy_apply"]

_JIT = dict(cache=True, nogil=True, error_model="numpy")

#: ``MONOMIALS`` of :mod:`trispline_core.scheme.patches`, copied as a contiguous array for the kernels.
_MONO = np.ascontiguousarray(MONOMIALS)


#: Only the rounding-neutral fast-math flags: with MONOMIALS a compile-time constant, the
#: compiler drops its 69 zero entries (x·0 and a + 0 folded, no reassociation, so every
#: remaining sum keeps its order and its rounding).
_FOLD = dict(_JIT, fastmath={"nnan", "ninf", "nsz"})


@njit(parallel=True, **_FOLD)
def _coefficients(x, y, z, sx, sy, t, c):
    """Monomial coefficients ``c[i, j, tri, :]`` of every triangle (see :mod:`trispline_core.scheme.patches`)."""
    m = x.shape[0] - 1
    n = y.shape[0] - 1
    for i in nb.prange(m):
        h = x[i + 1] - x[i]
        d = np.empty(10)
        for j in range(n):
            k = y[j + 1] - y[j]
            for tri in range(2):
                fill_local_data(z, sx, sy, t, i, j, h, k, tri, d)
                for r in range(10):
                    acc = 0.0
                    for s in range(10):
                        acc += _MONO[r, s] * d[s]
                    c[i, j, tri, r] = acc


@njit(inline="always", **_JIT)
def _hessian(c, i, j, tri, s, t, h, k):
    """``(Sxx, Sxy, Syy)`` of one triangle at local (s, t)."""
    pss = 2 * c[i, j, tri, 3] + 6 * c[i, j, tri, 6] * s + 2 * c[i, j, tri, 7] * t
    pst = c[i, j, tri, 4] + 2 * c[i, j, tri, 7] * s + 2 * c[i, j, tri, 8] * t
    ptt = 2 * c[i, j, tri, 5] + 2 * c[i, j, tri, 8] * s + 6 * c[i, j, tri, 9] * t
    if tri == 0:
        return pss / (h * h), pst / (h * k), ptt / (k * k)
    return ptt / (h * h), pst / (h * k), pss / (k * k)


@njit(inline="always", **_JIT)
def _hessian_adjoint(g, i, j, tri, s, t, h, k, wxx, wxy, wyy):
    """Add the gradient of ``wxx Sxx + wxy Sxy + wyy Syy`` (one triangle at (s, t)) to ``g``."""
    if tri == 0:
        fss, ftt = wxx / (h * h), wyy / (k * k)
    else:
        fss, ftt = wyy / (k * k), wxx / (h * h)
    fst = wxy / (h * k)
    g[i, j, tri, 3] += 2 * fss
    g[i, j, tri, 4] += fst
    g[i, j, tri, 5] += 2 * ftt
    g[i, j, tri, 6] += 6 * fss * s
    g[i, j, tri, 7] += 2 * fss * t + 2 * fst * s
    g[i, j, tri, 8] += 2 * fst * t + 2 * ftt * s
    g[i, j, tri, 9] += 6 * ftt * t


@njit(inline="always", **_JIT)
def _snn(c, i, j, tri, s, t, h, k):
    """``S_nn`` across the diagonal, ``(k² Sxx − 2 h k Sxy + h² Syy) / (h² + k²)``."""
    sxx, sxy, syy = _hessian(c, i, j, tri, s, t, h, k)
    return (k * k * sxx - 2 * h * k * sxy + h * h * syy) / (h * h + k * k)


@njit(inline="always", **_JIT)
def _snn_adjoint(g, i, j, tri, s, t, h, k, w):
    f = w / (h * h + k * k)
    _hessian_adjoint(g, i, j, tri, s, t, h, k, f * k * k, -2 * f * h * k, f * h * h)


@njit(inline="always", **_JIT)
def _pair(a0, a1):
    """Half-gradient weights ``(w0, w1)`` of an edge term from its end jumps (see below)."""
    return BETA * (2 * a0 + a1) / 6, BETA * (a0 + 2 * a1) / 6


@njit(parallel=True, **_JIT)
def _edge_weights(x, y, c, w):
    """Half-gradient weights of every edge term, ``w[i, j, 0:6]`` (read-only on ``c``).

    An edge term ``β (a0² + a0 a1 + a1²)/3`` (``a`` the jump of the second
    derivative across the edge at its two ends) has half-gradient
    ``w0 ∇a0 + w1 ∇a1`` with ``w0 = β (2 a0 + a1)/6``, ``w1 = β (a0 + 2 a1)/6``.
    Slots: 0, 1 the diagonal of cell (i, j); 2, 3 the vertical edge x = x_i
    (I of cell (i, j) minus II of cell (i−1, j), [Sxx]); 4, 5 the horizontal
    edge y = y_j (II of cell (i, j) minus I of cell (i, j−1), [Syy]).
    """
    m = x.shape[0] - 1
    n = y.shape[0] - 1
    for i in nb.prange(m):
        h = x[i + 1] - x[i]
        for j in range(n):
            k = y[j + 1] - y[j]
            a0 = _snn(c, i, j, 0, 0.0, 0.0, h, k) - _snn(c, i, j, 1, 0.0, 0.0, h, k)
            a1 = _snn(c, i, j, 0, 1.0, 1.0, h, k) - _snn(c, i, j, 1, 1.0, 1.0, h, k)
            w[i, j, 0], w[i, j, 1] = _pair(a0, a1)
            if i > 0:
                hl = x[i] - x[i - 1]
                # I at (s,t) = (0,0), (0,1): Sxx = (2 c3 + 2 c7 t) / h²; II at (0,1), (1,1): (2 c5 + 2 c8 s + 6 c9) / h²
                r0 = 2 * c[i, j, 0, 3] / (h * h)
                r1 = (2 * c[i, j, 0, 3] + 2 * c[i, j, 0, 7]) / (h * h)
                l0 = (2 * c[i - 1, j, 1, 5] + 6 * c[i - 1, j, 1, 9]) / (hl * hl)
                l1 = (2 * c[i - 1, j, 1, 5] + 2 * c[i - 1, j, 1, 8] + 6 * c[i - 1, j, 1, 9]) / (hl * hl)
                w[i, j, 2], w[i, j, 3] = _pair(r0 - l0, r1 - l1)
            else:
                w[i, j, 2] = 0.0
                w[i, j, 3] = 0.0
            if j > 0:
                kb = y[j] - y[j - 1]
                # II at (0,0), (0,1): Syy = (2 c3 + 2 c7 t) / k²; I at (0,1), (1,1): (2 c5 + 2 c8 s + 6 c9) / k²
                r0 = 2 * c[i, j, 1, 3] / (k * k)
                r1 = (2 * c[i, j, 1, 3] + 2 * c[i, j, 1, 7]) / (k * k)
                l0 = (2 * c[i, j - 1, 0, 5] + 6 * c[i, j - 1, 0, 9]) / (kb * kb)
                l1 = (2 * c[i, j - 1, 0, 5] + 2 * c[i, j - 1, 0, 8] + 6 * c[i, j - 1, 0, 9]) / (kb * kb)
                w[i, j, 4], w[i, j, 5] = _pair(r0 - l0, r1 - l1)
            else:
                w[i, j, 4] = 0.0
                w[i, j, 5] = 0.0


@njit(parallel=True, **_FOLD)
def _coefficient_gradient(x, y, c, w, g):
    """``g = ∂(E/2)/∂d`` for the local data d of every triangle: first ``∂(E/2)/∂c`` for the
    monomial coefficients c, from the triangle's own terms and the edge weights ``w``,
    then ``MONOMIALSᵀ`` applied.  Each cell writes only its own two triangles, so the
    loop runs in parallel.
    """
    m = x.shape[0] - 1
    n = y.shape[0] - 1
    for i in nb.prange(m):
        tmp = np.empty(10)
        h = x[i + 1] - x[i]
        for j in range(n):
            k = y[j + 1] - y[j]
            a = 0.5 * h * k
            # third derivatives: E_T = (h k / 2) (Sxxx² + 3 Sxxy² + 3 Sxyy² + Syyy²), constant on T
            for tri in range(2):
                hs, ht = (h, k) if tri == 0 else (k, h)  # lengths along s and t
                f3 = 6 / hs**3
                f2 = 2 / (hs * hs * ht)
                f1 = 2 / (hs * ht * ht)
                f0 = 6 / ht**3
                for r in range(6):
                    g[i, j, tri, r] = 0.0
                g[i, j, tri, 6] = a * f3 * f3 * c[i, j, tri, 6]
                g[i, j, tri, 7] = 3 * a * f2 * f2 * c[i, j, tri, 7]
                g[i, j, tri, 8] = 3 * a * f1 * f1 * c[i, j, tri, 8]
                g[i, j, tri, 9] = a * f0 * f0 * c[i, j, tri, 9]
            # the diagonal: I minus II at (0, 0) and (1, 1)
            w0 = w[i, j, 0]
            w1 = w[i, j, 1]
            _snn_adjoint(g, i, j, 0, 0.0, 0.0, h, k, w0)
            _snn_adjoint(g, i, j, 1, 0.0, 0.0, h, k, -w0)
            _snn_adjoint(g, i, j, 0, 1.0, 1.0, h, k, w1)
            _snn_adjoint(g, i, j, 1, 1.0, 1.0, h, k, -w1)
            # vertical edge x = x_i: triangle I is the right side, (0,0) and (0,1), [Sxx] = pss / h²
            if i > 0:
                _hessian_adjoint(g, i, j, 0, 0.0, 0.0, h, k, w[i, j, 2], 0.0, 0.0)
                _hessian_adjoint(g, i, j, 0, 0.0, 1.0, h, k, w[i, j, 3], 0.0, 0.0)
            # vertical edge x = x_{i+1}: triangle II is the left side, (0,1) and (1,1)
            if i < m - 1:
                _hessian_adjoint(g, i, j, 1, 0.0, 1.0, h, k, -w[i + 1, j, 2], 0.0, 0.0)
                _hessian_adjoint(g, i, j, 1, 1.0, 1.0, h, k, -w[i + 1, j, 3], 0.0, 0.0)
            # horizontal edge y = y_j: triangle II is above, (0,0) and (0,1), [Syy]
            if j > 0:
                _hessian_adjoint(g, i, j, 1, 0.0, 0.0, h, k, 0.0, 0.0, w[i, j, 4])
                _hessian_adjoint(g, i, j, 1, 0.0, 1.0, h, k, 0.0, 0.0, w[i, j, 5])
            # horizontal edge y = y_{j+1}: triangle I is below, (0,1) and (1,1)
            if j < n - 1:
                _hessian_adjoint(g, i, j, 0, 0.0, 1.0, h, k, 0.0, 0.0, -w[i, j + 1, 4])
                _hessian_adjoint(g, i, j, 0, 1.0, 1.0, h, k, 0.0, 0.0, -w[i, j + 1, 5])
            for tri in range(2):
                for r in range(10):
                    tmp[r] = g[i, j, tri, r]
                for r in range(10):
                    acc = 0.0
                    for q in range(10):
                        acc += _MONO[q, r] * tmp[q]
                    g[i, j, tri, r] = acc


@njit(parallel=True, **_JIT)
def _gather(x, y, g, gz, gsx, gsy, gt):
    """Node gradients from the local-data gradients ``g``, summed over the triangles
    around each node (a gather, so no write conflicts)."""
    m = x.shape[0] - 1
    n = y.shape[0] - 1
    for a in nb.prange(m + 1):
        for b in range(n + 1):
            vz = 0.0
            vx = 0.0
            vy = 0.0
            vt = 0.0
            # node (a, b) is vertex 0 of both triangles of cell (a, b), vertex 2 of both of
            # cell (a-1, b-1), vertex 1 of I of cell (a, b-1) and of II of cell (a-1, b)
            for di in range(2):
                for dj in range(2):
                    i = a - di
                    j = b - dj
                    if i < 0 or j < 0 or i >= m or j >= n:
                        continue
                    h = x[i + 1] - x[i]
                    k = y[j + 1] - y[j]
                    for tri in range(2):
                        if di == dj:
                            r = 2 * di
                        elif (tri == 0) == (dj == 1):
                            r = 1
                        else:
                            continue
                        vz += g[i, j, tri, r]
                        if tri == 0:
                            vx += h * g[i, j, tri, 3 + r]
                            vy += k * g[i, j, tri, 6 + r]
                        else:
                            vy += k * g[i, j, tri, 3 + r]
                            vx += h * g[i, j, tri, 6 + r]
                        if r == 0:
                            vt += h * k * g[i, j, tri, 9]
            gz[a, b] = vz
            gsx[a, b] = vx
            gsy[a, b] = vy
            gt[a, b] = vt


def energy_apply(x, y, z, sx, sy, t, work, out):
    """``H p`` (with ``E = pᵀ H p``) for ``p = (z, sx, sy, t)``: ``out = (gz, gsx, gsy, gt)``.

    ``work`` holds two ``(m, n, 2, 10)`` arrays (coefficients and their gradient)
    and one ``(m, n, 6)`` array (edge weights).
    """
    c, g, w = work
    _coefficients(x, y, z, sx, sy, t, c)
    _edge_weights(x, y, c, w)
    _coefficient_gradient(x, y, c, w, g)
    _gather(x, y, g, *out)
