"""OpenCascade B-rep of a :class:`~trispline_core.TriSpline`: exact trimmed Bézier faces, or one B-spline.

Exact mode (:func:`make_shell`, :func:`make_solid`)
    Every triangle of every cell becomes one face: the triangle's cubic written
    exactly as a bicubic ``Geom_BezierSurface`` over the cell parameter square
    ``[0, 1]²`` (``u`` along x, ``v`` along y), trimmed by the triangle's three
    edges.  The topology is shared: one ``TopoDS_Vertex`` per grid node and one
    ``TopoDS_Edge`` per grid edge (horizontal, vertical, diagonal), carrying the
    exact restriction of the surface (a cubic ``Geom_BezierCurve``) and, for
    each adjacent face, a degree-1 ``Geom2d_BezierCurve`` on ``[0, 1]`` in that
    face's ``(u, v)`` square, parametrised like the 3-D curve; interior edges are
    marked G1 between their two faces (``BRep_Builder.Continuity``).  The B-rep is
    put together with ``BRep_Builder`` (no sewing, no tolerance growth).

B-spline mode (:func:`make_bspline_face`, :func:`make_bspline_solid`)
    One bicubic ``Geom_BSplineSurface`` with parameters ``(u, v) = (x, y)``
    interpolating S on a refined grid; its deviation from S is measured on a
    dense lattice and the grid is refined until it is within ``tolerance``.

Solids add four planar side walls, bounded above by the very edges of the
surface boundary, and a flat base at ``z = base``.
"""

from __future__ import annotations

import contextlib
import gc
import math

import numpy as np
from OCP.BRep import BRep_Builder
from OCP.Geom import Geom_BezierCurve, Geom_BezierSurface, Geom_BSplineCurve, Geom_BSplineSurface, Geom_Line, Geom_Plane
from OCP.Geom2d import Geom2d_BezierCurve, Geom2d_BSplineCurve, Geom2d_Line
from OCP.GeomAbs import GeomAbs_G1
from OCP.gp import gp_Ax3, gp_Dir, gp_Dir2d, gp_Pnt, gp_Pnt2d
from OCP.TColgp import TColgp_Array1OfPnt, TColgp_Array1OfPnt2d, TColgp_Array2OfPnt
from OCP.TColStd import TColStd_Array1OfInteger, TColStd_Array1OfReal
from OCP.TopAbs import TopAbs_FORWARD, TopAbs_REVERSED
from OCP.TopoDS import TopoDS_Edge, TopoDS_Face, TopoDS_Shell, TopoDS_Solid, TopoDS_Vertex, TopoDS_Wire
from scipy.interpolate import BSpline, make_interp_spline

from trispline_core import BB_INDICES, MONOMIAL_POWERS, TriSpline

from ._checks import check_real, check_tolerance

__all__ = ["make_shell", "make_solid", "make_bspline_face", "make_bspline_solid", "MAX_EXACT_FACES",
           "MAX_BSPLINE_POLES", "TOLERANCE"]

#: Largest number of faces (``2 m n``, two triangles per cell) an exact B-rep may have.
#: Beyond it :func:`make_shell` and :func:`make_solid` refuse before allocating anything:
#: an OCC face costs a few kilobytes and booleans on 10⁵ faces take minutes.  Use
#: :func:`make_bspline_solid` or a mesh for larger grids.
MAX_EXACT_FACES = 200_000

#: Largest number of poles of the B-spline surface of :func:`make_bspline_face`.
MAX_BSPLINE_POLES = 1_000_000

#: Tolerance given to every vertex, edge and face (OCC's ``Precision::Confusion``).
TOLERANCE = 1e-7

_FW, _RV = TopAbs_FORWARD, TopAbs_REVERSED
_BB = {abc: r for r, abc in enumerate(BB_INDICES)}
#: Ordinates of an edge's cubic, from node a to node b of a triangle, t = 0..3.
_EDGE_01 = [_BB[3 - t, t, 0] for t in range(4)]
_EDGE_12 = [_BB[0, 3 - t, t] for t in range(4)]
_EDGE_02 = [_BB[3 - t, 0, t] for t in range(4)]


# ---------------------------------------------------------------------------- validation
def _check_spline(spline) -> TriSpline:
    if not isinstance(spline, TriSpline):
        raise TypeError(f"`spline` must be a trispline_core.TriSpline, got {type(spline).__name__}")
    return spline


def _check_exact_size(spline: TriSpline) -> None:
    m, n = spline.cells
    if 2 * m * n > MAX_EXACT_FACES:
        raise ValueError(f"`spline` has {m}×{n} cells, i.e. {2 * m * n} exact faces, more than "
                         f"MAX_EXACT_FACES = {MAX_EXACT_FACES}; use make_bspline_solid (mode='bspline') "
                         "or a mesh instead")


