"""Exact B-rep of surfaces through 3-D point grids: open patches, closed tubes, a closed torus."""

import numpy as np
import pytest
from OCP.BRep import BRep_Tool
from OCP.BRepAdaptor import BRepAdaptor_Curve2d, BRepAdaptor_Surface
from OCP.BRepCheck import BRepCheck_Analyzer
from OCP.BRepGProp import BRepGProp
from OCP.BRepLProp import BRepLProp_SLProps
from OCP.GProp import GProp_GProps
from OCP.ShapeAnalysis import ShapeAnalysis_FreeBounds
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_FORWARD, TopAbs_VERTEX
from OCP.TopExp import TopExp, TopExp_Explorer
from OCP.TopoDS import TopoDS
from OCP.TopTools import TopTools_IndexedDataMapOfShapeListOfShape
from trispline_cad.brep import make_brep
from trispline_cad.brep.points import make_point_shell, make_point_solid

from trispline_core import fit, grid_parameters, interpolate

R, r = 3.0, 1.0


def torus_points(m, n, du, dv, jitter=0.3, seed=0):
    rng = np.random.default_rng(seed)
    a, c = np.linspace(0, du, m + 1), np.linspace(0, dv, n + 1)
    a[1:-1] += jitter * rng.uniform(-1, 1, m - 1) * (a[1] - a[0])
    c[1:-1] += jitter * rng.uniform(-1, 1, n - 1) * (c[1] - c[0])
    A, C = np.meshgrid(a, c, indexing="ij")
    return np.stack([(R + r * np.cos(C)) * np.cos(A), (R + r * np.cos(C)) * np.sin(A), r * np.sin(C)], -1)


def _count(shape, kind) -> int:
    e, k = TopExp_Explorer(shape, kind), 0
    while e.More():
        k += 1
        e.Next()
    return k


def _free_edges(shape) -> int:
    fb = ShapeAnalysis_FreeBounds(shape)
    return _count(fb.GetClosedWires(), TopAbs_EDGE) + _count(fb.GetOpenWires(), TopAbs_EDGE)


def _worst_normal_angle(shape) -> tuple[float, int]:
    """Largest angle between the normals of the two faces at 5 points of every shared edge."""
    emap = TopTools_IndexedDataMapOfShapeListOfShape()
    TopExp.MapShapesAndAncestors_s(shape, TopAbs_EDGE, TopAbs_FACE, emap)
    worst, shared = 0.0, 0
    for k in range(1, emap.Extent() + 1):
        faces = list(emap.FindFromIndex(k))
        if len(faces) != 2:
            continue
        shared += 1
        edge = TopoDS.Edge_s(emap.FindKey(k))
        normals = []
        for f in faces:
            face = TopoDS.Face_s(f)
            pc = BRepAdaptor_Curve2d(edge, face)
            ad = BRepAdaptor_Surface(face)
            ns = []
            for t in np.linspace(pc.FirstParameter(), pc.LastParameter(), 5):
                p = pc.Value(float(t))
                props = BRepLProp_SLProps(ad, p.X(), p.Y(), 1, 1e-9)
                nv = props.Normal()
                sign = 1.0 if face.Orientation() == TopAbs_FORWARD else -1.0
                ns.append(sign * np.array([nv.X(), nv.Y(), nv.Z()]))
            normals.append(np.array(ns))
        cos = np.clip(np.sum(normals[0] * normals[1], axis=1), -1, 1)
        worst = max(worst, float(np.arccos(cos).max()))
    return worst, shared


def test_torus_patch_from_a_nonuniform_grid():
    """The issue's check: 24×18 nonuniform points, 2mn faces, through every point, G1 everywhere."""
    P = torus_points(24, 18, np.pi, np.pi)
    u, v = grid_parameters(P)
    s = interpolate(u, v, P, method="global")[0]
    shell = make_point_shell(s)
    assert BRepCheck_Analyzer(shell).IsValid()
    assert _count(shell, TopAbs_FACE) == 2 * 24 * 18
    vertices = []
    e = TopExp_Explorer(shell, TopAbs_VERTEX)
    while e.More():
        p = BRep_Tool.Pnt_s(TopoDS.Vertex_s(e.Current()))
        vertices.append((p.X(), p.Y(), p.Z()))
        e.Next()
    vertices = np.unique(np.round(np.array(vertices), 12), axis=0)
    assert len(vertices) == 25 * 19
    # every point is a vertex of the shell (to 1e-9)
    d = np.linalg.norm(P.reshape(-1, 1, 3) - vertices[None], axis=-1).min(axis=1)
    assert d.max() < 1e-9
    angle, shared = _worst_normal_angle(shell)
    assert shared == 24 * 19 + 25 * 18 + 24 * 18 - 2 * (24 + 18)  # interior edges only
    assert angle < 1e-6
    # small deviation from the torus (measured ~1e-3 of r; the benchmark prints it)
    uq, vq = np.meshgrid(np.linspace(0, 1, 61), np.linspace(0, 1, 47), indexing="ij")
    Q = s(uq, vq)
    rho = np.hypot(np.hypot(Q[..., 0], Q[..., 1]) - R, Q[..., 2])
    assert np.abs(rho - r).max() < 5e-3 * r


