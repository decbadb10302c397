"""B-spline mode solids as CAD users and downstream tools see them, with OCC's *default* precision.

A rough terrain (matplotlib's ``jacksboro_fault_dem``, every 8th node, fitted with
``smooth(x, y, z)``, λ by GCV) in B-spline mode at a tolerance of 1 m: the
single B-spline face of the old B-spline mode had about 250 × 300 knot spans,
and OCC's default Gauss rule (61 points per direction per face, what CadQuery's
``Volume()``, ``Center()`` and ``faces("<Z")`` use) put its volume 0.65 % off.
Checked here: the volume and centre against the spline's own integrals, the
selectors, the topology (shared edges, no free edges), the STEP
round trip through OCC's reader, and gmsh importing and measuring it; a smaller
plaque (17 faces) is drilled with CadQuery and meshed by gmsh.
"""

from __future__ import annotations

import numpy as np
import pytest
from OCP.BRep import BRep_Tool
from OCP.BRepCheck import BRepCheck_Analyzer
from OCP.BRepGProp import BRepGProp
from OCP.Geom import Geom_BSplineSurface
from OCP.GeomAbs import GeomAbs_C2
from OCP.GProp import GProp_GProps
from OCP.IFSelect import IFSelect_RetDone
from OCP.STEPControl import STEPControl_Reader
from OCP.TopAbs import TopAbs_SHELL, TopAbs_SOLID
from trispline_cad.brep import make_bspline_solid
from trispline_cad.brep._bspline_patches import split_axis
from trispline_cad.brep.bspline import SPANS_PER_FACE

from trispline_core import TriSpline, interpolate, smooth

from .conftest import edge_faces, faces_of, unique

cq = pytest.importorskip("cadquery")

TOLERANCE = 1.0  # metres: the terrain's B-spline has about 250 × 300 knot spans


# ---------------------------------------------------------------------------- data and references
@pytest.fixture(scope="module")
def terrain():
    """(spline, base, solid, deviation) for the DEM's every 8th node (43 × 51 nodes, 3 km × 3 km cells)."""
    cbook = pytest.importorskip("matplotlib.cbook")
    d = cbook.get_sample_data("jacksboro_fault_dem.npz")
    z = d["elevation"].astype(float)[::8, ::8]
    lat = np.radians(0.5 * (float(d["ymin"]) + float(d["ymax"])))
    x = np.arange(z.shape[0]) * float(d["dy"]) * 111_320.0 * 8  # metres, rows along latitude
    y = np.arange(z.shape[1]) * float(d["dx"]) * 111_320.0 * np.cos(lat) * 8
    spline, _ = smooth(x, y, z)
    base = float(z.min()) - 50.0
    solid = make_bspline_solid(spline, base, TOLERANCE)
    deviation = solid.deviation
    return spline, base, solid, deviation


def moments(spline: TriSpline, base: float, per_cell: int = 16):
    """Volume and centroid of the solid under S down to ``base``, by the trapezoid rule on a fine lattice."""
    t = np.linspace(0.0, 1.0, per_cell + 1)
    xs = np.unique((spline.x[:-1, None] + np.diff(spline.x)[:, None] * t).ravel())
    ys = np.unique((spline.y[:-1, None] + np.diff(spline.y)[:, None] * t).ravel())
    h = spline.grid(xs, ys) - base
    wx = np.concatenate([[0], np.diff(xs)]) / 2 + np.concatenate([np.diff(xs), [0]]) / 2
    wy = np.concatenate([[0], np.diff(ys)]) / 2 + np.concatenate([np.diff(ys), [0]]) / 2
    w = wx[:, None] * wy[None, :]
    volume = float((w * h).sum())
    centre = (
        np.array([(w * h * xs[:, None]).sum(), (w * h * ys[None, :]).sum(), (w * h * (h / 2 + base)).sum()]) / volume
    )
    return volume, centre


def exact_volume(spline: TriSpline, base: float) -> float:
    x0, x1, y0, y1 = spline.bounds
    return spline.integral() - base * (x1 - x0) * (y1 - y0)


def default_volume(shape) -> float:
    """Volume by ``BRepGProp.VolumeProperties_s`` with OCC's default precision (no tolerance given)."""
    props = GProp_GProps()
    BRepGProp.VolumeProperties_s(shape, props)
    return props.Mass()


