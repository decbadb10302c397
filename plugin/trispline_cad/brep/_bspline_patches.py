"""Cut one clamped bicubic B-spline into patches of a few knot spans each, exactly (knot insertion).

OCC's default mass properties (``BRepGProp.VolumeProperties_s`` and
``SurfaceProperties_s`` without a tolerance: what CadQuery's ``Volume()``,
``Area()``, ``Center()`` and its ``<Z`` / ``>Z`` selectors use) integrate a face
with one tensor Gauss rule over the whole face: 8 points per knot span
(``BRepGProp_Face::VIntegrationOrder``) but at most ``math::GaussPointsMax()`` = 61
per direction, whatever the number of spans (``BRepGProp_Gauss::Compute``).  A
face of hundreds of spans gets less than one point per span, and a rough
terrain's volume, centre and wall centres come out wrong.  Faces of at most
:data:`SPANS_PER_FACE` spans per direction get at least 4 points per span
(``benchmarks/bench_bspline.py`` measures the error against the spans per face).

:func:`split_axis` raises the multiplicity of every cut knot from 1 to 3 (Boehm's
knot insertion, written with the blossom): the refined spline is the same
function, and it interpolates its pole at every cut, so neighbouring patches share
that row of poles exactly: the same numbers are the last row of one patch, the
first row of the next, and the poles of the 3-D edge curve between them.
"""

from __future__ import annotations

import numpy as np
from OCP.Geom import Geom_BSplineCurve, Geom_BSplineSurface
from OCP.Geom2d import Geom2d_Line
from OCP.GeomAbs import GeomAbs_C2
from OCP.gp import gp_Dir2d, gp_Pnt, gp_Pnt2d
from OCP.TColgp import TColgp_Array1OfPnt, TColgp_Array2OfPnt

from ._builder import FW, RV, Brep, Curve, int_array, real_array

__all__ = ["SPANS_PER_FACE", "cut_positions", "split_axis", "Axis", "Patches"]

#: Largest number of knot spans of one B-spline face in either direction: OCC's default rule gives
#: such a face 61 Gauss points per direction, at least 4 per span.
SPANS_PER_FACE = 15


