"""The two cubic patches of a cell, and their exact polynomial forms.

Cell ``(i, j)`` is ``[x_i, x_{i+1}] × [y_j, y_{j+1}]``, cut by the diagonal from
``(x_i, y_j)`` to ``(x_{i+1}, y_{j+1})``.  With ``u = (x - x_i)/h``,
``v = (y - y_j)/k`` (``h = h_{i+1}``, ``k = k_{j+1}``):

* triangle I  (``v >= u``): nodes ``(i, j), (i, j+1), (i+1, j+1)``
* triangle II (``u >= v``): nodes ``(i, j), (i+1, j), (i+1, j+1)``

:func:`patch_I` and :func:`patch_II` are the paper's formulas written out
literally (with the erratum: the φ3 term of patch I carries ``f_{i+1,j+1}``).

Both patches are one polynomial ``P(s, t; d)`` of ten *local data*
``d = (F0, F1, F2, A0, A1, A2, B0, B1, B2, C)``:

* triangle I:  ``(s, t) = (u, v)``, ``F = f`` at the nodes ``(i,j), (i,j+1), (i+1,j+1)``,
  ``A = h S10`` and ``B = k S01`` at those nodes, ``C = h k S11(i, j)``;
* triangle II: ``(s, t) = (v, u)``, ``F = f`` at ``(i,j), (i+1,j), (i+1,j+1)``,
  ``A = k S01`` and ``B = h S10`` at those nodes, ``C = h k S11(i, j)``.

In ``(s, t)`` both triangles are the same reference triangle with vertices
``(0, 0), (0, 1), (1, 1)``.  :data:`MONOMIALS` maps ``d`` to the ten monomial
coefficients of ``P`` (order :data:`MONOMIAL_POWERS`); from those follow the
Bernstein–Bézier ordinates on the triangle and the bicubic control net over
the cell that the CAD side uses.
"""

from __future__ import annotations

from math import comb, factorial

import numpy as np

from ..compiled import njit
from .basis import phi1, phi2, phi3, phi4, phi5, phi6, phi7, phi8, phi9, phi10

__all__ = [
    "patch_I",
    "patch_II",
    "MONOMIAL_POWERS",
    "MONOMIALS",
    "BB_INDICES",
    "BERNSTEIN",
    "local_data",
    "fill_local_data",
    "monomial_coefficients",
    "bezier_ordinates",
    "bicubic_control_points",
]


def patch_I(u, v, f, sx, sy, sxy, h, k):
    """S_I of the paper on triangle I of a cell (literal formula, with the erratum).

    ``f, sx, sy`` are mappings from the node offsets ``(0, 0), (0, 1), (1, 1)`` (and
    ``(1, 0)``, unused here) to the node values; ``sxy`` is the twist at ``(i, j)``.
    Works on floats, arrays and sympy symbols.
    """
    return (
        f[0, 0] * phi1(v)
        + f[0, 1] * phi2(u, v)
        + f[1, 1] * phi3(u)
        + h * (sx[0, 0] * phi4(u, v) + sx[0, 1] * phi6(u, v) + sx[1, 1] * phi8(u))
        + k * (sy[0, 0] * phi5(v) + sy[0, 1] * phi7(u, v) + sy[1, 1] * phi9(u, v))
        + h * k * sxy * phi10(u, v)
    )


def patch_II(u, v, f, sx, sy, sxy, h, k):
    """S_II of the paper on triangle II of a cell (literal formula)."""
    return (
        f[0, 0] * phi1(u)
        + f[1, 0] * phi2(v, u)
        + f[1, 1] * phi3(v)
        + h * (sx[0, 0] * phi5(u) + sx[1, 0] * phi7(v, u) + sx[1, 1] * phi9(v, u))
        + k * (sy[0, 0] * phi4(v, u) + sy[1, 0] * phi6(v, u) + sy[1, 1] * phi8(v))
        + h * k * sxy * phi10(v, u)
    )