def _lattice_matrix() -> np.ndarray:
    """``values = L @ ordinates``: a cubic's values at the 10 lattice points (a, b, c)/3."""
    lam = np.array(BB_INDICES, dtype=float) / 3.0
    out = np.empty((10, 10))
    for col, (a, b, c) in enumerate(BB_INDICES):
        coef = math.factorial(3) / (math.factorial(a) * math.factorial(b) * math.factorial(c))
        out[:, col] = coef * lam[:, 0] ** a * lam[:, 1] ** b * lam[:, 2] ** c
    return out


_FROM_LATTICE = np.linalg.inv(_lattice_matrix())
_CORNERS = [_BB[3, 0, 0], _BB[0, 3, 0], _BB[0, 0, 3]]


def _surface_minimum_exceeds(spline: TriSpline, base: float, max_depth: int = 40) -> tuple[bool, float]:
    """Whether ``min S > base``, decided exactly by Bernstein–Bézier subdivision.

    The ordinates of a cubic bound it from below on its triangle (convex hull)
    and its corner values from above.  Triangles whose lower bound is not above
    ``base`` are split into four (midpoint subdivision, ordinates recomputed
    from the 10 lattice values) until every bound clears ``base`` (True) or a
    corner value is ``<= base`` (False).  Returns also the smallest corner value
    seen (an upper bound of the minimum).
    """
    ords = spline.bezier_ordinates().reshape(-1, 10)
    upper = float(spline.z.min())
    if base >= upper:
        return False, upper
    if base < ords.min():
        return True, upper
    coef = spline.monomial_coefficients().reshape(-1, 10)
    keep = np.flatnonzero(ords.min(axis=1) <= base)
    owner = keep
    # reference triangle in (s, t): nodes (0, 0), (0, 1), (1, 1), for both triangle kinds
    tri = np.broadcast_to(np.array([[0.0, 0.0], [0.0, 1.0], [1.0, 1.0]]), (keep.size, 3, 2)).copy()
    lam = np.array(BB_INDICES, dtype=float) / 3.0
    for _ in range(max_depth):
        a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
        ab, bc, ca = (a + b) / 2, (b + c) / 2, (c + a) / 2
        tri = np.concatenate([np.stack(t, axis=1) for t in ((a, ab, ca), (ab, b, bc), (ca, bc, c), (ab, bc, ca))])
        owner = np.tile(owner, 4)
        pts = np.einsum("rk,tkd->trd", lam, tri)                   # (T, 10, 2) lattice points
        vals = np.zeros(pts.shape[:2])
        for r, (p, q) in enumerate(MONOMIAL_POWERS):
            vals += coef[owner, r][:, None] * pts[..., 0] ** p * pts[..., 1] ** q
        sub = vals @ _FROM_LATTICE.T
        upper = min(upper, float(sub[:, _CORNERS].min()))
        if base >= upper:
            return False, upper
        low = sub.min(axis=1) <= base
        if not low.any():
            return True, upper
        if low.sum() > 500_000:
            break
        tri, owner = tri[low], owner[low]
    return False, upper      # base is within rounding of the minimum


def _check_base(spline: TriSpline, base) -> float:
    base = check_real(base, "base")
    below, upper = _surface_minimum_exceeds(spline, base)
    if not below:
        raise ValueError(f"`base` = {base!r} must lie below the surface minimum (about {upper!r}); "
                         "choose a smaller base")
    return base


# ---------------------------------------------------------------------------- OCC geometry
@contextlib.contextmanager
def _gc_paused():
    """Pause Python's cyclic garbage collector while ~10⁵ OCC wrappers are created.

    The builders make no reference cycles; with the collector on, its repeated
    full passes over the live wrappers cost about as much as the build itself.
    The previous state is restored.
    """
    was_enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was_enabled:
            gc.enable()


def _pnt(p) -> gp_Pnt:
    return gp_Pnt(p[0], p[1], p[2])


def _bezier_curve(poles: list) -> Geom_BezierCurve:
    arr = TColgp_Array1OfPnt(1, len(poles))
    for r, p in enumerate(poles, 1):
        arr.SetValue(r, gp_Pnt(p[0], p[1], p[2]))
    return Geom_BezierCurve(arr)


def _bezier_curve2d(poles: list) -> Geom2d_BezierCurve:
    arr = TColgp_Array1OfPnt2d(1, len(poles))
    for r, p in enumerate(poles, 1):
        arr.SetValue(r, gp_Pnt2d(p[0], p[1]))
    return Geom2d_BezierCurve(arr)