# ---------------------------------------------------------------------------- mass properties, selectors
def test_rough_terrain_volume_and_centre_with_occ_defaults(terrain):
    spline, base, solid, deviation = terrain
    exact = exact_volume(spline, base)
    part = cq.Solid(solid)
    assert abs(part.Volume() / exact - 1) < 1e-4  # the old single face: 6.5e-3
    reference_volume, reference_centre = moments(spline, base)
    assert reference_volume == pytest.approx(exact, rel=1e-5)  # the reference itself is sound
    c = part.Center()  # the old single face: off by (35, -51, -1.7) m
    np.testing.assert_allclose([c.x, c.y], reference_centre[:2], atol=1.0)
    assert c.z == pytest.approx(reference_centre[2], abs=0.05)


def wall_centre(spline: TriSpline, base: float, side: str, samples: int = 20001) -> np.ndarray:
    """Centroid of the wall under S on ``side`` ('<X', '>X', '<Y', '>Y'), by the trapezoid rule."""
    x0, x1, y0, y1 = spline.bounds
    along = np.linspace(y0, y1, samples) if "X" in side else np.linspace(x0, x1, samples)
    fixed = {"<X": x0, ">X": x1, "<Y": y0, ">Y": y1}[side]
    h = (spline(np.full_like(along, fixed), along) if "X" in side else spline(along, np.full_like(along, fixed))) - base
    area = np.trapezoid(h, along)
    a, zc = np.trapezoid(h * along, along) / area, base + np.trapezoid(h * h / 2, along) / area
    return np.array([fixed, a, zc]) if "X" in side else np.array([a, fixed, zc])


def test_rough_terrain_selectors_and_wall_centres(terrain):
    spline, base, solid, _ = terrain
    x0, x1, y0, y1 = spline.bounds
    part = cq.Workplane().add(cq.Solid(solid))
    lowest = part.faces("<Z")
    bottom = lowest.vals()
    assert len(bottom) == 1 and bottom[0].geomType() == "PLANE"
    c = bottom[0].Center()
    np.testing.assert_allclose([c.x, c.y, c.z], [(x0 + x1) / 2, (y0 + y1) / 2, base], rtol=1e-9)
    # every wall's centre where the wall's is (the old single face: 150-230 m along the wall, 13 m in z)
    walls = part.faces("#Z").vals()
    assert len(walls) == 4
    for wall in walls:
        n = wall.normalAt()
        side = ("<" if n.x + n.y < 0 else ">") + ("X" if abs(n.x) > 0.5 else "Y")
        wc = wall.Center()
        np.testing.assert_allclose([wc.x, wc.y, wc.z], wall_centre(spline, base, side), atol=0.5, err_msg=side)


# ---------------------------------------------------------------------------- topology
def test_rough_terrain_solid_is_one_closed_shell_of_shared_edges(terrain):
    spline, base, solid, deviation = terrain
    assert 0 < deviation <= TOLERANCE
    assert BRepCheck_Analyzer(solid).IsValid()
    assert len(unique(solid, TopAbs_SOLID)) == 1 and len(unique(solid, TopAbs_SHELL)) == 1
    faces = faces_of(solid)
    tops = [f for f in faces if isinstance(BRep_Tool.Surface_s(f), Geom_BSplineSurface)]
    assert len(tops) == len(faces) - 5 > 100
    for f in tops:
        surface = BRep_Tool.Surface_s(f)
        assert surface.NbUKnots() - 1 <= SPANS_PER_FACE and surface.NbVKnots() - 1 <= SPANS_PER_FACE
    assert all(len(fs) == 2 for _, fs in edge_faces(solid))  # no free edges


def test_patch_faces_share_their_edges_exactly(make_spline):
    """Every edge between two patches: one 3-D curve on both surfaces (to rounding), a pcurve on each, C²."""
    s = make_spline(5, 4, 21)
    solid = make_bspline_solid(s, float(s.z.min()) - 1.0, 1e-4, _spans_per_face=4)
    assert BRepCheck_Analyzer(solid).IsValid()
    tops = [f for f in faces_of(solid) if isinstance(BRep_Tool.Surface_s(f), Geom_BSplineSurface)]
    assert len(tops) > 4
    seams = 0
    for edge, fs in edge_faces(solid):
        curve = BRep_Tool.Curve_s(edge, 0.0, 0.0)
        first, last = BRep_Tool.Range_s(edge)
        ts = np.linspace(first, last, 17)
        p3 = np.array([[curve.Value(t).X(), curve.Value(t).Y(), curve.Value(t).Z()] for t in ts])
        for f in fs:
            pcurve = BRep_Tool.CurveOnSurface_s(edge, f, 0.0, 0.0)
            surface = BRep_Tool.Surface_s(f)
            on = np.array(
                [[q.X(), q.Y(), q.Z()] for q in (surface.Value(pcurve.Value(t).X(), pcurve.Value(t).Y()) for t in ts)]
            )
            np.testing.assert_allclose(on, p3, atol=1e-12)
        if all(any(f.IsSame(t) for t in tops) for f in fs):
            seams += 1
            assert BRep_Tool.Continuity_s(edge, fs[0], fs[1]) == GeomAbs_C2
    assert seams > 0