#: Powers ``(a, b)`` of the monomials ``s^a t^b``, in the order of :data:`MONOMIALS`' rows.
MONOMIAL_POWERS = ((0, 0), (1, 0), (0, 1), (2, 0), (1, 1), (0, 2), (3, 0), (2, 1), (1, 2), (0, 3))

#: ``coefficients = MONOMIALS @ d`` with ``d = (F0, F1, F2, A0, A1, A2, B0, B1, B2, C)``.
#: Expanded by hand from the basis functions; the tests prove it symbolically.
MONOMIALS = np.array(
    [
        #  F0  F1  F2  A0  A1  A2  B0  B1  B2   C
        [1, 0, 0, 0, 0, 0, 0, 0, 0, 0],  # 1
        [0, 0, 0, 1, 0, 0, 0, 0, 0, 0],  # s
        [0, 0, 0, 0, 0, 0, 1, 0, 0, 0],  # t
        [0, -3, 3, -2, 0, -1, 0, 1, -1, -1],  # s²
        [0, 0, 0, 0, 0, 0, 0, 0, 0, 1],  # s t
        [-3, 3, 0, 0, 0, 0, -2, -1, 0, 0],  # t²
        [0, 2, -2, 0, 1, 1, 0, 0, 0, 0],  # s³
        [0, 0, 0, 2, -2, 0, 0, -1, 1, 1],  # s² t
        [0, 0, 0, -1, 1, 0, 0, 0, 0, -1],  # s t²
        [2, -2, 0, 0, 0, 0, 1, 1, 0, 0],  # t³
    ],
    dtype=float,
)

#: Multi-indices ``(a, b, c)``, ``a + b + c = 3``, of the Bernstein–Bézier ordinates
#: ``b_abc``: ``a, b, c`` are the powers of the barycentric coordinates of the
#: triangle's first, second and third node (see :func:`bezier_ordinates`).
BB_INDICES = tuple((a, b, 3 - a - b) for a in range(3, -1, -1) for b in range(3 - a, -1, -1))


def _bernstein_matrix() -> np.ndarray:
    """``ordinates = B @ monomial_coefficients`` on the reference triangle.

    Barycentric coordinates of ``(s, t)`` with respect to ``(0,0), (0,1), (1,1)``
    are ``λ0 = 1 − t, λ1 = t − s, λ2 = s``; so ``s = λ2`` and ``t = λ1 + λ2``.
    A monomial ``s^p t^q = λ2^p (λ1 + λ2)^q (λ0 + λ1 + λ2)^(3-p-q)`` is expanded
    and its coefficient on ``λ0^a λ1^b λ2^c`` divided by the multinomial
    ``3!/(a! b! c!)``.
    """
    index = {abc: r for r, abc in enumerate(BB_INDICES)}
    out = np.zeros((10, 10))
    for col, (p, q) in enumerate(MONOMIAL_POWERS):
        r = 3 - p - q
        # (λ1 + λ2)^q (λ0 + λ1 + λ2)^r, times λ2^p
        for q2 in range(q + 1):  # λ2 power taken from (λ1 + λ2)^q
            for a in range(r + 1):  # λ0 power from the last factor
                for b2 in range(r - a + 1):  # λ1 power from the last factor
                    c2 = r - a - b2
                    coef = comb(q, q2) * comb(r, a) * comb(r - a, b2)
                    abc = (a, (q - q2) + b2, p + q2 + c2)
                    multinomial = factorial(3) // (factorial(abc[0]) * factorial(abc[1]) * factorial(abc[2]))
                    out[index[abc], col] += coef / multinomial
    return out


BERNSTEIN = _bernstein_matrix()

# u^a = sum_{p >= a} C(p, a) / C(3, a) B_p(u)  (degree-3 Bernstein basis)
_POWER_TO_BERNSTEIN = np.array([[comb(p, a) / comb(3, a) if p >= a else 0.0 for p in range(4)] for a in range(4)])