def _real_array(values) -> TColStd_Array1OfReal:
    arr = TColStd_Array1OfReal(1, len(values))
    for r, v in enumerate(values, 1):
        arr.SetValue(r, float(v))
    return arr


def _int_array(values) -> TColStd_Array1OfInteger:
    arr = TColStd_Array1OfInteger(1, len(values))
    for r, v in enumerate(values, 1):
        arr.SetValue(r, int(v))
    return arr


def _knots_mults(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    knots, mults = np.unique(t, return_counts=True)
    return knots, mults


class _Curve:
    """A 3-D edge curve as poles plus a kind, so that its pcurve on a wall can be made exactly.

    ``kind`` is ``None`` for a Bézier curve on ``[0, 1]``, or ``(knots, mults)``
    for a cubic B-spline curve.
    """

    __slots__ = ("poles", "kind")

    def __init__(self, poles: np.ndarray, kind=None):
        self.poles = poles
        self.kind = kind

    def curve3d(self):
        if self.kind is None:
            return _bezier_curve(self.poles.tolist())
        knots, mults = self.kind
        arr = TColgp_Array1OfPnt(1, len(self.poles))
        for r, p in enumerate(self.poles.tolist(), 1):
            arr.SetValue(r, gp_Pnt(*p))
        return Geom_BSplineCurve(arr, _real_array(knots), _int_array(mults), 3)

    def curve2d(self, poles2d: np.ndarray):
        if self.kind is None:
            return _bezier_curve2d(poles2d.tolist())
        knots, mults = self.kind
        arr = TColgp_Array1OfPnt2d(1, len(poles2d))
        for r, p in enumerate(poles2d.tolist(), 1):
            arr.SetValue(r, gp_Pnt2d(*p))
        return Geom2d_BSplineCurve(arr, _real_array(knots), _int_array(mults), 3)


class _Brep:
    """Thin wrapper of ``BRep_Builder`` making vertices, edges, wires and faces."""

    def __init__(self):
        self.b = BRep_Builder()

    def vertex(self, p) -> TopoDS_Vertex:
        v = TopoDS_Vertex()
        self.b.MakeVertex(v, gp_Pnt(p[0], p[1], p[2]), TOLERANCE)
        return v

    def edge(self, curve, v0: TopoDS_Vertex, v1: TopoDS_Vertex, first: float, last: float) -> TopoDS_Edge:
        e = TopoDS_Edge()
        b = self.b
        b.MakeEdge(e, curve, TOLERANCE)
        b.Add(e, v0)                 # vertices are FORWARD: the start
        b.Add(e, v1.Reversed())      # REVERSED: the end
        b.Range(e, first, last)
        b.SameParameter(e, True)
        b.SameRange(e, True)
        return e

    def face(self, surface, loop) -> TopoDS_Face:
        """A face on ``surface`` bounded by one wire: ``loop`` of (edge, orientation, pcurve)."""
        f = TopoDS_Face()
        b = self.b
        b.MakeFace(f, surface, TOLERANCE)
        w = TopoDS_Wire()
        b.MakeWire(w)
        for e, orient, pcurve in loop:
            b.UpdateEdge(e, pcurve, f, TOLERANCE)
            b.Add(w, e.Oriented(orient))
        w.Closed(True)
        b.Add(f, w)
        return f


# ---------------------------------------------------------------------------- exact surface
def _edge_poles(spline: TriSpline):
    """3-D control points of every grid edge's cubic, from the Bézier ordinates.

    Returns ``(horizontal (m, n+1, 4, 3), vertical (m+1, n, 4, 3), diagonal (m, n, 4, 3))``;
    a horizontal edge runs from node ``(i, j)`` to ``(i+1, j)``, a vertical one from
    ``(i, j)`` to ``(i, j+1)``, a diagonal one from ``(i, j)`` to ``(i+1, j+1)``.
    """
    x, y = spline.x, spline.y
    m, n = spline.cells
    b = spline.bezier_ordinates()
    t = np.arange(4) / 3.0
    xt = x[:-1, None] + np.diff(x)[:, None] * t            # (m, 4)
    yt = y[:-1, None] + np.diff(y)[:, None] * t            # (n, 4)

    hz = np.empty((m, n + 1, 4))
    hz[:, :n] = b[:, :, 1][..., _EDGE_01]                    # bottom edge of triangle II
    hz[:, n] = b[:, n - 1, 0][..., _EDGE_12]                 # top edge of triangle I, last row
    vz = np.empty((m + 1, n, 4))
    vz[:m] = b[:, :, 0][..., _EDGE_01]                       # left edge of triangle I
    vz[m] = b[m - 1, :, 1][..., _EDGE_12]                    # right edge of triangle II, last column
    dz = b[:, :, 0][..., _EDGE_02]

    horiz = np.stack(np.broadcast_arrays(xt[:, None, :], y[None, :, None], hz), axis=-1)
    vert = np.stack(np.broadcast_arrays(x[:, None, None], yt[None, :, :], vz), axis=-1)
    diag = np.stack(np.broadcast_arrays(xt[:, None, :], yt[None, :, :], dz), axis=-1)
    return horiz, vert, diag


def _surface_poles(spline: TriSpline) -> np.ndarray:
    """Bicubic Bézier control nets, ``(m, n, 2, 4, 4, 3)``: ``[i, j, tri, p, q]`` is pole (p+1, q+1)."""
    x, y = spline.x, spline.y
    t = np.arange(4) / 3.0
    xt = x[:-1, None] + np.diff(x)[:, None] * t
    yt = y[:-1, None] + np.diff(y)[:, None] * t
    z = spline.bicubic_control_points()
    xs = xt[:, None, None, :, None]
    ys = yt[None, :, None, None, :]
    return np.stack(np.broadcast_arrays(xs, ys, z), axis=-1)


def _unit_pcurves() -> dict[str, Geom2d_BezierCurve]:
    """The five degree-1 pcurves of the cell square on ``[0, 1]``.

    Every face has its own pcurve entry on each of its edges, but the five
    ``Geom2d`` objects are shared (OCC treats geometry as immutable and
    replaces, never edits, a pcurve); this saves ~0.3 s per 10⁴ faces.
    """
    return {"v=0": _bezier_curve2d([(0, 0), (1, 0)]), "v=1": _bezier_curve2d([(0, 1), (1, 1)]),
            "u=0": _bezier_curve2d([(0, 0), (0, 1)]), "u=1": _bezier_curve2d([(1, 0), (1, 1)]),
            "u=v": _bezier_curve2d([(0, 0), (1, 1)])}


def _build_exact(spline: TriSpline, brep: _Brep, shell: TopoDS_Shell):
    """Add the 2 m n exact faces to ``shell``; return the boundary for the walls.

    Boundary: ``(corner vertices, corner points, sides)`` where ``sides[k]`` lists
    ``(edge, along, _Curve)`` from corner k to corner k+1 (corners counter-clockwise
    from ``(x_0, y_0)``), ``along`` telling whether the edge runs that way.
    """
    m, n = spline.cells
    horiz, vert, diag = _edge_poles(spline)
    nodes = np.stack(np.broadcast_arrays(spline.x[:, None], spline.y[None, :], spline.z), axis=-1).tolist()
    V = [[brep.vertex(p) for p in row] for row in nodes]

    H = [[None] * (n + 1) for _ in range(m)]
    hl = horiz.tolist()
    for i in range(m):
        for j in range(n + 1):
            H[i][j] = brep.edge(_bezier_curve(hl[i][j]), V[i][j], V[i + 1][j], 0.0, 1.0)
    Ve = [[None] * n for _ in range(m + 1)]
    vl = vert.tolist()
    for i in range(m + 1):
        for j in range(n):
            Ve[i][j] = brep.edge(_bezier_curve(vl[i][j]), V[i][j], V[i][j + 1], 0.0, 1.0)
    D = [[None] * n for _ in range(m)]
    dl = diag.tolist()
    for i in range(m):
        for j in range(n):
            D[i][j] = brep.edge(_bezier_curve(dl[i][j]), V[i][j], V[i + 1][j + 1], 0.0, 1.0)

    pc = _unit_pcurves()
    poles = _surface_poles(spline).tolist()
    b = brep.b
    F = [[[None, None] for _ in range(n)] for _ in range(m)]
    for i in range(m):
        for j in range(n):
            for tri in (0, 1):
                net = poles[i][j][tri]
                arr = TColgp_Array2OfPnt(1, 4, 1, 4)
                for p in range(4):
                    row = net[p]
                    for q in range(4):
                        arr.SetValue(p + 1, q + 1, gp_Pnt(*row[q]))
                surface = Geom_BezierSurface(arr)
                if tri == 0:     # triangle I: (0,0) -> (1,1) -> (0,1) -> (0,0)
                    loop = ((D[i][j], _FW, pc["u=v"]), (H[i][j + 1], _RV, pc["v=1"]), (Ve[i][j], _RV, pc["u=0"]))
                else:            # triangle II: (0,0) -> (1,0) -> (1,1) -> (0,0)
                    loop = ((H[i][j], _FW, pc["v=0"]), (Ve[i + 1][j], _FW, pc["u=1"]), (D[i][j], _RV, pc["u=v"]))
                face = F[i][j][tri] = brep.face(surface, loop)
                b.Add(shell, face)
    # record that S is G1 (tangent-continuous) across every interior edge
    for i in range(m):
        for j in range(n):
            b.Continuity(D[i][j], F[i][j][0], F[i][j][1], GeomAbs_G1)
            if j > 0:
                b.Continuity(H[i][j], F[i][j][1], F[i][j - 1][0], GeomAbs_G1)
            if i > 0:
                b.Continuity(Ve[i][j], F[i][j][0], F[i - 1][j][1], GeomAbs_G1)

    corners_v = [V[0][0], V[m][0], V[m][n], V[0][n]]
    corners_p = np.array([nodes[0][0], nodes[m][0], nodes[m][n], nodes[0][n]])
    sides = [
        [(H[i][0], True, _Curve(horiz[i, 0])) for i in range(m)],
        [(Ve[m][j], True, _Curve(vert[m, j])) for j in range(n)],
        [(H[i][n], False, _Curve(horiz[i, n])) for i in range(m - 1, -1, -1)],
        [(Ve[0][j], False, _Curve(vert[0, j])) for j in range(n - 1, -1, -1)],
    ]
    return corners_v, corners_p, sides


# ---------------------------------------------------------------------------- walls and base
def _line(brep: _Brep, p0: np.ndarray, p1: np.ndarray, v0, v1):
    """A straight edge ``p0 -> p1`` parametrised by arc length; returns (edge, length, unit direction)."""
    d = p1 - p0
    length = float(np.linalg.norm(d))
    d = d / length
    return brep.edge(Geom_Line(_pnt(p0), gp_Dir(*d.tolist())), v0, v1, 0.0, length), length, d


def _plane_coords(points: np.ndarray, origin: np.ndarray, xdir: np.ndarray, ydir: np.ndarray) -> np.ndarray:
    rel = points - origin
    return np.stack([rel @ xdir, rel @ ydir], axis=-1)


def _close_with_walls(brep: _Brep, shell: TopoDS_Shell, base: float, corners_v, corners_p, sides) -> TopoDS_Solid:
    """Add four planar walls and the base face to ``shell`` and make the solid."""
    b = brep.b
    zdir = np.array([0.0, 0.0, 1.0])
    low = corners_p.copy()
    low[:, 2] = base
    low_v = [brep.vertex(p) for p in low]
    # vertical corner edges, upwards from the base
    posts = [_line(brep, low[k], corners_p[k], low_v[k], corners_v[k]) for k in range(4)]
    # base edges, corner k -> corner k+1
    rims = [_line(brep, low[k], low[(k + 1) % 4], low_v[k], low_v[(k + 1) % 4]) for k in range(4)]
    for k in range(4):
        k1 = (k + 1) % 4
        origin = low[k]
        xdir = rims[k][2]
        normal = np.cross(xdir, zdir)                       # outward
        plane = Geom_Plane(gp_Ax3(_pnt(origin), gp_Dir(*normal.tolist()), gp_Dir(*xdir.tolist())))
        width = rims[k][1]
        loop = [(rims[k][0], _FW, Geom2d_Line(gp_Pnt2d(0.0, 0.0), gp_Dir2d(1.0, 0.0))),
                (posts[k1][0], _FW, Geom2d_Line(gp_Pnt2d(width, 0.0), gp_Dir2d(0.0, 1.0)))]
        for edge, along, curve in reversed(sides[k]):
            uv = _plane_coords(curve.poles, origin, xdir, zdir)
            loop.append((edge, _RV if along else _FW, curve.curve2d(uv)))
        loop.append((posts[k][0], _RV, Geom2d_Line(gp_Pnt2d(0.0, 0.0), gp_Dir2d(0.0, 1.0))))
        b.Add(shell, brep.face(plane, loop))
    # the base: normal -z, x axis +x, so plane y axis is -y
    origin, xdir, ydir = low[0], np.array([1.0, 0.0, 0.0]), np.array([0.0, -1.0, 0.0])
    plane = Geom_Plane(gp_Ax3(_pnt(origin), gp_Dir(0.0, 0.0, -1.0), gp_Dir(1.0, 0.0, 0.0)))
    loop = []
    for k in (3, 2, 1, 0):
        start = _plane_coords(low[k], origin, xdir, ydir)
        d = _plane_coords(rims[k][2], np.zeros(3), xdir, ydir)
        loop.append((rims[k][0], _RV, Geom2d_Line(gp_Pnt2d(*start.tolist()), gp_Dir2d(*d.tolist()))))
    b.Add(shell, brep.face(plane, loop))
    shell.Closed(True)
    solid = TopoDS_Solid()
    b.MakeSolid(solid)
    b.Add(solid, shell)
    return solid


# ---------------------------------------------------------------------------- public: exact
def make_shell(spline: TriSpline) -> TopoDS_Shell:
    """Exact C¹ OCC shell of ``spline``: one trimmed bicubic Bézier face per triangle.

    Parameters
    ----------
    spline : TriSpline
        At most ``MAX_EXACT_FACES / 2`` cells.

    Returns
    -------
    OCP.TopoDS.TopoDS_Shell
        ``2 m n`` faces (triangle I then II of each cell, cells in ``i``-major
        order), ``(m+1)(n+1)`` vertices and ``m(n+1) + (m+1)n + mn`` edges, all
        shared between neighbouring faces.  Face normals point up (+z).

    Notes
    -----
    The face of triangle I (II) of cell ``(i, j)`` lies on the Bézier surface
    with poles ``(x_i + h p/3, y_j + k q/3, c_pq)``, ``c`` from
    :meth:`TriSpline.bicubic_control_points`, trimmed to ``v >= u``
    (``u >= v``).  The edge curves are the exact cubics whose control ordinates
    are the triangle's Bézier ordinates along that edge.  Since S is C¹, the
    normals of the two faces at an interior edge agree (to rounding).

    Examples
    --------
    >>> import numpy as np
    >>> from trispline_core import TriSpline
    >>> x = np.linspace(0, 1, 4); y = np.linspace(0, 1, 3)
    >>> s = TriSpline(x, y, np.add.outer(x ** 2, y))
    >>> from OCP.BRepCheck import BRepCheck_Analyzer
    >>> shell = make_shell(s)
    >>> BRepCheck_Analyzer(shell).IsValid()
    True
    """
    _check_spline(spline)
    _check_exact_size(spline)
    brep = _Brep()
    shell = TopoDS_Shell()
    brep.b.MakeShell(shell)
    with _gc_paused():
        _build_exact(spline, brep, shell)
    shell.Closed(False)
    return shell


def make_solid(spline: TriSpline, base: float) -> TopoDS_Solid:
    """Exact OCC solid under ``spline`` down to the plane ``z = base``.

    Parameters
    ----------
    spline : TriSpline
        At most ``MAX_EXACT_FACES / 2`` cells.
    base : float
        Height of the flat bottom; must lie strictly below the surface minimum
        (decided exactly, by Bernstein–Bézier subdivision).

    Returns
    -------
    OCP.TopoDS.TopoDS_Solid
        The shell of :func:`make_shell` closed by four planar side walls (bounded
        above by the very boundary edges of the surface) and a planar base; its
        volume is ``spline.integral() - base * area``.

    Raises
    ------
    ValueError
        If ``base`` is not finite or not below the surface, or the grid is too large.

    Notes
    -----
    Interior edges are marked G1, so OCC sees one smooth top.  The solid works
    in CadQuery booleans (holes, cuts, intersections, unions, ``shell``) and
    STEP/BREP round trips.  Fillets work on the base edges and along chains of
    wall/top edges; on a vertical wall edge only with a radius small next to
    the corner cell (OCC fails, "command not done", when the fillet's end must
    cross a diagonal or another face of the top).
    """
    _check_spline(spline)
    _check_exact_size(spline)
    base = _check_base(spline, base)
    brep = _Brep()
    shell = TopoDS_Shell()
    brep.b.MakeShell(shell)
    with _gc_paused():
        boundary = _build_exact(spline, brep, shell)
        return _close_with_walls(brep, shell, base, *boundary)


# ---------------------------------------------------------------------------- B-spline mode
_SAMPLES_PER_SPAN = 8     # lattice steps per knot span when measuring the deviation
_SAFETY = 0.9             # accept a sampled deviation up to 0.9 tolerance (the sample may miss ~1 %)
_BLOCK = 250_000          # lattice points evaluated at once


def _refined_axis(t: np.ndarray, r: int) -> np.ndarray:
    """Every cell of the axis ``t`` split into ``r`` equal parts (nodes kept)."""
    steps = np.diff(t)[:, None] * (np.arange(r) / r)
    return np.append((t[:-1, None] + steps).ravel(), t[-1])


def _fit(spline: TriSpline, rx: int, ry: int):
    """Tensor not-a-knot cubic interpolant of S on the grid refined ``rx × ry`` times."""
    sx, sy = _refined_axis(spline.x, rx), _refined_axis(spline.y, ry)
    values = spline.grid(sx, sy)
    along_x = make_interp_spline(sx, values, k=3, axis=0)
    both = make_interp_spline(sy, along_x.c, k=3, axis=1)
    return along_x.t, both.t, both.c.T        # knots in x, knots in y, coefficients (Nx, Ny)


def _greville(t: np.ndarray, exact_ends: tuple[float, float]) -> np.ndarray:
    g = (t[1:-3] + t[2:-2] + t[3:-1]) / 3.0
    g[0], g[-1] = exact_ends
    return g


def _measure(spline: TriSpline, tx, ty, coef, per_cell: int) -> float:
    """max |B - S| on the lattice of ``per_cell`` steps per cell side.

    The lattice holds the nodes and points on every cell edge and diagonal
    (``u = v`` lattice points); it is evaluated in blocks of rows to bound memory.
    """
    qx, qy = _refined_axis(spline.x, per_cell), _refined_axis(spline.y, per_cell)
    by_c = (BSpline.design_matrix(qy, ty, 3) @ coef.T).T          # (Nx, len(qy))
    rows = max(1, _BLOCK // qy.size)
    worst = 0.0
    for start in range(0, qx.size, rows):
        block = qx[start:start + rows]
        fitted = BSpline.design_matrix(block, tx, 3) @ by_c
        worst = max(worst, float(np.abs(fitted - spline.grid(block, qy)).max()))
    return worst


def _bspline_surface(tx, ty, coef, spline: TriSpline) -> Geom_BSplineSurface:
    gx = _greville(tx, (spline.x[0], spline.x[-1]))
    gy = _greville(ty, (spline.y[0], spline.y[-1]))
    arr = TColgp_Array2OfPnt(1, gx.size, 1, gy.size)
    cl = coef.tolist()
    gyl = gy.tolist()
    for a, xa in enumerate(gx.tolist()):
        row = cl[a]
        for c, yc in enumerate(gyl):
            arr.SetValue(a + 1, c + 1, gp_Pnt(xa, yc, row[c]))
    kx, mx = _knots_mults(tx)
    ky, my = _knots_mults(ty)
    return Geom_BSplineSurface(arr, _real_array(kx), _real_array(ky), _int_array(mx), _int_array(my), 3, 3)


def _occ_deviation(surface: Geom_BSplineSurface, spline: TriSpline, samples: int = 2000) -> float:
    """max |B - S| on up to ``samples`` points evaluated by OCC itself (cell centres and diagonal points)."""
    m, n = spline.cells
    rng = np.random.default_rng(0)
    i = rng.integers(0, m, samples)
    j = rng.integers(0, n, samples)
    u = rng.random(samples)
    v = np.where(rng.random(samples) < 0.5, u, rng.random(samples))      # half of them on diagonals
    x = spline.x[i] + np.diff(spline.x)[i] * u
    y = spline.y[j] + np.diff(spline.y)[j] * v
    z = np.array([surface.Value(a, b).Z() for a, b in zip(x.tolist(), y.tolist())])
    return float(np.abs(z - spline(x, y)).max())


def _approximate(spline: TriSpline, tolerance: float):
    m, n = spline.cells

    def fits(rx, ry):
        return (m * rx + 3) * (n * ry + 3) <= MAX_BSPLINE_POLES

    rx, ry = max(1, -(-3 // m)), max(1, -(-3 // n))
    if not fits(rx, ry):
        raise ValueError(f"`spline` has {m}×{n} cells, too many for one B-spline face of at most "
                         f"MAX_BSPLINE_POLES = {MAX_BSPLINE_POLES} poles; use a mesh instead")
    while True:
        tx, ty, coef = _fit(spline, rx, ry)
        deviation = _measure(spline, tx, ty, coef, _SAMPLES_PER_SPAN * max(rx, ry))
        if deviation <= _SAFETY * tolerance:
            break
        factor = max(2, math.ceil(math.sqrt(deviation / (_SAFETY * tolerance))))
        if not fits(rx * factor, ry * factor):
            # the largest refinement within the pole limit, if it is still finer than this one
            factor = max(f for f in range(1, factor) if fits(rx * f, ry * f))
            if factor == 1:
                raise ValueError(f"`tolerance` = {tolerance!r} cannot be reached with at most "
                                 f"MAX_BSPLINE_POLES = {MAX_BSPLINE_POLES} poles: the finest refinement "
                                 f"that fits ({rx}×{ry} per cell) deviates by {deviation:.3g}; choose a "
                                 "larger tolerance or the exact mode")
        rx, ry = rx * factor, ry * factor
    surface = _bspline_surface(tx, ty, coef, spline)
    deviation = max(deviation, _occ_deviation(surface, spline))
    return surface, tx, ty, coef, deviation


def _build_bspline_face(spline: TriSpline, tolerance: float, brep: _Brep):
    surface, tx, ty, coef, deviation = _approximate(spline, tolerance)
    x0, x1, y0, y1 = spline.bounds
    gx = _greville(tx, (x0, x1))
    gy = _greville(ty, (y0, y1))
    kx, ky = _knots_mults(tx), _knots_mults(ty)
    # boundary curves: pole rows of the clamped surface, parametrised by x (or y)
    bottom = _Curve(np.stack([gx, np.full_like(gx, y0), coef[:, 0]], axis=-1), kx)
    top = _Curve(np.stack([gx, np.full_like(gx, y1), coef[:, -1]], axis=-1), kx)
    left = _Curve(np.stack([np.full_like(gy, x0), gy, coef[0, :]], axis=-1), ky)
    right = _Curve(np.stack([np.full_like(gy, x1), gy, coef[-1, :]], axis=-1), ky)
    corners_p = np.array([[x0, y0, coef[0, 0]], [x1, y0, coef[-1, 0]], [x1, y1, coef[-1, -1]],
                          [x0, y1, coef[0, -1]]])
    cv = [brep.vertex(p) for p in corners_p]
    e_bottom = brep.edge(bottom.curve3d(), cv[0], cv[1], x0, x1)
    e_right = brep.edge(right.curve3d(), cv[1], cv[2], y0, y1)
    e_top = brep.edge(top.curve3d(), cv[3], cv[2], x0, x1)
    e_left = brep.edge(left.curve3d(), cv[0], cv[3], y0, y1)
    loop = ((e_bottom, _FW, Geom2d_Line(gp_Pnt2d(0.0, y0), gp_Dir2d(1.0, 0.0))),
            (e_right, _FW, Geom2d_Line(gp_Pnt2d(x1, 0.0), gp_Dir2d(0.0, 1.0))),
            (e_top, _RV, Geom2d_Line(gp_Pnt2d(0.0, y1), gp_Dir2d(1.0, 0.0))),
            (e_left, _RV, Geom2d_Line(gp_Pnt2d(x0, 0.0), gp_Dir2d(0.0, 1.0))))
    face = brep.face(surface, loop)
    sides = [[(e_bottom, True, bottom)], [(e_right, True, right)], [(e_top, False, top)], [(e_left, False, left)]]
    return face, deviation, (cv, corners_p, sides), float(coef.min())


def make_bspline_face(spline: TriSpline, tolerance: float = 1e-3) -> tuple[TopoDS_Face, float]:
    """One bicubic B-spline face approximating ``spline`` within ``tolerance``.

    Parameters
    ----------
    spline : TriSpline
    tolerance : float, optional
        Largest allowed ``|B(x, y) - S(x, y)|`` (vertical distance, an upper
        bound of the normal distance).

    Returns
    -------
    face : OCP.TopoDS.TopoDS_Face
        On a ``Geom_BSplineSurface`` with parameters ``(u, v) = (x, y)`` exactly
        (its x and y poles are the Greville abscissae of the knots).
    deviation : float
        The measured ``max |B - S|``: on the lattice of ``8 r`` steps per cell
        side (8 per knot span; nodes, cell edges and diagonals included; ``r``
        the refinement), and on 2000 random points (half on diagonals)
        evaluated by OCC itself.  It is a sampled maximum; refinement stops
        only once it is below ``0.9 tolerance``, which covers what the sample
        may miss (about 1 % in tests).

    Notes
    -----
    B is the tensor not-a-knot cubic interpolant (C²) of S on the grid whose
    every cell is split ``r`` times in each direction.  S is only C¹ (its second
    derivatives jump across grid lines and diagonals), so the error decays like
    ``r⁻²``; ``r`` grows until the deviation is within ``0.9 tolerance``, or the
    pole count would exceed ``MAX_BSPLINE_POLES`` (ValueError).
    """
    _check_spline(spline)
    tolerance = check_tolerance(tolerance)
    face, deviation, _, _ = _build_bspline_face(spline, tolerance, _Brep())
    return face, deviation


def make_bspline_solid(spline: TriSpline, base: float, tolerance: float = 1e-3) -> tuple[TopoDS_Solid, float]:
    """Solid under the B-spline face of :func:`make_bspline_face`, down to ``z = base``.

    The four planar walls are bounded above by the B-spline's boundary edges
    (the same ``TopoDS_Edge`` objects as the face).  ``base`` must lie below the
    minimum of S and below every pole of the B-spline (whose convex hull bounds
    it); returns ``(solid, deviation)``.
    """
    _check_spline(spline)
    tolerance = check_tolerance(tolerance)
    base = _check_base(spline, base)
    brep = _Brep()
    face, deviation, boundary, low = _build_bspline_face(spline, tolerance, brep)
    if base >= low:     # the B-spline may dip below S by up to `deviation`
        raise ValueError(f"`base` = {base!r} must lie below the surface minimum: below S, and below the "
                         f"lowest pole {low!r} of its B-spline approximation; choose a smaller base")
    shell = TopoDS_Shell()
    brep.b.MakeShell(shell)
    brep.b.Add(shell, face)
    return _close_with_walls(brep, shell, base, *boundary), deviation
