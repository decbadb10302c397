"""The marching null-space solver behind ``method='global'`` on big grids.

The C¹ space (node values fixed) is parametrised by its 3m + 3n + 2 free side
values q through a *generalised march*: the paper's recursion in the interior
plus the freedoms that the recursion's extra boundary equations take away.
Unknowns are ``sx = S10``, ``sy = S01`` at the nodes and the twist ``t`` of each
cell; the exact C¹ conditions are (derived symbolically from the patches; the
tests check the march against :func:`._energy.c1_rows` and :func:`._energy.twist_map`)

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
``p = p0(z) + B q`` with ``B q = march(0, q)``.  The energy E of :mod:`._energy`
is minimised over q by conjugate gradients on ``Bᵀ H B q = −Bᵀ H p0`` with
matrix-free products: :func:`march_kernel`, :func:`march_adjoint` and the
per-triangle / per-edge energy kernel :func:`energy_apply` (no global matrix).
Prescribed side derivatives change the seeds and three rules of the march
(:class:`Seeds`), never the interior, so slopes cost nothing extra.

Preconditioning (measured on uniform grids, dense reference up to 64² cells):
with S scaling sx, sy, t to units of z (``h sx``, ``k sy``, ``h k t``), E is
within a factor of about 40 of ``‖S B q‖²`` on the C¹ space for every m (the
reduced Hessian in an orthonormal basis of range(S B) has condition 38, 40, 42,
43 at 8, 16, 32, 64 cells), but ``B`` itself is badly conditioned: the march is
only marginally stable, so its columns are plane-wave-like and nearly
dependent, and diagonal (Jacobi) scaling leaves a condition number of about
4.3 m² (CG iterations 107, 158, 229, 373, 577, 831 at 25², 50², 100², 200²,
500², 1000² cells).  Dense eigen-analysis (32², 64², 128² cells) puts all of
that in the block of the bottom and left seeds: with that block inverted
exactly and Jacobi on the rest, the Gram matrix has condition 6.4 at every size
(an exact block costs one Gram product per seed, too much to set up).  Hence the
preconditioner is an inner Jacobi-CG on the Gram matrix ``Bᵀ S² B`` (a march
and its transpose per product, about a tenth of an energy product), run to
:data:`INNER_TOL` (0.05–0.2 give the same total time at 501²); the outer
iteration is flexible (Polak–Ribière) CG.  The Gram product is :mod:`._gram`'s
fast kernel.  Measured on 2 cores (Franke + 1 % noise, ``tol=1e-7``,
``benchmarks/bench_noisy.py --iterative --huge``): 301² nodes 103 outer / 1 999
inner steps, 1.9 s; 1001² 99 / 4 635, 40–51 s over six runs (a Gram product 6.3–8 ms, an outer
product 91–130 ms): the steps barely grow with the grid, so the cost grows like N.

Elongated cells slow this down (the energy is anisotropic by up to the aspect
ratio to the sixth power, the Gram matrix is not: 331 iterations at aspect 2, no
convergence at 4) and make the constrained problem ill-conditioned: see
:data:`._global.ASPECT_ITERATIVE` for the measurements and why ``solver='auto'``
sends such grids to the direct solve.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numba as nb
import numpy as np

from .gram import SX, SY, TW, gram_kernel, left_column, steps

__all__ = ["free_layout", "Seeds", "march_kernel", "march_adjoint", "gram_kernel", "energy_apply", "NullSpace",
           "SolverInfo", "TOL"]

_JIT = dict(cache=True, nogil=True, error_model="numpy")

#: Default relative residual of the reduced normal equations at which CG stops (on 64²
#: cells, Franke + 1 % noise, the surface then agrees with the direct solve to 3e-7 of
#: the data range; 1e-6: 1.6e-6, 1e-8: 1.4e-8).
TOL = 1e-7
#: Hard cap on (outer) conjugate-gradient iterations.
MAXITER = 1000
#: Inner Gram-CG: at most this many steps per outer iteration (the preconditioner) ...
INNER = 400
#: ... stopping at this relative (Jacobi-weighted) residual.
INNER_TOL = 0.1
#: Sampled march columns per side group for the preconditioner.
_SAMPLES = 9


def free_layout(m: int, n: int) -> np.ndarray:
    """``(3m + 3n + 2, 3)`` int array: kind (0 sx, 1 sy, 2 twist), i, j of each free value
    of the plain march (no prescribed slopes)."""
    return Seeds.plan(m, n, frozenset()).layout


@dataclass(frozen=True)
class Seeds:
    """Where the march starts: the seed positions, which of them are free, and its rules.

    The plain march (:func:`free_layout`) seeds S10 on the bottom and right, S01 on
    the left and top, the twists of the bottom row and left column.  Prescribed
    slopes change this side by side (``given`` holds keys of
    :data:`._global.SLOPE_KEYS`):

    * a prescribed value that *is* a seed is kept fixed (S10 bottom/right, S01
      left/top, and the corners they reach);
    * S01 on the bottom (``chain_bottom``): condition (5) along the bottom then gives
      the bottom twists from ``t(0,0)``; S10 on the left (``chain_left``): (6) gives
      the left twists;
    * S01 at a right-column node (``swap_right[j]``) or S10 at a top-row node
      (``swap_top[i]``): condition (7) of the last cell is solved for the other
      derivative, which stops being free.

    Both derivatives on the right or on the top side (or at the corner (m, n)) leave
    (7) to constrain the interior, which the march cannot express: :meth:`plan`
    raises ``ValueError`` (the direct solve takes such sets).
    """
    layout: np.ndarray
    free: np.ndarray
    chain_bottom: bool
    chain_left: bool
    swap_right: np.ndarray
    swap_top: np.ndarray

    @property
    def rules(self):
        return (self.chain_bottom, self.chain_left, self.swap_right, self.swap_top)

    @classmethod
    def plan(cls, m: int, n: int, given: frozenset) -> "Seeds":
        """Seeds of an ``m × n``-cell grid whose sides ``given`` (keys such as
        ``'sx_left'``) carry prescribed values.  ``layout`` lists (kind, i, j) in the
        order bottom row (S10, twists or S01), corners S01, left column (S01,
        twists or S10, S10 at the top), right column, top row; ``free`` marks the
        seeds the solve chooses."""
        g = given.__contains__
        if g("sx_right") and g("sy_right"):
            raise ValueError("both derivatives on the right side")
        if g("sx_top") and g("sy_top"):
            raise ValueError("both derivatives on the top side")
        if (g("sx_right") or g("sx_top")) and (g("sy_right") or g("sy_top")):
            raise ValueError("both derivatives at the top-right corner")
        rows, fixed = [], []

        def add(kind, i, j, is_fixed):
            rows.append((kind, i, j))
            fixed.append(bool(is_fixed))

        chain_bottom, chain_left = g("sy_bottom"), g("sx_left")
        swap_right = np.zeros(n + 1, dtype=np.bool_)
        swap_top = np.zeros(m + 1, dtype=np.bool_)
        for i in range(m + 1):
            add(SX, i, 0, g("sx_bottom") or (i == 0 and g("sx_left")) or (i == m and g("sx_right")))
        add(TW, 0, 0, False)
        for i in range(1, m):
            if chain_bottom:
                add(SY, i, 0, True)
            else:
                add(TW, i, 0, False)
        add(SY, 0, 0, g("sy_bottom") or g("sy_left"))
        add(SY, m, 0, g("sy_bottom") or g("sy_right"))
        for j in range(1, n + 1):
            add(SY, 0, j, g("sy_left") or (j == n and g("sy_top")))
        for j in range(1, n):
            if chain_left:
                add(SX, 0, j, True)
            else:
                add(TW, 0, j, False)
        add(SX, 0, n, g("sx_left") or g("sx_top"))
        for j in range(1, n + 1):
            sy_given = g("sy_right") or (j == n and g("sy_top"))
            if sy_given:
                swap_right[j] = True
                add(SY, m, j, True)
            else:
                add(SX, m, j, g("sx_right") or (j == n and g("sx_top")))
        for i in range(1, m):
            if g("sx_top"):
                swap_top[i] = True
                add(SX, i, n, True)
            else:
                add(SY, i, n, g("sy_top"))
        return cls(np.array(rows, dtype=np.int64), ~np.array(fixed), chain_bottom, chain_left,
                   swap_right, swap_top)


@nb.njit(inline="always", **_JIT)
def _source(z, i, j, h, kj):
    """The data's term ``3 Δf / (h k)`` of the twist of cell (i−1, j−1)."""
    return 3.0 * (z[i, j] - z[i - 1, j] + z[i - 1, j - 1] - z[i, j - 1]) / (h * kj)


