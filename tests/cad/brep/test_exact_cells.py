"""Exact faces one per cell (``faces='cell'``, brep/exact.py): the same surface with half the faces."""

from __future__ import annotations

import numpy as np
import pytest
from OCP.BRep import BRep_Tool
from OCP.BRepCheck import BRepCheck_Analyzer
from OCP.BRepGProp import BRepGProp
from OCP.Geom import Geom_BSplineSurface
from OCP.GProp import GProp_GProps
from OCP.ShapeAnalysis import ShapeAnalysis_FreeBounds
from OCP.TopAbs import TopAbs_EDGE, TopAbs_VERTEX
from trispline_cad.brep import choose_surface, make_brep, make_shell, make_solid
from trispline_cad.brep.exact import cell_control_points, exact_faces

from .conftest import area, edge_faces, faces_of, scale, unique, unit_normal

GRIDS = [(3, 4, 0), (5, 3, 1), (8, 8, 2)]


def _diamond(rng, count):
    """Random ``(s, t)`` inside the cell (the diamond |s| <= min(t, 2 − t)), with its ``(u, v)``."""
    t = rng.uniform(0, 2, count)
    s = rng.uniform(-1, 1, count) * np.minimum(t, 2 - t)
    return s, t, (s + t) / 2, (t - s) / 2


@pytest.mark.parametrize("m, n, seed", GRIDS)
def test_cell_faces_are_the_spline_with_shared_topology(make_spline, m, n, seed):
    s = make_spline(m, n, seed)
    shell = make_shell(s, faces="cell")
    assert BRepCheck_Analyzer(shell).IsValid()
    faces = faces_of(shell)
    assert len(faces) == m * n == exact_faces((m, n), "cell")
    assert len(unique(shell, TopAbs_EDGE)) == m * (n + 1) + (m + 1) * n  # no diagonals
    assert len(unique(shell, TopAbs_VERTEX)) == (m + 1) * (n + 1)
    counts = sorted(len(f) for _, f in edge_faces(shell))
    assert counts.count(1) == 2 * (m + n) and set(counts) == {1, 2}
    rng = np.random.default_rng(seed)
    worst = 0.0
    for face in faces:
        surface = BRep_Tool.Surface_s(face)
        assert isinstance(surface, Geom_BSplineSurface) and (surface.UDegree(), surface.VDegree()) == (3, 3)
        for a, b, _, _ in zip(*_diamond(rng, 12)):
            p = surface.Value(a, b)
            worst = max(worst, abs(p.Z() - float(s(p.X(), p.Y()))))
    assert worst < 1e-12 * scale(s)  # both triangles of every cell, on the spline to rounding


def test_cell_nets_split_at_the_diagonal_into_the_two_triangles(make_spline):
    """Poles at the Greville abscissae; the net's halves s < 0 / s > 0 are triangles I / II."""
    s = make_spline(4, 3, 3)
    nets = cell_control_points(s)
    assert nets.shape == (4, 3, 6, 4, 3)
    shell = make_shell(s, faces="cell")
    face = faces_of(shell)[0]  # cell (0, 0)
    surface = BRep_Tool.Surface_s(face)
    h, k = s.x[1] - s.x[0], s.y[1] - s.y[0]
    for a, b in ((-0.5, 0.9), (0.5, 0.9), (-0.2, 0.3), (0.3, 1.6)):
        p = surface.Value(a, b)
        u, v = (a + b) / 2, (b - a) / 2
        np.testing.assert_allclose([p.X(), p.Y()], [s.x[0] + h * u, s.y[0] + k * v], atol=1e-14 * scale(s))


@pytest.mark.parametrize("m, n, seed", GRIDS)
def test_cell_faces_normals_agree_along_interior_edges(make_spline, m, n, seed):
    s = make_spline(m, n, seed)
    worst, checked = 0.0, 0
    for edge, faces in edge_faces(make_shell(s, faces="cell")):
        if len(faces) != 2:
            continue
        for t in np.linspace(0, 1, 5):
            normals = []
            for face in faces:
                uv = BRep_Tool.CurveOnSurface_s(edge, face, 0.0, 0.0).Value(t)
                normals.append(unit_normal(face, uv.X(), uv.Y()))
            assert normals[0][2] > 0 and normals[1][2] > 0  # up
            worst = max(worst, float(np.linalg.norm(normals[0] - normals[1])))
            checked += 1
    assert checked == 5 * (m * (n - 1) + (m - 1) * n)
    assert worst < 1e-11


@pytest.mark.parametrize("m, n, seed", GRIDS)
def test_cell_solid_is_valid_closed_with_exact_volume(make_spline, m, n, seed):
    s = make_spline(m, n, seed)
    base = float(s.z.min()) - 0.7
    solid = make_solid(s, base, faces="cell")
    assert BRepCheck_Analyzer(solid).IsValid()
    assert len(faces_of(solid)) == m * n + 5
    free = ShapeAnalysis_FreeBounds(solid)
    assert len(unique(free.GetOpenWires(), TopAbs_EDGE)) == 0
    assert all(len(f) == 2 for _, f in edge_faces(solid))
    props = GProp_GProps()
    BRepGProp.VolumeProperties_s(solid, props, 1e-10)  # with a tolerance: exact (see make_solid)
    assert props.Mass() == pytest.approx(s.integral() - base * area(s), rel=1e-12)


def test_make_brep_and_auto_count_cell_faces(make_spline):
    s = make_spline(60, 50, 4)  # 6000 triangles > AUTO_EXACT_FACES = 5000 >= 3000 cells
    assert choose_surface(s, "auto")[0] == "bspline"
    surface, why = choose_surface(s, "auto", "cell")
    assert surface == "exact" and "3000 faces" in why
    shape = make_brep(make_spline(3, 4, 0), -10.0, "exact", faces="cell")
    assert len(faces_of(shape)) == 12 + 5
    with pytest.raises(ValueError, match="unknown `faces` 'cells'; choose one of 'triangle', 'cell'"):
        make_shell(s, faces="cells")


def test_cadquery_booleans_and_step_on_cell_faces(make_spline, tmp_path):
    import cadquery as cq

    s = make_spline(8, 8, 2)
    base = float(s.z.min()) - 0.5
    solid = cq.Workplane(obj=cq.Solid(make_solid(s, base, faces="cell")))
    (x0, x1, y0, y1) = s.bounds
    cx, cy, r = (x0 + x1) / 2, (y0 + y1) / 2, 0.2 * (x1 - x0)
    drilled = solid.cut(cq.Workplane().center(cx, cy).circle(r).extrude(100, both=True))
    assert drilled.val().isValid()
    path = tmp_path / "cells.step"
    cq.exporters.export(drilled, str(path))
    back = cq.importers.importStep(str(path)).val()
    assert back.isValid()
    props = GProp_GProps()
    BRepGProp.VolumeProperties_s(back.wrapped, props, 1e-10)
    assert props.Mass() == pytest.approx(drilled.val().Volume(), rel=1e-6)
