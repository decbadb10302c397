"""Tests of trispline_cad.brep.exact: exact trimmed-Bézier B-reps (and the checks both modes share)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from OCP.BRep import BRep_Tool
from OCP.BRepCheck import BRepCheck_Analyzer
from OCP.Geom import Geom_BezierCurve, Geom_BezierSurface
from OCP.Geom2d import Geom2d_BezierCurve
from OCP.ShapeAnalysis import ShapeAnalysis_FreeBounds
from OCP.TopAbs import TopAbs_EDGE, TopAbs_VERTEX, TopAbs_WIRE
from trispline_cad.brep import MAX_EXACT_FACES, exact, make_bspline_face, make_bspline_solid, make_shell, make_solid

from .conftest import area, curve_points, edge_faces, faces_of, scale, unique, unit_normal, volume

GRIDS = [(3, 4, 0), (5, 3, 1), (8, 8, 2)]


# ---------------------------------------------------------------------------- exact shell
@pytest.mark.parametrize("m, n, seed", GRIDS)
def test_shell_is_valid_with_shared_topology(make_spline, m, n, seed):
    s = make_spline(m, n, seed)
    shell = make_shell(s)
    assert BRepCheck_Analyzer(shell).IsValid()
    assert len(faces_of(shell)) == 2 * m * n
    assert len(unique(shell, TopAbs_EDGE)) == m * (n + 1) + (m + 1) * n + m * n
    assert len(unique(shell, TopAbs_VERTEX)) == (m + 1) * (n + 1)
    # every interior edge has exactly two faces, boundary edges one
    counts = sorted(len(f) for _, f in edge_faces(shell))
    assert counts.count(1) == 2 * (m + n) and set(counts) == {1, 2}


def test_faces_are_trimmed_bicubic_bezier_patches(small_spline):
    shell = make_shell(small_spline)
    for face in faces_of(shell):
        surface = BRep_Tool.Surface_s(face)
        assert isinstance(surface, Geom_BezierSurface)
        assert (surface.UDegree(), surface.VDegree()) == (3, 3)
        assert len(unique(face, TopAbs_WIRE)) == 1 and len(unique(face, TopAbs_EDGE)) == 3
        # not a planar facet: the control net is not flat
        z = np.array([[surface.Pole(p, q).Z() for q in range(1, 5)] for p in range(1, 5)])
        assert np.ptp(z) > 0


@pytest.mark.parametrize("m, n, seed", GRIDS[:2])
def test_edge_curves_are_the_spline_and_pcurves_share_the_parameter(make_spline, m, n, seed):
    s = make_spline(m, n, seed)
    ts = np.linspace(0, 1, 7)
    for edge, faces in edge_faces(make_shell(s)):
        assert not BRep_Tool.Degenerated_s(edge)
        curve = BRep_Tool.Curve_s(edge, 0.0, 0.0)
        assert isinstance(curve, Geom_BezierCurve) and curve.Degree() == 3
        assert BRep_Tool.Range_s(edge) == (0.0, 1.0)
        pts = curve_points(edge, ts)
        assert np.linalg.norm(pts[-1] - pts[0]) > 1e-3  # not collapsed
        np.testing.assert_allclose(pts[:, 2], s(pts[:, 0], pts[:, 1]), atol=1e-12 * scale(s))
        for face in faces:
            pcurve = BRep_Tool.CurveOnSurface_s(edge, face, 0.0, 0.0)
            assert isinstance(pcurve, Geom2d_BezierCurve) and pcurve.Degree() == 1
            assert BRep_Tool.Range_s(edge, face) == (0.0, 1.0)
            surface = BRep_Tool.Surface_s(face)
            for t, p in zip(ts, pts):
                uv = pcurve.Value(t)
                assert 0 <= uv.X() <= 1 and 0 <= uv.Y() <= 1
                q = surface.Value(uv.X(), uv.Y())
                assert np.linalg.norm([q.X() - p[0], q.Y() - p[1], q.Z() - p[2]]) < 1e-12 * scale(s)


@pytest.mark.parametrize("m, n, seed", GRIDS)
def test_normals_agree_along_interior_edges(make_spline, m, n, seed):
    s = make_spline(m, n, seed)
    worst, checked = 0.0, 0
    for edge, faces in edge_faces(make_shell(s)):
        if len(faces) != 2:
            continue
        for t in np.linspace(0, 1, 5):
            normals = []
            for face in faces:
                pcurve = BRep_Tool.CurveOnSurface_s(edge, face, 0.0, 0.0)
                uv = pcurve.Value(t)
                normals.append(unit_normal(face, uv.X(), uv.Y()))
            assert normals[0][2] > 0 and normals[1][2] > 0  # consistent orientation: up
            worst = max(worst, float(np.linalg.norm(normals[0] - normals[1])))
            checked += 1
    assert checked == 5 * (m * (n - 1) + (m - 1) * n + m * n)
    assert worst < 1e-11  # measured about 1e-13: the faces share exact edge curves


def test_shell_is_invariant_under_shifting_the_grid(make_spline):
    s = make_spline(3, 4, 5)
    shifted = type(s)(s.x + 10.0, s.y - 3.0, s.z + 2.0, s.sx, s.sy, s.sxy)  # the same parameters, moved
    a, b = make_shell(s), make_shell(shifted)
    fa, fb = faces_of(a), faces_of(b)
    for face_a, face_b in zip(fa, fb):
        pa, pb = BRep_Tool.Surface_s(face_a).Value(0.3, 0.6), BRep_Tool.Surface_s(face_b).Value(0.3, 0.6)
        np.testing.assert_allclose([pb.X() - pa.X(), pb.Y() - pa.Y(), pb.Z() - pa.Z()], [10, -3, 2], atol=1e-12)


# ---------------------------------------------------------------------------- exact solid
@pytest.mark.parametrize("m, n, seed", GRIDS)
def test_solid_is_valid_closed_with_exact_volume(make_spline, m, n, seed):
    s = make_spline(m, n, seed)
    base = float(s.z.min()) - 0.7
    solid = make_solid(s, base)
    assert BRepCheck_Analyzer(solid).IsValid()
    assert len(faces_of(solid)) == 2 * m * n + 5
    free = ShapeAnalysis_FreeBounds(solid)
    assert len(unique(free.GetOpenWires(), TopAbs_EDGE)) == 0
    assert len(unique(free.GetClosedWires(), TopAbs_EDGE)) == 0
    assert all(len(f) == 2 for _, f in edge_faces(solid))
    expected = s.integral() - base * area(s)
    assert volume(solid) == pytest.approx(expected, rel=1e-6)


def test_solid_walls_reuse_the_surface_boundary_edges(small_spline):
    m, n = small_spline.cells
    shell_edges = {e for e, f in edge_faces(make_solid(small_spline, 0.0)) if len(f) == 2}
    assert len(shell_edges) == len(unique(make_solid(small_spline, 0.0), TopAbs_EDGE))
    # edges of the solid: the grid's edges, 4 posts and 4 base lines
    solid = make_solid(small_spline, 0.0)
    assert len(unique(solid, TopAbs_EDGE)) == m * (n + 1) + (m + 1) * n + m * n + 8
    assert len(unique(solid, TopAbs_VERTEX)) == (m + 1) * (n + 1) + 4


def test_solid_volume_of_a_cubic_is_exact(make_spline):
    s = make_spline(4, 3, 7, kind="cubic")
    base = float(s.z.min()) - 5.0
    # the integral of the reproduced cubic over the rectangle by a tensor Gauss rule (exact for cubics)
    g, w = np.polynomial.legendre.leggauss(3)
    x0, x1, y0, y1 = s.bounds
    gx, gy = (x0 + x1) / 2 + (x1 - x0) / 2 * g, (y0 + y1) / 2 + (y1 - y0) / 2 * g
    exact = float(w @ s.reference(gx[:, None], gy[None, :]) @ w) * area(s) / 4
    assert volume(make_solid(s, base)) == pytest.approx(exact - base * area(s), rel=1e-9)


# ---------------------------------------------------------------------------- base checks
def test_base_must_lie_below_the_surface(make_spline):
    s = make_spline(4, 5, 3)
    with pytest.raises(ValueError, match=r"`base` = .* must lie below the surface minimum"):
        make_solid(s, float(s.z.max()))
    with pytest.raises(ValueError, match=r"`base` = .* must lie below the surface minimum"):
        make_solid(s, float(s.z.min()))  # touching at a node
    with pytest.raises(ValueError, match="`base` must be finite"):
        make_solid(s, math.nan)
    with pytest.raises(ValueError, match="`base` must be finite"):
        make_solid(s, -math.inf)
    with pytest.raises(TypeError, match="`base` must be a real number"):
        make_solid(s, "0")
    with pytest.raises(TypeError, match="`base` must be a real number"):
        make_bspline_solid(s, None)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_base_against_a_minimum_inside_a_cell(make_spline, seed):
    """The bowl's minimum 0 is inside a cell: node values and ordinates alone cannot decide."""
    s = make_spline(5, 6, seed, kind="bowl")
    node_min = float(s.z.min())
    assert node_min > 1e-4
    above = min(node_min / 2, 1e-5)  # above the true minimum, below every node
    with pytest.raises(ValueError, match="must lie below the surface minimum"):
        make_solid(s, above)
    with pytest.raises(ValueError, match="must lie below the surface minimum"):
        make_solid(s, 1e-12)  # subdivision must get this close
    below = -1e-9
    solid = make_solid(s, below)
    assert BRepCheck_Analyzer(solid).IsValid()
    assert volume(solid) == pytest.approx(s.integral() - below * area(s), rel=1e-6)