def cut_positions(spans: int, per_face: int) -> np.ndarray:
    """Indices (into the distinct knots) of the cuts giving near-equal pieces of ``<= per_face`` spans."""
    pieces = -(-spans // per_face)
    return np.array([round(r * spans / pieces) for r in range(1, pieces)], dtype=int)


class Axis:
    """One direction of the refined B-spline: its knots, Greville abscissae and the patches' pole ranges.

    Attributes
    ----------
    t : ndarray
        The refined knot vector (clamped ends of multiplicity 4, cuts of multiplicity 3).
    greville : ndarray
        The Greville abscissae of ``t`` (the x or y coordinates of the poles), with the
        ends and every cut set to the knot itself exactly.
    breaks : ndarray of int
        Pole indices where the patches meet, with 0 and the last index: patch ``r`` has
        the poles ``breaks[r] .. breaks[r + 1]`` (both included).
    cuts : ndarray
        The knot values ``t`` at ``breaks`` (the domain ends included).
    """

    __slots__ = ("t", "greville", "breaks", "cuts")

    def __init__(self, t, greville, breaks, cuts):
        self.t, self.greville, self.breaks, self.cuts = t, greville, breaks, cuts

    @property
    def pieces(self) -> int:
        return self.breaks.size - 1

    def knots_mults(self, r: int) -> tuple[np.ndarray, np.ndarray]:
        """Distinct knots and multiplicities of patch ``r`` (a clamped cubic on its own interval)."""
        a, b = self.cuts[r], self.cuts[r + 1]
        inner = np.unique(self.t[(self.t > a) & (self.t < b)])
        knots = np.concatenate([[a], inner, [b]])
        mults = np.ones(knots.size, dtype=int)
        mults[0] = mults[-1] = 4
        return knots, mults


def split_axis(t: np.ndarray, coef: np.ndarray, per_face: int, axis: int) -> tuple[Axis, np.ndarray]:
    """Refine the cubic B-spline ``(t, coef)`` along ``axis`` so that it splits into pieces of ``<= per_face`` spans.

    Parameters
    ----------
    t : (N + 4,) ndarray
        Clamped knot vector with simple interior knots (a not-a-knot interpolant's).
    coef : ndarray
        Coefficients; ``coef.shape[axis] == N``.
    per_face : int
        Largest number of spans of a piece, ``>= 4`` (cuts at least 2 spans apart keep
        the insertions independent).
    axis : int

    Returns
    -------
    Axis, refined coefficients (the same function: every cut knot now of multiplicity 3).

    Notes
    -----
    With ``ξ = t[k]`` a simple knot, the poles ``P[k-3] = B(t[k-2], t[k-1], ξ)``,
    ``P[k-2] = B(t[k-1], ξ, t[k+1])``, ``P[k-1] = B(ξ, t[k+1], t[k+2])`` (``B`` the
    blossom) become ``P[k-3], A, C, D, P[k-1]`` with ``A = B(t[k-1], ξ, ξ)``,
    ``C = B(ξ, ξ, ξ) = S(ξ)``, ``D = B(ξ, ξ, t[k+1])``, each an affine combination
    of two neighbours (the blossom is affine in each argument).
    """
    if per_face < 4:
        raise ValueError(f"`per_face` must be >= 4, got {per_face}")
    c = np.moveaxis(np.asarray(coef, dtype=float), axis, 0)
    knots = np.unique(t)
    spans = knots.size - 1
    cut_values = knots[cut_positions(spans, per_face)]
    ks = np.searchsorted(t, cut_values)  # t[k] == ξ, simple
    if np.any(t[ks + 1] == t[ks]):
        raise ValueError("cut knots must be simple")
    xi = t[ks]
    tm2, tm1, tp1, tp2 = t[ks - 2], t[ks - 1], t[ks + 1], t[ks + 2]
    shape = (-1,) + (1,) * (c.ndim - 1)

    def w(values):
        return values.reshape(shape)

    p3, p2, p1 = c[ks - 3], c[ks - 2], c[ks - 1]
    A = (w(tp1 - xi) * p3 + w(xi - tm2) * p2) / w(tp1 - tm2)
    D = (w(tp2 - xi) * p2 + w(xi - tm1) * p1) / w(tp2 - tm1)
    C = (w(tp1 - xi) * A + w(xi - tm1) * D) / w(tp1 - tm1)
    pieces, breaks, previous = [], [0], 0
    size = 0
    for s, k in enumerate(ks.tolist()):
        pieces += [c[previous : k - 2], A[s : s + 1], C[s : s + 1], D[s : s + 1]]
        size += (k - 2 - previous) + 1
        breaks.append(size)  # the index of C
        size += 2
        previous = k - 1
    pieces.append(c[previous:])
    refined = np.concatenate(pieces, axis=0)
    breaks.append(refined.shape[0] - 1)
    t_new = np.sort(np.concatenate([t, xi, xi]))
    g = (t_new[1:-3] + t_new[2:-2] + t_new[3:-1]) / 3.0
    breaks = np.array(breaks, dtype=int)
    cuts = np.concatenate([[t[0]], xi, [t[-1]]])
    g[breaks] = cuts
    return Axis(t_new, g, breaks, cuts), np.moveaxis(refined, 0, axis)


# ---------------------------------------------------------------------------- OCC faces
def _occ_knots(knots: np.ndarray, mults: np.ndarray) -> tuple:
    return real_array(knots), int_array(mults)


def _surface(gx: np.ndarray, gy: np.ndarray, z: np.ndarray, u: tuple, v: tuple) -> Geom_BSplineSurface:
    """The bicubic B-spline with poles ``(gx[a], gy[c], z[a, c])``; ``u``, ``v``: OCC (knots, mults)."""
    arr = TColgp_Array2OfPnt(1, gx.size, 1, gy.size)
    zl, gyl = z.tolist(), gy.tolist()
    for a, xa in enumerate(gx.tolist(), 1):
        row = zl[a - 1]
        for c, yc in enumerate(gyl, 1):
            arr.SetValue(a, c, gp_Pnt(xa, yc, row[c - 1]))
    return Geom_BSplineSurface(arr, u[0], v[0], u[1], v[1], 3, 3)


def _curve(poles: np.ndarray, knots: tuple) -> Geom_BSplineCurve:
    """The cubic B-spline curve of ``poles`` (n, 3); ``knots``: OCC (knots, mults)."""
    arr = TColgp_Array1OfPnt(1, len(poles))
    for r, p in enumerate(poles.tolist(), 1):
        arr.SetValue(r, gp_Pnt(p[0], p[1], p[2]))
    return Geom_BSplineCurve(arr, knots[0], knots[1], 3)


class Patches:
    """The faces of one bicubic B-spline cut into patches, with shared vertices and edges.

    Attributes
    ----------
    faces : list of list of TopoDS_Face
        ``faces[i][j]`` covers ``[cx[i], cx[i+1]] × [cy[j], cy[j+1]]`` (``cx``, ``cy``
        the cuts of the two :class:`Axis`), on its own ``Geom_BSplineSurface`` with
        parameters ``(u, v) = (x, y)``.
    surfaces : list of list of Geom_BSplineSurface
    ax, ay : Axis
    boundary : (corner vertices, corner points, sides)
        What :func:`._builder.close_with_walls` takes: ``sides[k]`` lists
        ``(edge, along, Curve)`` from corner ``k`` to corner ``k + 1`` (corners
        counter-clockwise from ``(x_0, y_0)``).
    """

    def __init__(self, tx, ty, coef, brep: Brep, per_face: int):
        ax, c1 = split_axis(tx, coef, per_face, 0)
        ay, z = split_axis(ty, c1, per_face, 1)
        self.ax, self.ay = ax, ay
        gx, gy, bx, by = ax.greville, ay.greville, ax.breaks, ay.breaks
        px, py = ax.pieces, ay.pieces
        V = [[brep.vertex((ax.cuts[i], ay.cuts[j], z[bx[i], by[j]])) for j in range(py + 1)] for i in range(px + 1)]
        kx = [ax.knots_mults(i) for i in range(px)]
        ky = [ay.knots_mults(j) for j in range(py)]
        ox = [_occ_knots(*k) for k in kx]  # OCC arrays made once per piece, shared by its curves
        oy = [_occ_knots(*k) for k in ky]

        def row(i, j):  # poles of the curve along x at y = cy[j], piece i
            return np.stack(
                [
                    gx[bx[i] : bx[i + 1] + 1],
                    np.full(bx[i + 1] - bx[i] + 1, ay.cuts[j]),
                    z[bx[i] : bx[i + 1] + 1, by[j]],
                ],
                axis=-1,
            )

        def column(i, j):  # poles of the curve along y at x = cx[i], piece j
            return np.stack(
                [
                    np.full(by[j + 1] - by[j] + 1, ax.cuts[i]),
                    gy[by[j] : by[j + 1] + 1],
                    z[bx[i], by[j] : by[j + 1] + 1],
                ],
                axis=-1,
            )

        # H[i][j]: along x at y = cy[j], piece i;  E[i][j]: along y at x = cx[i], piece j
        H = [
            [
                brep.edge(_curve(row(i, j), ox[i]), V[i][j], V[i + 1][j], ax.cuts[i], ax.cuts[i + 1])
                for j in range(py + 1)
            ]
            for i in range(px)
        ]
        E = [
            [
                brep.edge(_curve(column(i, j), oy[j]), V[i][j], V[i][j + 1], ay.cuts[j], ay.cuts[j + 1])
                for j in range(py)
            ]
            for i in range(px + 1)
        ]
        # one pcurve object per grid line, shared by the faces on either side (OCC never edits geometry)
        along_x = [Geom2d_Line(gp_Pnt2d(0.0, float(c)), gp_Dir2d(1.0, 0.0)) for c in ay.cuts]
        along_y = [Geom2d_Line(gp_Pnt2d(float(c), 0.0), gp_Dir2d(0.0, 1.0)) for c in ax.cuts]
        self.surfaces = [
            [
                _surface(
                    gx[bx[i] : bx[i + 1] + 1],
                    gy[by[j] : by[j + 1] + 1],
                    z[bx[i] : bx[i + 1] + 1, by[j] : by[j + 1] + 1],
                    ox[i],
                    oy[j],
                )
                for j in range(py)
            ]
            for i in range(px)
        ]
        self.faces = [
            [
                brep.face(
                    self.surfaces[i][j],
                    (
                        (H[i][j], FW, along_x[j]),
                        (E[i + 1][j], FW, along_y[i + 1]),
                        (H[i][j + 1], RV, along_x[j + 1]),
                        (E[i][j], RV, along_y[i]),
                    ),
                )
                for j in range(py)
            ]
            for i in range(px)
        ]
        b = brep.b
        for i in range(px):  # the B-spline is C² across every cut
            for j in range(py):
                if j > 0:
                    b.Continuity(H[i][j], self.faces[i][j], self.faces[i][j - 1], GeomAbs_C2)
                if i > 0:
                    b.Continuity(E[i][j], self.faces[i][j], self.faces[i - 1][j], GeomAbs_C2)
        corners_v = [V[0][0], V[px][0], V[px][py], V[0][py]]
        corners_p = np.array(
            [
                [ax.cuts[0], ay.cuts[0], z[0, 0]],
                [ax.cuts[-1], ay.cuts[0], z[-1, 0]],
                [ax.cuts[-1], ay.cuts[-1], z[-1, -1]],
                [ax.cuts[0], ay.cuts[-1], z[0, -1]],
            ]
        )
        sides = [
            [(H[i][0], True, Curve(row(i, 0), kx[i])) for i in range(px)],
            [(E[px][j], True, Curve(column(px, j), ky[j])) for j in range(py)],
            [(H[i][py], False, Curve(row(i, py), kx[i])) for i in range(px - 1, -1, -1)],
            [(E[0][j], False, Curve(column(0, j), ky[j])) for j in range(py - 1, -1, -1)],
        ]
        self.boundary = (corners_v, corners_p, sides)
        self.lowest_pole = float(z.min())

    def values(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """z of the patch surfaces at the points ``(x, y)``, evaluated by OCC."""
        i = np.clip(np.searchsorted(self.ax.cuts, x, side="right") - 1, 0, self.ax.pieces - 1)
        j = np.clip(np.searchsorted(self.ay.cuts, y, side="right") - 1, 0, self.ay.pieces - 1)
        patch = i * self.ay.pieces + j
        order = np.argsort(patch, kind="stable")
        starts = np.searchsorted(patch[order], np.arange(self.ax.pieces * self.ay.pieces + 1))
        out = np.empty(x.size)
        for k in np.flatnonzero(np.diff(starts)).tolist():
            value = self.surfaces[k // self.ay.pieces][k % self.ay.pieces].Value
            at = order[starts[k] : starts[k + 1]]
            out[at] = [value(u, v).Z() for u, v in zip(x[at].tolist(), y[at].tolist())]
        return out
