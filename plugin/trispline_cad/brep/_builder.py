"""Topology shared by both B-rep modes: a thin ``BRep_Builder`` wrapper, OCC arrays and curves, walls and base.

Everything here builds OCC objects from numbers; it knows nothing of the spline.
:mod:`.exact` and :mod:`.bspline` make the top surface with it, and
:func:`close_with_walls` closes either top into a solid: four planar side walls,
bounded above by the very edges of the surface boundary, and a flat base at
``z = base``.  Shapes are put together with ``BRep_Builder`` (no sewing, no
tolerance growth).
"""

from __future__ import annotations

import contextlib
import gc

import numpy as np
from OCP.BRep import BRep_Builder
from OCP.Geom import Geom_BezierCurve, Geom_BSplineCurve, Geom_Line, Geom_Plane
from OCP.Geom2d import Geom2d_BezierCurve, Geom2d_BSplineCurve, Geom2d_Line
from OCP.gp import gp_Ax3, gp_Dir, gp_Dir2d, gp_Pnt, gp_Pnt2d
from OCP.TColgp import TColgp_Array1OfPnt, TColgp_Array1OfPnt2d
from OCP.TColStd import TColStd_Array1OfInteger, TColStd_Array1OfReal
from OCP.TopAbs import TopAbs_FORWARD, TopAbs_REVERSED
from OCP.TopoDS import TopoDS_Edge, TopoDS_Face, TopoDS_Shell, TopoDS_Solid, TopoDS_Vertex, TopoDS_Wire

#: Tolerance given to every vertex, edge and face (OCC's ``Precision::Confusion``).
TOLERANCE = 1e-7

FW, RV = TopAbs_FORWARD, TopAbs_REVERSED


# ---------------------------------------------------------------------------- OCC geometry
@contextlib.contextmanager
def gc_paused():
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


def pnt(p) -> gp_Pnt:
    return gp_Pnt(p[0], p[1], p[2])


def bezier_curve(poles: list) -> Geom_BezierCurve:
    arr = TColgp_Array1OfPnt(1, len(poles))
    for r, p in enumerate(poles, 1):
        arr.SetValue(r, gp_Pnt(p[0], p[1], p[2]))
    return Geom_BezierCurve(arr)


def bezier_curve2d(poles: list) -> Geom2d_BezierCurve:
    arr = TColgp_Array1OfPnt2d(1, len(poles))
    for r, p in enumerate(poles, 1):
        arr.SetValue(r, gp_Pnt2d(p[0], p[1]))
    return Geom2d_BezierCurve(arr)


def real_array(values) -> TColStd_Array1OfReal:
    arr = TColStd_Array1OfReal(1, len(values))
    for r, v in enumerate(values, 1):
        arr.SetValue(r, float(v))
    return arr


def int_array(values) -> TColStd_Array1OfInteger:
    arr = TColStd_Array1OfInteger(1, len(values))
    for r, v in enumerate(values, 1):
        arr.SetValue(r, int(v))
    return arr