@nb.njit(**_JIT)
def march_kernel(x, y, z, sx, sy, t, rules, source=True):
    """Fill the dependent node parameters in place (the seeds already set).

    ``t`` is ``(m+1, n+1)``; ``t[:m, :n]`` are the cell twists, the last row and
    column are left untouched.  ``z`` enters only through ``3Δf/(hk)`` (skipped
    with ``source=False``: the homogeneous march ``B q``).  ``rules`` is
    ``(chain_bottom, chain_left, swap_right, swap_top)`` of :class:`Seeds`.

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
                r = (sx[i, j - 1] / k[j] + sy[i - 1, j] / h - t[i - 1, j - 1])
                if source:
                    r += _source(z, i, j, h, k[j])
                if swap_right[j]:
                    sx[i, j] = k[j] * (r - sy[i, j] / h)
                else:
                    sy[i, j] = h * (r - sx[i, j] / k[j])
            break
        hh = 0.5 * h
        if chain_bottom:        # S01 given on the bottom side: (5) gives the twist instead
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


@nb.njit(**_JIT)
def march_adjoint(x, y, gsx, gsy, gt, rules):
    """Transpose of the homogeneous march (z = 0), in place.

    On entry ``gsx, gsy, gt`` hold a gradient with respect to the marched
    parameters (``gt`` zero outside the cells); on exit their entries at the seed
    positions hold the gradient with respect to the seeds (the other entries are
    overwritten with intermediate values).  :func:`._gram.gram_kernel` is the same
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