def local_data(x, y, z, sx, sy, sxy) -> np.ndarray:
    """The ten local data ``d`` of every triangle, shape ``(m, n, 2, 10)``.

    ``[..., 0, :]`` is triangle I, ``[..., 1, :]`` triangle II, in the order
    ``(F0, F1, F2, A0, A1, A2, B0, B1, B2, C)`` described in the module docstring.
    """
    h = np.diff(x)[:, None]
    k = np.diff(y)[None, :]
    m, n = len(x) - 1, len(y) - 1
    d = np.empty((m, n, 2, 10))
    c00, c01, c10, c11 = np.s_[:-1, :-1], np.s_[:-1, 1:], np.s_[1:, :-1], np.s_[1:, 1:]
    for tri, corner in ((0, c01), (1, c10)):
        nodes = (c00, corner, c11)
        a_arr, a_len, b_arr, b_len = (sx, h, sy, k) if tri == 0 else (sy, k, sx, h)
        for r, node in enumerate(nodes):
            d[:, :, tri, r] = z[node]
            d[:, :, tri, 3 + r] = a_len * a_arr[node]
            d[:, :, tri, 6 + r] = b_len * b_arr[node]
        d[:, :, tri, 9] = h * k * sxy[c00]
    return d


@njit(inline="always", cache=True, nogil=True)
def fill_local_data(z, sx, sy, sxy, i, j, h, k, tri, d):
    """:func:`local_data` of one triangle (``tri`` 0 = I, 1 = II) of cell ``(i, j)``,
    written into ``d`` (10,), for the compiled loops that walk the triangles."""
    ci = i + tri  # the corner: (i, j+1) for triangle I, (i+1, j) for II
    cj = j + 1 - tri
    if tri == 0:  # along the triangle's own s and t: (x, y) for I, (y, x) for II
        a, la, b, lb = sx, h, sy, k
    else:
        a, la, b, lb = sy, k, sx, h
    d[0] = z[i, j]
    d[1] = z[ci, cj]
    d[2] = z[i + 1, j + 1]
    d[3] = la * a[i, j]
    d[4] = la * a[ci, cj]
    d[5] = la * a[i + 1, j + 1]
    d[6] = lb * b[i, j]
    d[7] = lb * b[ci, cj]
    d[8] = lb * b[i + 1, j + 1]
    d[9] = h * k * sxy[i, j]


def monomial_coefficients(x, y, z, sx, sy, sxy) -> np.ndarray:
    """Monomial coefficients of ``P(s, t)`` per triangle, shape ``(m, n, 2, 10)``."""
    return local_data(x, y, z, sx, sy, sxy) @ MONOMIALS.T


def bezier_ordinates(x, y, z, sx, sy, sxy) -> np.ndarray:
    """Bernstein–Bézier ordinates of every triangle, shape ``(m, n, 2, 10)``."""
    return monomial_coefficients(x, y, z, sx, sy, sxy) @ BERNSTEIN.T


def bicubic_control_points(x, y, z, sx, sy, sxy) -> np.ndarray:
    """z control points of each triangle's cubic as a bicubic Bézier over its cell.

    Returns ``(m, n, 2, 4, 4)``: ``[i, j, tri, p, q]`` multiplies
    ``B_p(u) B_q(v)`` (``u, v`` the cell coordinates, Bernstein degree 3).  The
    cubic of total degree 3 is an exact special case of a bicubic; ``x`` and
    ``y`` are linear in ``u`` and ``v``, so the control net's x (y) coordinates
    are ``x_i + h p/3`` (``y_j + k q/3``).
    """
    c = monomial_coefficients(x, y, z, sx, sy, sxy)
    grid = np.zeros(c.shape[:3] + (4, 4))
    for r, (a, b) in enumerate(MONOMIAL_POWERS):
        grid[..., 0, a, b] = c[..., 0, r]  # triangle I: (s, t) = (u, v)
        grid[..., 1, b, a] = c[..., 1, r]  # triangle II: (s, t) = (v, u)
    return np.einsum("ap,...ab,bq->...pq", _POWER_TO_BERNSTEIN, grid, _POWER_TO_BERNSTEIN)