# ---------------------------------------------------------------------------- input validation
def test_spline_must_be_a_trispline(small_spline):
    for fn, args in ((make_shell, ()), (make_solid, (0.0,)), (make_bspline_face, ()), (make_bspline_solid, (0.0,))):
        with pytest.raises(TypeError, match="`spline` must be a trispline_core.TriSpline, got ndarray"):
            fn(np.zeros((3, 3)), *args)


def test_too_many_faces_are_refused_before_allocating(small_spline, monkeypatch):
    assert MAX_EXACT_FACES >= 100_000
    monkeypatch.setattr(exact, "MAX_EXACT_FACES", 2 * 4 * 5 - 1)

    def boom(*args, **kwargs):
        raise AssertionError("allocated before the size check")

    monkeypatch.setattr(exact, "build_exact", boom)
    monkeypatch.setattr(exact, "check_base", boom)
    with pytest.raises(ValueError, match=r"40 exact faces, more than MAX_EXACT_FACES = 39.*bspline"):
        make_shell(small_spline)
    with pytest.raises(ValueError, match="MAX_EXACT_FACES"):
        make_solid(small_spline, 0.0)


# ---------------------------------------------------------------------------- CadQuery
def test_cadquery_hole_and_box_intersection_are_valid(make_spline):
    cq = pytest.importorskip("cadquery")
    s = make_spline(5, 6, 10)
    base = float(s.z.min()) - 0.5
    solid = make_solid(s, base)
    work = cq.Workplane(obj=cq.Solid(solid))
    assert work.val().isValid()

    radius, cx, cy = 0.15, 0.45, 0.7
    drilled = work.cut(cq.Workplane("XY").workplane(offset=base - 1).center(cx, cy).circle(radius).extrude(10))
    assert drilled.val().isValid()
    # removed volume: ∫∫ over the disk of (S - base), by a polar midpoint rule
    r = (np.arange(200) + 0.5) / 200 * radius
    a = (np.arange(200) + 0.5) / 200 * 2 * np.pi
    rr, aa = np.meshgrid(r, a, indexing="ij")
    height = s(cx + rr * np.cos(aa), cy + rr * np.sin(aa)) - base
    plug = float(np.sum(height * rr)) * (radius / 200) * (2 * np.pi / 200)
    assert work.val().Volume() - drilled.val().Volume() == pytest.approx(plug, rel=1e-4)

    x0, y0, dx, dy = 0.2, 0.3, 0.5, 0.6
    box = cq.Workplane("XY").box(dx, dy, 50, centered=(False, False, True)).translate((x0, y0, 0))
    kept = work.intersect(box)
    assert kept.val().isValid()
    g, w = np.polynomial.legendre.leggauss(40)
    gx, gy = x0 + dx * (g + 1) / 2, y0 + dy * (g + 1) / 2
    inside = float(w @ (s.grid(gx, gy) - base) @ w) * dx * dy / 4
    assert kept.val().Volume() == pytest.approx(inside, rel=1e-4)