def knots_mults(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    knots, mults = np.unique(t, return_counts=True)
    return knots, mults


class Curve:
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
            return bezier_curve(self.poles.tolist())
        knots, mults = self.kind
        arr = TColgp_Array1OfPnt(1, len(self.poles))
        for r, p in enumerate(self.poles.tolist(), 1):
            arr.SetValue(r, gp_Pnt(*p))
        return Geom_BSplineCurve(arr, real_array(knots), int_array(mults), 3)

    def curve2d(self, poles2d: np.ndarray):
        if self.kind is None:
            return bezier_curve2d(poles2d.tolist())
        knots, mults = self.kind
        arr = TColgp_Array1OfPnt2d(1, len(poles2d))
        for r, p in enumerate(poles2d.tolist(), 1):
            arr.SetValue(r, gp_Pnt2d(*p))
        return Geom2d_BSplineCurve(arr, real_array(knots), int_array(mults), 3)


class Brep:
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
        b.Add(e, v0)  # vertices are FORWARD: the start
        b.Add(e, v1.Reversed())  # REVERSED: the end
        b.Range(e, first, last)
        b.SameParameter(e, True)
        b.SameRange(e, True)
        return e

    def face(self, surface, loop, holes=()) -> TopoDS_Face:
        """A face on ``surface`` bounded by ``loop`` of (edge, orientation, pcurve), minus ``holes`` (loops too)."""
        f = TopoDS_Face()
        b = self.b
        b.MakeFace(f, surface, TOLERANCE)
        for wire in (loop, *holes):
            w = TopoDS_Wire()
            b.MakeWire(w)
            for e, orient, pcurve in wire:
                b.UpdateEdge(e, pcurve, f, TOLERANCE)
                b.Add(w, e.Oriented(orient))
            w.Closed(True)
            b.Add(f, w)
        return f


# ---------------------------------------------------------------------------- walls and base
def line_edge(brep: Brep, p0: np.ndarray, p1: np.ndarray, v0, v1):
    """A straight edge ``p0 -> p1`` parametrised by arc length; returns (edge, length, unit direction)."""
    d = p1 - p0
    length = float(np.linalg.norm(d))
    d = d / length
    return brep.edge(Geom_Line(pnt(p0), gp_Dir(*d.tolist())), v0, v1, 0.0, length), length, d


def plane_coords(points: np.ndarray, origin: np.ndarray, xdir: np.ndarray, ydir: np.ndarray) -> np.ndarray:
    rel = points - origin
    return np.stack([rel @ xdir, rel @ ydir], axis=-1)


def close_with_walls(
    brep: Brep, shell: TopoDS_Shell, base: float, corners_v, corners_p, sides, *, holes=(), parts: dict | None = None
) -> TopoDS_Solid:
    """Add four planar walls and the base face to ``shell`` and make the solid.

    ``holes``: rims (``parts["rims"]`` of an earlier call: four base edges
    counter-clockwise) of rectangles inside the base to leave open.  ``parts``,
    if given, receives ``"rims"``, ``"walls"`` and ``"base"``.
    """
    b = brep.b
    zdir = np.array([0.0, 0.0, 1.0])
    low = corners_p.copy()
    low[:, 2] = base
    low_v = [brep.vertex(p) for p in low]
    # vertical corner edges, upwards from the base
    posts = [line_edge(brep, low[k], corners_p[k], low_v[k], corners_v[k]) for k in range(4)]
    # base edges, corner k -> corner k+1
    rims = [line_edge(brep, low[k], low[(k + 1) % 4], low_v[k], low_v[(k + 1) % 4]) for k in range(4)]
    walls = []
    for k in range(4):
        k1 = (k + 1) % 4
        origin = low[k]
        xdir = rims[k][2]
        normal = np.cross(xdir, zdir)  # outward
        plane = Geom_Plane(gp_Ax3(pnt(origin), gp_Dir(*normal.tolist()), gp_Dir(*xdir.tolist())))
        width = rims[k][1]
        loop = [
            (rims[k][0], FW, Geom2d_Line(gp_Pnt2d(0.0, 0.0), gp_Dir2d(1.0, 0.0))),
            (posts[k1][0], FW, Geom2d_Line(gp_Pnt2d(width, 0.0), gp_Dir2d(0.0, 1.0))),
        ]
        for edge, along, curve in reversed(sides[k]):
            uv = plane_coords(curve.poles, origin, xdir, zdir)
            loop.append((edge, RV if along else FW, curve.curve2d(uv)))
        loop.append((posts[k][0], RV, Geom2d_Line(gp_Pnt2d(0.0, 0.0), gp_Dir2d(0.0, 1.0))))
        walls.append(brep.face(plane, loop))
        b.Add(shell, walls[-1])
    # the base: normal -z, x axis +x, so plane y axis is -y
    origin, xdir, ydir = low[0], np.array([1.0, 0.0, 0.0]), np.array([0.0, -1.0, 0.0])
    plane = Geom_Plane(gp_Ax3(pnt(origin), gp_Dir(0.0, 0.0, -1.0), gp_Dir(1.0, 0.0, 0.0)))

    def rim_loop(rims, order, orient):
        return [
            (
                rims[k][0],
                orient,
                Geom2d_Line(
                    gp_Pnt2d(*plane_coords(rims[k][3], origin, xdir, ydir).tolist()),
                    gp_Dir2d(*plane_coords(rims[k][2], np.zeros(3), xdir, ydir).tolist()),
                ),
            )
            for k in order
        ]

    rims = [r + (low[k],) for k, r in enumerate(rims)]
    base_face = brep.face(plane, rim_loop(rims, (3, 2, 1, 0), RV), [rim_loop(h, (0, 1, 2, 3), FW) for h in holes])
    b.Add(shell, base_face)
    if parts is not None:
        parts.update(rims=rims, walls=walls, base=base_face)
    shell.Closed(True)
    solid = TopoDS_Solid()
    b.MakeSolid(solid)
    b.Add(solid, shell)
    return solid