# --------------------------------------------------------------------------- energy product

#: ``MONOMIALS`` of :mod:`._patches`, copied as a contiguous array for the kernels.
from ..scheme.patches import MONOMIALS as _MONO  # noqa: E402

_MONO = np.ascontiguousarray(_MONO)


#: Only the rounding-neutral fast-math flags: with MONOMIALS a compile-time constant, the
#: compiler drops its 69 zero entries (x·0 and a + 0 folded, no reassociation, so every
#: remaining sum keeps its order and its rounding).
_FOLD = dict(_JIT, fastmath={"nnan", "ninf", "nsz"})


@nb.njit(parallel=True, **_FOLD)
def _coefficients(x, y, z, sx, sy, t, c):
    """Monomial coefficients ``c[i, j, tri, :]`` of every triangle (see :mod:`._patches`)."""
    m = x.shape[0] - 1
    n = y.shape[0] - 1
    for i in nb.prange(m):
        h = x[i + 1] - x[i]
        d = np.empty(10)
        for j in range(n):
            k = y[j + 1] - y[j]
            C = h * k * t[i, j]
            for tri in range(2):
                d[0] = z[i, j]
                d[2] = z[i + 1, j + 1]
                d[9] = C
                if tri == 0:
                    d[1] = z[i, j + 1]
                    d[3] = h * sx[i, j]
                    d[4] = h * sx[i, j + 1]
                    d[5] = h * sx[i + 1, j + 1]
                    d[6] = k * sy[i, j]
                    d[7] = k * sy[i, j + 1]
                    d[8] = k * sy[i + 1, j + 1]
                else:
                    d[1] = z[i + 1, j]
                    d[3] = k * sy[i, j]
                    d[4] = k * sy[i + 1, j]
                    d[5] = k * sy[i + 1, j + 1]
                    d[6] = h * sx[i, j]
                    d[7] = h * sx[i + 1, j]
                    d[8] = h * sx[i + 1, j + 1]
                for r in range(10):
                    acc = 0.0
                    for s in range(10):
                        acc += _MONO[r, s] * d[s]
                    c[i, j, tri, r] = acc