def test_closed_tube_shares_its_seam_and_has_free_edges_only_at_its_ends():
    m, n = 8, 16
    a, b = np.meshgrid(np.linspace(0, 1, m + 1), np.linspace(0, 2 * np.pi, n + 1), indexing="ij")
    P = np.stack([np.cos(b) * (1 + 0.3 * a), np.sin(b) * (1 + 0.3 * a), 4 * a], axis=-1)
    P[:, -1] = P[:, 0]
    u, v = grid_parameters(P)
    closed = make_point_shell(interpolate(u, v, P, method="global", periodic=(False, True))[0])
    opened = make_point_shell(interpolate(u, v, P, method="global")[0])
    assert BRepCheck_Analyzer(closed).IsValid()
    assert _free_edges(closed) == 2 * n  # the two end circles
    assert _free_edges(opened) == 2 * n + 2 * m  # plus both sides of the seam
    angle, _ = _worst_normal_angle(closed)
    assert angle < 1e-6  # the seam included


@pytest.mark.parametrize(
    "jitter, options", [(0.0, {}), (0.3, dict(smoothing=1e-6))], ids=["even-interpolating", "uneven-smoothing"]
)
def test_closed_torus_is_a_valid_solid_with_its_exact_volume(jitter, options):
    P = torus_points(24, 18, 2 * np.pi, 2 * np.pi, jitter=jitter)
    P[-1] = P[0]
    P[:, -1] = P[:, 0]
    u, v = grid_parameters(P, "uniform" if not options else "chord")
    s = fit(u, v, P, method="global", periodic=(True, True), **options)[0]
    if not options:
        assert np.abs(s(u[:, None], v[None, :]) - P).max() < 1e-12
    solid = make_point_solid(s)
    assert BRepCheck_Analyzer(solid).IsValid()
    assert _free_edges(solid) == 0
    props = GProp_GProps()
    BRepGProp.VolumeProperties_s(solid, props)  # OCC's defaults
    from trispline_core.evaluator.geometry import enclosed_volume

    exact = enclosed_volume(s)
    assert abs(props.Mass() - abs(exact)) <= 1e-9 * abs(exact)
    assert abs(props.Mass() - 2 * np.pi**2 * R * r**2) <= 2e-3 * props.Mass()
    assert _worst_normal_angle(solid)[0] < 1e-6


def _g1_marked(shape) -> tuple[int, int]:
    """``(edges between two faces, those marked G1 between them)`` (``BRep_Builder.Continuity``)."""
    from OCP.GeomAbs import GeomAbs_G1

    emap = TopTools_IndexedDataMapOfShapeListOfShape()
    TopExp.MapShapesAndAncestors_s(shape, TopAbs_EDGE, TopAbs_FACE, emap)
    shared = marked = 0
    for k in range(1, emap.Extent() + 1):
        faces = [TopoDS.Face_s(f) for f in emap.FindFromIndex(k)]
        if len(faces) != 2:
            continue
        shared += 1
        marked += BRep_Tool.Continuity_s(TopoDS.Edge_s(emap.FindKey(k)), faces[0], faces[1]) == GeomAbs_G1
    return shared, marked


