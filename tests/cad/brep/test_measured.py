"""The one return convention: every builder returns one OCC shape of the requested type, carrying ``deviation``."""

from __future__ import annotations

import numpy as np
import pytest
import trispline_cad
from OCP.TopAbs import TopAbs_FACE, TopAbs_SHELL, TopAbs_SOLID
from OCP.TopoDS import TopoDS_Face, TopoDS_Shell, TopoDS_Solid
from trispline_cad import brep
from trispline_cad.brep.measured import Measured, measured

from trispline_core import TriSpline, fit, grid_parameters, interpolate


def _dome(cells: int = 4) -> TriSpline:
    x = np.linspace(-10, 10, cells + 1)
    y = np.linspace(-8, 8, cells + 1)
    return interpolate(x, y, 5 + 3 * np.exp(-(x[:, None] ** 2 + y[None, :] ** 2) / 80), method="global")[0]


def _torus() -> TriSpline:
    a, b = np.meshgrid(np.linspace(0, 2 * np.pi, 9), np.linspace(0, 2 * np.pi, 7), indexing="ij")
    P = np.stack([(3 + np.cos(b)) * np.cos(a), (3 + np.cos(b)) * np.sin(a), np.sin(b)], axis=-1)
    u, v = grid_parameters(P, "uniform")
    return fit(u, v, P, method="global", periodic=(True, True))[0]


#: builder, its call, the OCC type it returns, whether its faces approximate (a float deviation)
BUILDERS = {
    "make_shell": (lambda s: brep.make_shell(s), TopoDS_Shell, False),
    "make_solid": (lambda s: brep.make_solid(s, 0.0), TopoDS_Solid, False),
    "make_bspline_face": (lambda s: brep.make_bspline_face(s, 1e-3), TopoDS_Face, True),
    "make_bspline_shell": (lambda s: brep.make_bspline_shell(s, 1e-3), TopoDS_Shell, True),
    "make_bspline_solid": (lambda s: brep.make_bspline_solid(s, 0.0, 1e-3), TopoDS_Solid, True),
    "make_brep exact surface": (lambda s: brep.make_brep(s, surface="exact"), TopoDS_Shell, False),
    "make_brep exact solid": (lambda s: brep.make_brep(s, 0.0, surface="exact"), TopoDS_Solid, False),
    "make_brep bspline surface": (lambda s: brep.make_brep(s, surface="bspline"), TopoDS_Shell, True),
    "make_brep bspline solid": (lambda s: brep.make_brep(s, 0.0, surface="bspline"), TopoDS_Solid, True),
    "cut_solid": (lambda s: trispline_cad.cut_solid(s, 0.0, brep.make_solid(_small(), -1.0)), TopoDS_Solid, False),
    "thicken": (lambda s: trispline_cad.thicken(s, 0.5), TopoDS_Solid, True),
    "make_offset_solid": (lambda s: trispline_cad.make_offset_solid(s, 0.5, -1.0), TopoDS_Solid, True),
    "make_point_shell": (lambda s: brep.make_point_shell(_torus()), TopoDS_Shell, False),
    "make_point_solid": (lambda s: brep.make_point_solid(_torus()), TopoDS_Solid, False),
}


def _small() -> TriSpline:
    x = y = np.linspace(-2, 2, 3)
    return TriSpline(x, y, 9 + 0.1 * np.add.outer(x, y))


@pytest.mark.parametrize("name", list(BUILDERS))
def test_every_builder_returns_one_shape_of_its_type_with_its_deviation(name):
    build, kind, approximates = BUILDERS[name]
    shape = build(_dome())
    assert isinstance(shape, kind) and isinstance(shape, Measured)
    if approximates:
        assert isinstance(shape.deviation, float) and 0 <= shape.deviation <= 1e-3
    else:
        assert shape.deviation is None


def test_make_brep_gives_the_same_kind_whatever_the_data():
    """A B-spline of few knot spans is a shell of one face, not a face (it was a face before)."""
    few, many = _dome(2), _dome(40)
    for spline in (few, many):
        assert brep.make_brep(spline, surface="bspline", tolerance=1e-2).ShapeType() == TopAbs_SHELL
        assert brep.make_brep(spline, 0.0, surface="bspline", tolerance=1e-2).ShapeType() == TopAbs_SOLID
    assert brep.make_bspline_face(few, 1e-2).ShapeType() == TopAbs_FACE


def test_the_deviation_is_what_the_builder_measured():
    """The face's deviation is the one the shell and the solid of the same B-spline carry (same lattice)."""
    s = _dome(6)
    face = brep.make_bspline_face(s, 1e-4)
    solid = brep.make_bspline_solid(s, 0.0, 1e-4)
    assert 0 < face.deviation <= 1e-4
    assert solid.deviation == pytest.approx(face.deviation, rel=0.05)


def test_a_measured_shape_is_the_same_shape_and_its_deviation_stays_in_the_frameworks():
    cq = pytest.importorskip("cadquery")
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox

    box = BRepPrimAPI_MakeBox(1.0, 2.0, 3.0).Solid()
    out = measured(box, 0.25)
    assert out.IsSame(box) and out.IsEqual(box) and out.deviation == 0.25
    assert cq.Solid(out).Volume() == pytest.approx(6.0)
    assert cq.Solid(out).wrapped.deviation == 0.25
    assert "deviation=0.25" in repr(out)