@nb.njit(inline="always", **_JIT)
def _hessian(c, i, j, tri, s, t, h, k):
    """``(Sxx, Sxy, Syy)`` of one triangle at local (s, t)."""
    pss = 2 * c[i, j, tri, 3] + 6 * c[i, j, tri, 6] * s + 2 * c[i, j, tri, 7] * t
    pst = c[i, j, tri, 4] + 2 * c[i, j, tri, 7] * s + 2 * c[i, j, tri, 8] * t
    ptt = 2 * c[i, j, tri, 5] + 2 * c[i, j, tri, 8] * s + 6 * c[i, j, tri, 9] * t
    if tri == 0:
        return pss / (h * h), pst / (h * k), ptt / (k * k)
    return ptt / (h * h), pst / (h * k), pss / (k * k)


@nb.njit(inline="always", **_JIT)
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


@nb.njit(inline="always", **_JIT)
def _snn(c, i, j, tri, s, t, h, k):
    """``S_nn`` across the diagonal, ``(k² Sxx − 2 h k Sxy + h² Syy) / (h² + k²)``."""
    sxx, sxy, syy = _hessian(c, i, j, tri, s, t, h, k)
    return (k * k * sxx - 2 * h * k * sxy + h * h * syy) / (h * h + k * k)


@nb.njit(inline="always", **_JIT)
def _snn_adjoint(g, i, j, tri, s, t, h, k, w):
    f = w / (h * h + k * k)
    _hessian_adjoint(g, i, j, tri, s, t, h, k, f * k * k, -2 * f * h * k, f * h * h)


@nb.njit(inline="always", **_JIT)
def _pair(beta, a0, a1):
    """Half-gradient weights ``(w0, w1)`` of an edge term from its end jumps (see below)."""
    return beta * (2 * a0 + a1) / 6, beta * (a0 + 2 * a1) / 6


@nb.njit(parallel=True, **_JIT)
def _edge_weights(x, y, c, beta, w):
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
            w[i, j, 0], w[i, j, 1] = _pair(beta, a0, a1)
            if i > 0:
                hl = x[i] - x[i - 1]
                # I at (s,t) = (0,0), (0,1): Sxx = (2 c3 + 2 c7 t) / h²; II at (0,1), (1,1): (2 c5 + 2 c8 s + 6 c9) / h²
                r0 = 2 * c[i, j, 0, 3] / (h * h)
                r1 = (2 * c[i, j, 0, 3] + 2 * c[i, j, 0, 7]) / (h * h)
                l0 = (2 * c[i - 1, j, 1, 5] + 6 * c[i - 1, j, 1, 9]) / (hl * hl)
                l1 = (2 * c[i - 1, j, 1, 5] + 2 * c[i - 1, j, 1, 8] + 6 * c[i - 1, j, 1, 9]) / (hl * hl)
                w[i, j, 2], w[i, j, 3] = _pair(beta, r0 - l0, r1 - l1)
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
                w[i, j, 4], w[i, j, 5] = _pair(beta, r0 - l0, r1 - l1)
            else:
                w[i, j, 4] = 0.0
                w[i, j, 5] = 0.0


@nb.njit(parallel=True, **_FOLD)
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
                hs, ht = (h, k) if tri == 0 else (k, h)     # lengths along s and t
                f3 = 6 / hs ** 3
                f2 = 2 / (hs * hs * ht)
                f1 = 2 / (hs * ht * ht)
                f0 = 6 / ht ** 3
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


@nb.njit(parallel=True, **_JIT)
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


def energy_apply(x, y, z, sx, sy, t, beta, work, out):
    """``H p`` (with ``E = pᵀ H p``) for ``p = (z, sx, sy, t)``: ``out = (gz, gsx, gsy, gt)``.

    ``work`` holds two ``(m, n, 2, 10)`` arrays (coefficients and their gradient)
    and one ``(m, n, 6)`` array (edge weights).
    """
    c, g, w = work
    _coefficients(x, y, z, sx, sy, t, c)
    _edge_weights(x, y, c, beta, w)
    _coefficient_gradient(x, y, c, w, g)
    _gather(x, y, g, *out)