def test_cadquery_fillets(make_spline):
    """Fillets on base edges, on a chain of wall/top edges, and on a vertical wall edge.

    A vertical wall edge fillets only with a radius below the corner cell's size
    (0.1 fails on some corners: BRep_API "command not done"); see make_solid's Notes.
    """
    cq = pytest.importorskip("cadquery")
    s = make_spline(4, 4, 11)
    solid = cq.Solid(make_solid(s, float(s.z.min()) - 0.5))
    rounded = solid.fillet(0.05, cq.Workplane(obj=solid).faces("<Z").edges().vals())
    assert rounded.isValid() and rounded.Volume() < solid.Volume()
    post = cq.Workplane(obj=solid).edges("|Z").vals()[0]
    rounded = solid.fillet(0.02, [post])
    assert rounded.isValid() and rounded.Volume() < solid.Volume()
    chain = [
        e for e in solid.Edges() if e.geomType() == "BEZIER" and abs(e.Center().y - s.y[0]) < 1e-9
    ]  # wall/top edges at y0
    assert len(chain) == 4
    rounded = solid.fillet(0.05, chain)
    assert rounded.isValid() and rounded.Volume() < solid.Volume()


def test_garbage_collector_state_is_restored(small_spline):
    import gc

    assert gc.isenabled()
    make_shell(small_spline)
    assert gc.isenabled()
    gc.disable()
    try:
        make_solid(small_spline, 0.0)
        assert not gc.isenabled()
    finally:
        gc.enable()