def test_split_axis_keeps_the_function_and_shares_the_cut_poles():
    from scipy.interpolate import BSpline, make_interp_spline

    rng = np.random.default_rng(3)
    x = np.sort(rng.random(60))
    spline = make_interp_spline(x, rng.standard_normal((60, 2)), k=3)
    axis, coef = split_axis(spline.t, spline.c, 9, 0)
    assert axis.pieces == 7  # 57 spans in pieces of at most 9
    q = np.linspace(x[0], x[-1], 3001)
    np.testing.assert_allclose(BSpline(axis.t, coef, 3)(q), spline(q), atol=1e-12)
    for r in range(axis.pieces):
        knots, mults = axis.knots_mults(r)
        assert 1 <= knots.size - 1 <= 9
        piece = BSpline(np.repeat(knots, mults), coef[axis.breaks[r] : axis.breaks[r + 1] + 1], 3)
        inside = q[(q >= knots[0]) & (q <= knots[-1])]
        np.testing.assert_allclose(piece(inside), spline(inside), atol=1e-12)
        np.testing.assert_allclose(coef[axis.breaks[r]], spline(knots[0]), atol=1e-12)  # interpolating ends
    linear = make_interp_spline(x, x, k=3)
    _, gx = split_axis(linear.t, linear.c, 9, 0)
    np.testing.assert_allclose(axis.greville, gx, atol=1e-14)  # (u, v) = (x, y) stays exact
    assert np.all(axis.greville[axis.breaks] == axis.cuts)
    with pytest.raises(ValueError, match="`per_face` must be >= 4"):
        split_axis(spline.t, spline.c, 3, 0)


# ---------------------------------------------------------------------------- STEP and gmsh
@pytest.fixture(scope="module")
def terrain_step(terrain, tmp_path_factory):
    from trispline_cad import export

    path = tmp_path_factory.mktemp("bspline") / "terrain.step"
    export(terrain[2], path)
    return path


def test_rough_terrain_step_round_trip_with_occ(terrain, terrain_step):
    spline, base, solid, _ = terrain
    reader = STEPControl_Reader()
    assert reader.ReadFile(str(terrain_step)) == IFSelect_RetDone
    reader.TransferRoots()
    shape = reader.OneShape()
    assert BRepCheck_Analyzer(shape).IsValid()
    assert len(unique(shape, TopAbs_SOLID)) == 1
    assert len(faces_of(shape)) == len(faces_of(solid))
    assert abs(default_volume(shape) / exact_volume(spline, base) - 1) < 1e-4