# --------------------------------------------------------------------------- the solver

@dataclass
class SolverInfo:
    """What the iterative solve did (``TriSpline.solver_info``)."""
    solver: str
    iterations: int
    residual: float
    tol: float
    free: int
    seconds: float
    inner: int = 0
    """Gram-CG steps of the preconditioner, summed over the outer iterations."""


class NullSpace:
    """The affine C¹ parametrisation ``p = march(z, seeds)`` of a grid and its products.

    Parameters
    ----------
    x, y : (m+1,), (n+1,) ndarray
        Validated, strictly increasing axes (``m, n >= 2``).
    beta : float
        Weight of the Hessian-jump part of the energy.
    seeds : Seeds, optional
        Seed positions and rules (default: the plain march, every seed free).
        Vectors ``q`` of the methods below hold the *free* seeds only; the fixed
        ones are zero in the homogeneous products and take ``fixed`` values in
        :meth:`march` and :meth:`minimise`.
    """

    def __init__(self, x: np.ndarray, y: np.ndarray, beta: float, seeds: Seeds | None = None):
        self.x, self.y, self.beta = x, y, float(beta)
        self.m, self.n = m, n = len(x) - 1, len(y) - 1
        self.seeds = Seeds.plan(m, n, frozenset()) if seeds is None else seeds
        fl = self.seeds.layout
        self.kind, self.fi, self.fj = (np.ascontiguousarray(fl[:, c]) for c in range(3))
        self.free = np.flatnonzero(self.seeds.free)
        self.size = self.free.size
        self.rules = self.seeds.rules
        self._by_kind = [np.flatnonzero(self.kind == kind) for kind in (SX, SY, TW)]
        self._zero = np.zeros((m + 1, n + 1))
        self._work = (np.empty((m, n, 2, 10)), np.empty((m, n, 2, 10)), np.empty((m, n, 6)))
        self._grad = tuple(np.empty((m + 1, n + 1)) for _ in range(4))

    def _full(self, q: np.ndarray, fixed: np.ndarray | None = None) -> np.ndarray:
        full = np.zeros(len(self.kind)) if fixed is None else np.array(fixed, dtype=float)
        full[self.free] = q
        return full

    def _scatter(self, full: np.ndarray, sx, sy, t):
        """Put every seed of ``full`` in place (the march assigns everything else)."""
        for sel, arr in zip(self._by_kind, (sx, sy, t)):
            arr[self.fi[sel], self.fj[sel]] = full[sel]

    def _gather_free(self, gsx, gsy, gt) -> np.ndarray:
        """The entries of ``(gsx, gsy, gt)`` at the free seeds."""
        out = np.empty(len(self.kind))
        for sel, arr in zip(self._by_kind, (gsx, gsy, gt)):
            out[sel] = arr[self.fi[sel], self.fj[sel]]
        return out[self.free]

    def _adjoint_in_place(self, gsx, gsy, gt) -> np.ndarray:
        gt[self.m, :] = 0.0
        gt[:, self.n] = 0.0
        march_adjoint(self.x, self.y, gsx, gsy, gt, self.rules)
        return self._gather_free(gsx, gsy, gt)

    def march(self, z: np.ndarray, q: np.ndarray, fixed: np.ndarray | None = None):
        """``(sx, sy, t)`` of the march from ``z``, free seeds ``q`` and fixed seeds
        ``fixed`` (all seeds, free entries ignored; default zero): exactly C¹ for every q."""
        sx, sy, t = (np.zeros((self.m + 1, self.n + 1)) for _ in range(3))
        self._scatter(self._full(q, fixed), sx, sy, t)
        march_kernel(self.x, self.y, z, sx, sy, t, self.rules)
        return sx, sy, t

    def adjoint(self, gsx: np.ndarray, gsy: np.ndarray, gt: np.ndarray) -> np.ndarray:
        """``Bᵀ g`` for a gradient ``g = (gsx, gsy, gt)`` of the marched parameters (copied)."""
        return self._adjoint_in_place(gsx.copy(), gsy.copy(), gt.copy())

    def hessian(self, z, sx, sy, t):
        """``H p`` for ``p = (z, sx, sy, t)``: the tuple ``(gz, gsx, gsy, gt)`` (reused buffers)."""
        energy_apply(self.x, self.y, z, sx, sy, t, self.beta, self._work, self._grad)
        return self._grad

    def reduced(self, q: np.ndarray) -> np.ndarray:
        """``Bᵀ H B q`` (the same as ``adjoint(hessian(march(0, q)))``, in reused buffers)."""
        if not hasattr(self, "_reduced_buffers"):
            self._reduced_buffers = tuple(np.zeros((self.m + 1, self.n + 1)) for _ in range(3))
        bufs = self._reduced_buffers
        self._scatter(self._full(q), *bufs)
        march_kernel(self.x, self.y, self._zero, *bufs, self.rules, False)
        _, gsx, gsy, gt = self.hessian(self._zero, *bufs)
        return self._adjoint_in_place(gsx, gsy, gt)           # the hessian's own buffers

    def gradient_at(self, z: np.ndarray, q: np.ndarray, fixed: np.ndarray | None = None) -> np.ndarray:
        """``Bᵀ H march(z, q, fixed)``: half the gradient of E over q."""
        sx, sy, t = self.march(z, q, fixed)
        _, gsx, gsy, gt = self.hessian(z, sx, sy, t)
        return self.adjoint(gsx, gsy, gt)

    # ----------------------------------------------------------------- preconditioner
    def _scales(self):
        """Per-node scale of each parameter kind: ``h sx``, ``k sy``, ``h k t`` are in units of z."""
        hn = _node_spacing(self.x)[:, None] * np.ones((1, self.n + 1))
        kn = np.ones((self.m + 1, 1)) * _node_spacing(self.y)[None, :]
        hk = np.zeros((self.m + 1, self.n + 1))
        hk[:self.m, :self.n] = np.diff(self.x)[:, None] * np.diff(self.y)[None, :]
        return hn, kn, hk

    def column_norms(self, samples: int = _SAMPLES) -> np.ndarray:
        """Squared norms of the scaled march's columns ``‖S B e_a‖²`` (the preconditioner).

        Exact at the ends of every side group and at ``samples`` points in between,
        piecewise linear in the position along the side elsewhere (one march per
        sample; the norms vary slowly along a side).
        """
        hn, kn, hk = self._scales()
        out = np.empty(self.size)
        fi, fj, kinds = self.fi[self.free], self.fj[self.free], self.kind[self.free]
        side = np.where(fj == 0, 0, np.where(fi == 0, 1, np.where(fi == self.m, 2, 3)))
        for kind in (SX, SY, TW):
            for s in range(4):
                members = np.flatnonzero((kinds == kind) & (side == s))
                if members.size == 0:
                    continue
                L = members.size
                pick = np.unique(np.r_[0, 1, 2, L - 3, L - 2, L - 1,
                                       np.linspace(0, L - 1, samples).round()].clip(0, L - 1).astype(int))
                vals = np.empty(pick.size)
                for r, a in enumerate(pick):
                    e = np.zeros(self.size)
                    e[members[a]] = 1.0
                    sx, sy, t = self.march(self._zero, e)
                    vals[r] = np.sum((hn * sx) ** 2) + np.sum((kn * sy) ** 2) + np.sum((hk * t) ** 2)
                out[members] = np.interp(np.arange(L), pick, vals)
        return out

    def gram(self, q: np.ndarray) -> np.ndarray:
        """``Bᵀ S² B q``: the Gram matrix of the scaled march (S scales sx, sy, t to units of z)."""
        if not hasattr(self, "_w"):
            hx, ky = _node_spacing(self.x), _node_spacing(self.y)
            self._w = (hx * hx, ky * ky, np.diff(self.x) ** 2, np.diff(self.y) ** 2)
            self._gram_buffers = tuple(np.empty((self.m + 1, self.n + 1)) for _ in range(3))
            self._gram_full = np.zeros(len(self.kind))
            self._gram_out = np.empty(len(self.kind))
            self._columns = (np.searchsorted(np.sort(self.fi), np.arange(self.m + 2)),
                             np.argsort(self.fi, kind="stable"))
        self._gram_full[self.free] = q
        gram_kernel(self.x, self.y, self.kind, self.fi, self.fj, *self._columns, self._gram_full,
                    self.rules, self._w, *self._gram_buffers, self._gram_out)
        return self._gram_out[self.free]

    def _gram_solve(self, r: np.ndarray, dinv: np.ndarray, steps: int) -> np.ndarray:
        """Jacobi-preconditioned CG on ``Bᵀ S² B y = r`` from y = 0: at most ``steps`` steps,
        fewer once the relative residual is below :data:`INNER_TOL`."""
        y = np.zeros_like(r)
        res = r.copy()
        s = dinv * res
        d = s.copy()
        rs = float(res @ s)
        stop = (INNER_TOL ** 2) * rs
        self.inner_steps = 0
        for _ in range(steps):
            if rs <= stop:
                break
            self.inner_steps += 1
            Md = self.gram(d)
            dMd = float(d @ Md)
            if dMd <= 0.0 or rs <= 0.0:
                break
            alpha = rs / dMd
            y += alpha * d
            res -= alpha * Md
            s = dinv * res
            rs_new = float(res @ s)
            d = s + (rs_new / rs) * d
            rs = rs_new
        return y

    # ----------------------------------------------------------------- the solve
    def minimise(self, z: np.ndarray, tol: float = TOL, maxiter: int | None = None,
                 inner: int | None = None, fixed: np.ndarray | None = None):
        """Free seeds q minimising ``E(march(z, q, fixed))`` by preconditioned conjugate gradients.

        Flexible CG on ``Bᵀ H B q = −Bᵀ H march(z, 0, fixed)``.  The preconditioner is
        Jacobi-CG on the Gram matrix ``Bᵀ S² B`` of the scaled
        march, at most ``inner`` steps, to the relative residual :data:`INNER_TOL`
        (E is within a factor of about 40 of ``‖S B q‖²`` on the C¹ space,
        and a Gram product costs two marches, a tenth of an energy product).
        Stops when ``‖Bᵀ H march(z, q)‖ <= tol ‖Bᵀ H march(z, 0)‖`` (relative
        residual of the reduced normal equations); raises ValueError after
        ``maxiter`` iterations.  Returns ``(q, SolverInfo)``.
        """
        start = time.perf_counter()
        maxiter = MAXITER if maxiter is None else int(maxiter)
        inner = INNER if inner is None else int(inner)
        q = np.zeros(self.size)
        r = -self.gradient_at(z, q, fixed)
        b_norm = float(np.linalg.norm(r))
        if b_norm == 0.0 or self.size == 0:
            return q, SolverInfo("iterative", 0, 0.0, tol, self.size, time.perf_counter() - start)
        dinv = 1.0 / self.column_norms()
        s = self._gram_solve(r, dinv, inner)
        total_inner = self.inner_steps
        d = s.copy()
        rel = 1.0
        for it in range(1, maxiter + 1):
            Ad = self.reduced(d)
            rs = float(r @ s)
            alpha = rs / float(d @ Ad)
            q += alpha * d
            r_new = r - alpha * Ad
            rel = float(np.linalg.norm(r_new)) / b_norm
            if rel <= tol:
                return q, SolverInfo("iterative", it, rel, tol, self.size, time.perf_counter() - start,
                                     total_inner)
            s_new = self._gram_solve(r_new, dinv, inner)
            total_inner += self.inner_steps
            beta = float(s_new @ (r_new - r)) / rs          # Polak–Ribière: the preconditioner varies
            d = s_new + max(beta, 0.0) * d
            r, s = r_new, s_new
        raise ValueError(f"the iterative global solve did not reach the relative residual {tol:g} in "
                         f"{maxiter} conjugate-gradient iterations (reached {rel:.3g}) on this "
                         f"{self.m}×{self.n}-cell grid; use a coarser grid or method='recursion'")


def _node_spacing(t: np.ndarray) -> np.ndarray:
    d = np.diff(t)
    return 0.5 * (np.r_[d[0], d] + np.r_[d, d[-1]])
