"""Helpers for the B-rep tests: the unique sub-shapes, faces, volumes and normals of an OCC shape."""

from __future__ import annotations

import numpy as np
from OCP.BRep import BRep_Tool
from OCP.BRepGProp import BRepGProp
from OCP.GeomLProp import GeomLProp_SLProps
from OCP.GProp import GProp_GProps
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_REVERSED
from OCP.TopExp import TopExp, TopExp_Explorer
from OCP.TopoDS import TopoDS
from OCP.TopTools import TopTools_IndexedDataMapOfShapeListOfShape, TopTools_IndexedMapOfShape


def unique(shape, kind) -> list:
    shapes = TopTools_IndexedMapOfShape()
    TopExp.MapShapes_s(shape, kind, shapes)
    return [shapes.FindKey(i) for i in range(1, shapes.Extent() + 1)]


def faces_of(shape) -> list:
    out, exp = [], TopExp_Explorer(shape, TopAbs_FACE)
    while exp.More():
        out.append(TopoDS.Face_s(exp.Current()))
        exp.Next()
    return out


def edge_faces(shape) -> list:
    """``[(edge, [faces])]`` for every unique edge of ``shape``."""
    table = TopTools_IndexedDataMapOfShapeListOfShape()
    TopExp.MapShapesAndAncestors_s(shape, TopAbs_EDGE, TopAbs_FACE, table)
    return [
        (TopoDS.Edge_s(table.FindKey(i)), [TopoDS.Face_s(f) for f in table.FindFromIndex(i)])
        for i in range(1, table.Extent() + 1)
    ]


def volume(shape) -> float:
    props = GProp_GProps()
    BRepGProp.VolumeProperties_s(shape, props)
    return props.Mass()


def area(spline) -> float:
    x0, x1, y0, y1 = spline.bounds
    return (x1 - x0) * (y1 - y0)


def unit_normal(face, u: float, v: float) -> np.ndarray:
    props = GeomLProp_SLProps(BRep_Tool.Surface_s(face), u, v, 1, 1e-12)
    assert props.IsNormalDefined()
    d = props.Normal()
    nrm = np.array([d.X(), d.Y(), d.Z()])
    return -nrm if face.Orientation() == TopAbs_REVERSED else nrm


def curve_points(edge, ts) -> np.ndarray:
    curve = BRep_Tool.Curve_s(edge, 0.0, 0.0)  # OCP returns the curve only
    first, last = BRep_Tool.Range_s(edge)
    pts = [curve.Value(first + t * (last - first)) for t in ts]
    return np.array([[p.X(), p.Y(), p.Z()] for p in pts])


def scale(spline) -> float:
    return float(np.abs(spline.z).max()) + 1.0
