"""A locally supported basis of the paper's C¹ space on uniform grids.

On a grid with constant steps ``h`` and ``k`` (each axis uniform; the two may
differ) every element of the space is, in grid units ``u = (x − x_0)/h``,
``v = (y − y_0)/k``, a combination of

* **node elements** ``g(a, b)`` on the ``(m+2) × (n+2)`` extended grid: the node
  parameters of the C¹ biquadratic tensor spline with control point ``g(a, b)``
  at ``(a − ½, b − ½)``, with the value corrected by a twelfth of the mixed
  difference so that condition (7) holds::

      z(i,j)   = ¼ Σ g(i+p, j+q) + (1/12) Δu Δv g(i, j)          (p, q ∈ {0, 1})
      h S10    = ½ [Δu g(i, j) + Δu g(i, j+1)]
      k S01    = ½ [Δv g(i, j) + Δv g(i+1, j)]
      h k S11  = Δu Δv g(i, j)                                    (cell (i, j))

  each supported on the 2 × 2 cells around its control point;
* **right and top side elements** (one per node of the side):
  ``z(m, j) = 1/3, h S10(m, j) = 1`` and ``z(i, n) = 1/3, k S01(i, n) = 1``
  (conditions (5) and (6) do not reach the last column and row);
* **ridges** ``h S10(i, ·) = 1`` (a function of x alone with zero node values)
  and ``k S01(·, j) = 1``, one per column and per row.

Together they span the whole space (dimension N + 3m + 3n + 2, checked by
``tests/core/fitting/test_smoothing.py``), with a few redundant members.  Every
coefficient vector gives node parameters that satisfy (5)–(7) exactly.  The
maps below act in grid units.

The smoothing solver of :mod:`.smoothing` uses the node elements alone
(``sides=False, ridges=False``): a subspace of codimension 2m + 2n + 1 that
leaves out the side elements and ridges, every member still exactly C¹.  With
them the conjugate gradients need 1.5× (sides) to 10× (ridges) more
iterations for no measurable change of the fit (Franke + 1 % noise, 257²:
the same RMS error to four digits), so they are kept for the tests that
check the span, not for the solve.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from ..compiled import njit

_JIT = dict(cache=True, nogil=True, error_model="numpy")


class LocalBasis:
    """Index layout of the coefficient vector ``c = (g, right, top, ridge_x, ridge_y)``."""

    def __init__(self, m: int, n: int, sides: bool = True, ridges: bool = True):
        self.m, self.n = m, n
        self.shape_g = (m + 2, n + 2)
        self.sides, self.ridges = sides, ridges
        sizes = [(m + 2) * (n + 2), (n + 1) * sides, (m + 1) * sides, (m + 1) * ridges, (n + 1) * ridges]
        edges = np.cumsum([0] + sizes)
        self.g, self.right, self.top, self.ridge_x, self.ridge_y = (
            slice(int(a), int(b)) for a, b in zip(edges[:-1], edges[1:])
        )
        self.size = int(edges[-1])

    def split(self, c: np.ndarray, out: bool = False):
        """Views of ``c`` per family; families left out read zeros (or, for ``out``, scratch)."""
        m, n = self.m, self.n
        zn, zm = (np.empty(n + 1), np.empty(m + 1)) if out else (np.zeros(n + 1), np.zeros(m + 1))
        right, top = (c[self.right], c[self.top]) if self.sides else (zn, zm)
        rx, ry = (c[self.ridge_x], c[self.ridge_y]) if self.ridges else (zm, zn)
        return (c[self.g].reshape(m + 2, n + 2), right, top, rx, ry)

    def parameters(self, c: np.ndarray):
        """``(z, h S10, k S01, h k S11)`` of ``c``; the twist on cells ``(m, n)``, padded to ``(m+1, n+1)``."""
        m, n = self.m, self.n
        z, sx, sy, t = (np.empty((m + 1, n + 1)) for _ in range(4))
        to_parameters(*self.split(c), z, sx, sy, t)
        return z, sx, sy, t

    def adjoint(self, gz, gsx, gsy, gt, out: np.ndarray) -> np.ndarray:
        """``Bᵀ`` of gradients of the node parameters (twist gradient on cells only)."""
        from_gradients(gz, gsx, gsy, gt, *self.split(out, out=True))
        return out


@njit(parallel=True, **_JIT)
def to_parameters(g, right, top, rx, ry, z, sx, sy, t):
    mp1, np1 = z.shape
    m, n = mp1 - 1, np1 - 1
    for i in nb.prange(m + 1):
        for j in range(n + 1):
            g00 = g[i, j]
            g10 = g[i + 1, j]
            g01 = g[i, j + 1]
            g11 = g[i + 1, j + 1]
            mixed = g11 - g10 - g01 + g00
            z[i, j] = 0.25 * (g00 + g10 + g01 + g11) + mixed / 12.0
            sx[i, j] = 0.5 * (g10 - g00 + g11 - g01) + rx[i]
            sy[i, j] = 0.5 * (g01 - g00 + g11 - g10) + ry[j]
            t[i, j] = mixed if (i < m and j < n) else 0.0
    for j in range(n + 1):
        z[m, j] += right[j] / 3.0
        sx[m, j] += right[j]
    for i in range(m + 1):
        z[i, n] += top[i] / 3.0
        sy[i, n] += top[i]


@njit(parallel=True, **_JIT)
def from_gradients(gz, gsx, gsy, gt, og, oright, otop, orx, ory):
    mp1, np1 = gz.shape
    m, n = mp1 - 1, np1 - 1
    # node elements: a gather over the (up to) four nodes each control point reaches
    for a in nb.prange(m + 2):
        for b in range(n + 2):
            acc = 0.0
            for p in range(2):
                i = a - p
                if i < 0 or i > m:
                    continue
                for q in range(2):
                    j = b - q
                    if j < 0 or j > n:
                        continue
                    # g(a, b) is corner (p, q) of node (i, j)
                    su = 1.0 if p == 1 else -1.0
                    sv = 1.0 if q == 1 else -1.0
                    mixed = su * sv
                    w = 0.25 * gz[i, j] + mixed / 12.0 * gz[i, j] + 0.5 * su * gsx[i, j] + 0.5 * sv * gsy[i, j]
                    if i < m and j < n:
                        w += mixed * gt[i, j]
                    acc += w
            og[a, b] = acc
    for j in range(n + 1):
        oright[j] = gz[m, j] / 3.0 + gsx[m, j]
    for i in range(m + 1):
        otop[i] = gz[i, n] / 3.0 + gsy[i, n]
    for i in nb.prange(m + 1):
        acc = 0.0
        for j in range(n + 1):
            acc += gsx[i, j]
        orx[i] = acc
    for j in nb.prange(n + 1):
        acc = 0.0
        for i in range(m + 1):
            acc += gsy[i, j]
        ory[j] = acc