def test_rough_terrain_step_in_gmsh(terrain, terrain_step):
    gmsh = pytest.importorskip("gmsh")
    spline, base, _, _ = terrain
    gmsh.initialize(interruptible=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        volumes = gmsh.model.occ.importShapes(str(terrain_step))
        gmsh.model.occ.synchronize()
        assert [dim for dim, _ in volumes] == [3]
        assert abs(gmsh.model.occ.getMass(3, volumes[0][1]) / exact_volume(spline, base) - 1) < 1e-4
    finally:
        gmsh.finalize()


@pytest.fixture(scope="module")
def plaque():
    """(spline, base, solid): the DEM's every 16th node (22 × 26, unit cells, heights in 100 m), 0.1 apart."""
    cbook = pytest.importorskip("matplotlib.cbook")
    z = cbook.get_sample_data("jacksboro_fault_dem.npz")["elevation"].astype(float)[::16, ::16]
    x, y = np.arange(z.shape[0]) * 1.0, np.arange(z.shape[1]) * 1.0
    spline, _ = smooth(x, y, z / 100.0)
    base = float(spline.grid(np.linspace(0, x[-1], 400), np.linspace(0, y[-1], 400)).min()) - 0.5
    solid = make_bspline_solid(spline, base, 0.1)
    assert len(faces_of(solid)) > 6
    return spline, base, solid


def test_a_hole_drilled_through_a_plaque(plaque):
    """CadQuery drills up through the base at its centre and removes the column of S above the disc."""
    spline, base, solid = plaque
    x0, x1, y0, y1 = spline.bounds
    radius = 2.0
    drilled = (
        cq.Workplane().add(cq.Solid(solid)).faces("<Z").workplane(centerOption="CenterOfMass").hole(2 * radius).val()
    )
    assert drilled.isValid()
    nodes, weights = np.polynomial.legendre.leggauss(48)
    r, wr = (nodes + 1) / 2 * radius, weights / 2 * radius
    theta = np.linspace(0, 2 * np.pi, 256, endpoint=False)
    R, T = np.meshgrid(r, theta, indexing="ij")
    column = float(
        ((spline((x0 + x1) / 2 + R * np.cos(T), (y0 + y1) / 2 + R * np.sin(T)) - base) * (wr * r)[:, None]).sum()
        * 2
        * np.pi
        / theta.size
    )
    removed = exact_volume(spline, base) - drilled.Volume()
    assert removed == pytest.approx(column, rel=2e-3)


def test_gmsh_meshes_a_rough_plaque(plaque, tmp_path):
    """The plaque's STEP in gmsh: same volume, and a 3-D mesh whose tets fill it."""
    gmsh = pytest.importorskip("gmsh")
    from trispline_cad import export

    spline, base, solid = plaque
    path = tmp_path / "plaque.step"
    export(solid, path)
    exact = exact_volume(spline, base)
    gmsh.initialize(interruptible=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        volumes = gmsh.model.occ.importShapes(str(path))
        gmsh.model.occ.synchronize()
        assert abs(gmsh.model.occ.getMass(3, volumes[0][1]) / exact - 1) < 1e-4
        gmsh.option.setNumber("Mesh.MeshSizeMax", 1.0)
        gmsh.model.mesh.generate(3)
        types, _, nodes = gmsh.model.mesh.getElements(3)
        assert list(types) == [4]  # linear tetrahedra
        tags, coords, _ = gmsh.model.mesh.getNodes()
    finally:
        gmsh.finalize()
    points = coords.reshape(-1, 3)
    order = np.argsort(tags)
    tets = points[order[np.searchsorted(tags[order], nodes[0])]].reshape(-1, 4, 3)
    a, b, c, d = (tets[:, k] for k in range(4))
    meshed = float(np.abs(np.einsum("ij,ij->i", np.cross(b - a, c - a), d - a)).sum()) / 6
    assert meshed == pytest.approx(exact, rel=0.01)


def test_bspline_solid_volume_is_the_exact_integral_of_its_faces():
    from OCP.BRepGProp import BRepGProp
    from OCP.GProp import GProp_GProps
    from trispline_cad.brep.bspline import bspline_solid_volume, make_bspline_solid

    rng = np.random.default_rng(5)
    x = np.linspace(0, 30, 12)
    y = np.linspace(0, 20, 10)
    z = 5 + np.sin(x[:, None] / 4) * np.cos(y[None, :] / 3) + 0.2 * rng.standard_normal((12, 10))
    s, _ = interpolate(x, y, z, method="global")
    solid = make_bspline_solid(s, 0.0, 1e-3)
    deviation = solid.deviation
    props = GProp_GProps()
    BRepGProp.VolumeProperties_s(solid, props, 1e-9)  # OCC's adaptive integration, tight
    exact = bspline_solid_volume(solid, 0.0)
    assert abs(exact - props.Mass()) <= 1e-8 * props.Mass()
    assert abs(exact - s.integral()) <= deviation * 30 * 20  # within the certified deviation of S
    assert abs(bspline_solid_volume(solid, -2.0) - exact - 2.0 * 30 * 20) < 1e-6 * exact


def test_open_bspline_surface_of_rough_data_has_the_right_area_with_occ_defaults():
    """make_brep(surface='bspline') without a base: cut faces too, so Area() and Center() are right."""
    import cadquery as cq
    from trispline_cad.brep import make_brep

    rng = np.random.default_rng(3)
    x = np.linspace(0, 60, 41)
    y = np.linspace(0, 50, 36)
    z = 3 * np.sin(x[:, None] / 7) * np.cos(y[None, :] / 5) + 0.3 * rng.standard_normal((41, 36))
    s, _ = interpolate(x, y, z, method="global")
    shape = make_brep(s, None, "bspline", 0.1)  # one face of it: Area() 4.3 % off (measured)
    surface = cq.Shape.cast(shape)
    assert isinstance(surface, cq.Shell) and len(surface.Faces()) > 1
    exact = cq.Shape.cast(make_brep(s, None, "exact"))
    assert surface.Area() == pytest.approx(exact.Area(), rel=1e-3)
    assert surface.Center().x == pytest.approx(exact.Center().x, abs=0.05)