def test_point_surfaces_with_one_face_per_cell_are_the_same_surface_with_half_the_faces(tmp_path):
    """faces='cell' on 3-D points: the torus solid closed both ways and the tube closed around, each
    cell one trimmed B-spline face (all three coordinates cubic); valid, seams shared (no free edges on
    the torus), G1 across every edge and seam, the surface the spline's at random points of both halves
    of the cells, the torus's exact volume, and a STEP file that re-reads valid."""
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeVertex
    from OCP.BRepExtrema import BRepExtrema_DistShapeShape
    from OCP.gp import gp_Pnt
    from trispline_cad.files import export, read_step

    from trispline_core.evaluator.geometry import enclosed_volume

    P = torus_points(12, 9, 2 * np.pi, 2 * np.pi, jitter=0.0)
    P[-1], P[:, -1] = P[0], P[:, 0]
    u, v = grid_parameters(P, "uniform")
    s = interpolate(u, v, P, method="global", periodic=(True, True))[0]
    solid = make_point_solid(s, faces="cell")
    assert BRepCheck_Analyzer(solid).IsValid()
    assert _count(solid, TopAbs_FACE) == 12 * 9 and _free_edges(solid) == 0
    angle, shared = _worst_normal_angle(solid)
    assert shared == 2 * 12 * 9 and angle < 1e-6  # every edge, seams included, between two faces
    assert _g1_marked(solid) == (shared, shared)  # and marked G1, the seams' edges too
    props = GProp_GProps()
    BRepGProp.VolumeProperties_s(solid, props, 1e-9)
    assert props.Mass() == pytest.approx(abs(enclosed_volume(s)), rel=1e-9)
    triangles = make_point_solid(s)
    rng = np.random.default_rng(3)
    for uq, vq in rng.uniform(0, 1, (12, 2)):
        q = s(uq, vq)
        dist = BRepExtrema_DistShapeShape(solid, BRepBuilderAPI_MakeVertex(gp_Pnt(*map(float, q))).Vertex())
        assert dist.Value() < 1e-9 * R
    export(solid, tmp_path / "torus.step")
    assert BRepCheck_Analyzer(read_step(tmp_path / "torus.step")).IsValid()
    assert _count(triangles, TopAbs_FACE) == 2 * _count(solid, TopAbs_FACE)
    m, n = 8, 16
    a, b = np.meshgrid(np.linspace(0, 1, m + 1), np.linspace(0, 2 * np.pi, n + 1), indexing="ij")
    T = np.stack([np.cos(b) * (1 + 0.3 * a), np.sin(b) * (1 + 0.3 * a), 4 * a], axis=-1)
    T[:, -1] = T[:, 0]
    tube = make_point_shell(
        interpolate(*grid_parameters(T), T, method="global", periodic=(False, True))[0], faces="cell"
    )
    assert BRepCheck_Analyzer(tube).IsValid()
    assert _free_edges(tube) == 2 * n and _worst_normal_angle(tube)[0] < 1e-6
    with pytest.raises(ValueError, match="unknown `faces` 'cells'"):
        make_point_shell(s, faces="cells")


def test_every_height_field_builder_refuses_point_splines_and_names_the_point_builders():
    """One rule: a vector spline is never handed over silently, whichever builder gets it."""
    import trispline_cad
    from trispline_cad.brep import make_bspline_face, make_bspline_shell, make_bspline_solid, make_shell, make_solid
    from trispline_cad.mesh import to_mesh

    P = torus_points(6, 4, np.pi, np.pi)
    u, v = grid_parameters(P)
    s = interpolate(u, v, P, method="global")[0]
    assert _count(make_point_shell(s), TopAbs_FACE) == 2 * 6 * 4
    builders = {
        "make_shell": lambda: make_shell(s),
        "make_solid": lambda: make_solid(s, 0.0),
        "make_brep": lambda: make_brep(s),
        "make_bspline_face": lambda: make_bspline_face(s),
        "make_bspline_shell": lambda: make_bspline_shell(s),
        "make_bspline_solid": lambda: make_bspline_solid(s, 0.0),
        "cut_solid": lambda: trispline_cad.cut_solid(s, 0.0, make_point_shell(s)),
        "thicken": lambda: trispline_cad.thicken(s, 0.1),
        "make_offset_solid": lambda: trispline_cad.make_offset_solid(s, 0.1, -1.0),
        "to_mesh": lambda: to_mesh(s),
    }
    for name, build in builders.items():
        with pytest.raises(
            ValueError,
            match=rf"vector values .* which make_point_shell \(make_point_solid when "
            rf"it is closed in both directions.*; {name} takes a height field",
        ):
            build()
    with pytest.raises(ValueError, match=r"vector values .* render\(make_point_shell\(spline\)\)"):
        trispline_cad.render(s)


def test_errors_name_the_fix():
    P = torus_points(6, 4, np.pi, np.pi)
    u, v = grid_parameters(P)
    s = interpolate(u, v, P, method="global")[0]
    with pytest.raises(ValueError, match="closed in both directions"):
        make_point_solid(s)
    with pytest.raises(ValueError, match="3 components.*make_point_shell takes surfaces through points"):
        make_point_shell(interpolate(u, v, P[..., :2], method="global")[0])
    cone = P.copy()
    cone[:, 0] = 0.0  # a pole: the first column collapses
    uc, vc = grid_parameters(cone)
    with pytest.raises(ValueError, match=r"points\[:, 0\] are all one point \(a pole"):
        make_point_shell(interpolate(uc, vc, cone, method="global")[0])


@pytest.mark.parametrize("faces", ["triangle", "cell"])
def test_the_torus_solid_faces_outwards_whichever_way_its_points_run(faces):
    """The shell is turned round from the sign of the exact enclosed volume (no OCC quadrature)."""
    P = torus_points(12, 9, 2 * np.pi, 2 * np.pi, jitter=0.0)
    P[-1], P[:, -1] = P[0], P[:, 0]
    volumes = []
    for points in (P, P[::-1].copy(), P[:, ::-1].copy()):
        s = interpolate(*grid_parameters(points, "uniform"), points, method="global", periodic=(True, True))[0]
        props = GProp_GProps()
        BRepGProp.VolumeProperties_s(make_point_solid(s, faces=faces), props)
        volumes.append(props.Mass())
    assert min(volumes) > 0 and np.ptp(volumes) < 1e-9 * volumes[0]
