"""Tests of trispline_cad.brep.thicken: thin walls and hollow trimmed parts that OCC's offset gets wrong.

The reference case (issue 15, item 2): an exact dome trimmed by an elliptic
cylinder.  CadQuery ``faces("<Z").shell(-2)`` on it returns the trimmed faces
plus one offset face (an invalid solid of 7313 instead of 4531 mm³).  The part
hollowed with :func:`make_offset_solid` must be valid, have the cavity an
independent quadrature gives, and survive STEP (OCC re-import, gmsh).
"""

from __future__ import annotations

import numpy as np
import pytest
from OCP.BRepCheck import BRepCheck_Analyzer
from scipy.spatial import cKDTree
from trispline_cad.brep import make_solid
from trispline_cad.brep.thicken import CELLS_PER_PATCH, make_offset_shell, make_offset_solid, offset_heights, thicken

from trispline_core import TriSpline

from .conftest import faces_of, volume

A, B, BASE, T = 30.0, 20.0, -2.0, 2.0  # ellipse semi-axes, base, wall


@pytest.fixture(scope="module")
def dome() -> TriSpline:
    x, y = np.linspace(-50, 50, 21), np.linspace(-30, 30, 21)
    return TriSpline(x, y, 8 * np.exp(-(x[:, None] ** 2 + y[None, :] ** 2) / 400))


def midpoint_volume(spline, distance, inside=None, lower=None, nx=800, ny=480):
    """∫∫ (upper − lower) by the midpoint rule over the grid (or the points where ``inside``)."""
    x0, x1, y0, y1 = spline.bounds
    gx, gy = np.linspace(x0, x1, nx + 1), np.linspace(y0, y1, ny + 1)
    mx, my = (gx[1:] + gx[:-1]) / 2, (gy[1:] + gy[:-1]) / 2
    X, Y = np.meshgrid(mx, my, indexing="ij")
    g = offset_heights(spline, distance, X, Y)
    height = np.abs(spline.grid(mx, my) - g) if lower is None else g - lower
    if inside is not None:
        height = height * inside(X, Y)
    return float(height.sum()) * (gx[1] - gx[0]) * (gy[1] - gy[0])


def step_round_trip(shape, path):
    from trispline_cad.files import export, read_step

    export(shape, path)
    return read_step(path)


# ---------------------------------------------------------------------------- the offset surface
@pytest.mark.parametrize("distance", [2.0, -1.5])
def test_offset_points_lie_at_the_distance_from_the_surface(dome, distance):
    rng = np.random.default_rng(3)
    x, y = rng.uniform(-45, 45, 40), rng.uniform(-25, 25, 40)
    g = offset_heights(dome, distance, x, y)
    # the distance to the surface sampled densely around each point (spacing <= 0.0125: error below 5e-5)
    r = abs(distance) + 1.0
    for xi, yi, gi in zip(x, y, g):
        sx, sy = np.linspace(xi - r, xi + r, 481), np.linspace(yi - r, yi + r, 481)
        pts = np.stack(
            np.broadcast_arrays(sx[:, None], sy[None, :], dome.grid(sx, sy, extrapolate=True)), axis=-1
        ).reshape(-1, 3)
        assert np.linalg.norm(pts - [xi, yi, gi], axis=-1).min() == pytest.approx(abs(distance), abs=5e-5)
    assert np.all(np.sign(dome(x, y) - g) == np.sign(distance))


def test_offset_that_folds_over_itself_is_refused(dome):
    # the dome's top has radius of curvature 25: a 30 mm offset folds
    with pytest.raises(ValueError, match="folds over itself"):
        offset_heights(dome, 30.0, np.array([0.0]), np.array([0.0]))
    with pytest.raises(ValueError, match="folds over itself"):
        thicken(dome, 30.0)


def test_offset_shell_is_patches_with_shared_edges(dome):
    shell, deviation = make_offset_shell(dome, 2.0, tolerance=1e-3)
    assert BRepCheck_Analyzer(shell).IsValid()
    m, n = dome.cells
    assert len(faces_of(shell)) == -(-m // CELLS_PER_PATCH) * -(-n // CELLS_PER_PATCH)
    assert 0 < deviation < 1e-3


# ---------------------------------------------------------------------------- thicken
@pytest.mark.parametrize("thickness", [2.0, -2.0])
def test_thicken_is_a_valid_sheet_with_the_right_volume_that_survives_step(dome, thickness, tmp_path):
    solid, deviation = thicken(dome, thickness)
    assert deviation < 1e-3
    assert BRepCheck_Analyzer(solid).IsValid()
    m, n = dome.cells
    assert len(faces_of(solid)) == 2 * m * n + -(-m // CELLS_PER_PATCH) * -(-n // CELLS_PER_PATCH) + 4
    expected = midpoint_volume(dome, thickness)
    area = 100.0 * 60.0
    assert volume(solid) == pytest.approx(expected, abs=2 * deviation * area + 1e-5 * expected)
    back = step_round_trip(solid, tmp_path / "sheet.step")
    assert BRepCheck_Analyzer(back).IsValid()
    assert volume(back) == pytest.approx(volume(solid), rel=1e-6)


def test_thicken_refuses_bad_thickness(dome):
    with pytest.raises(ValueError, match="`thickness` must not be 0"):
        thicken(dome, 0.0)
    with pytest.raises(ValueError, match="`thickness` must be finite"):
        thicken(dome, float("nan"))
    with pytest.raises(ValueError, match="`tolerance` must be a positive"):
        thicken(dome, 1.0, tolerance=-1.0)


def test_offset_solid_base_must_lie_below_the_offset(dome):
    with pytest.raises(ValueError, match="`base` = 0.0 must lie below the offset surface"):
        make_offset_solid(dome, 2.0, 0.0)


# ---------------------------------------------------------------------------- a hollow trimmed part
def _elliptic_prism(cq, a, b, z0, height, inset=0.0):
    """A vertical elliptic prism; with ``inset`` its profile offset inwards, as B-splines.

    (CadQuery's ``offset2D`` gives ``Geom_OffsetCurve`` edges, which OCC's STEP
    writer drops: they are converted first.)
    """
    from OCP.BRepBuilderAPI import BRepBuilderAPI_NurbsConvert

    profile = cq.Workplane("XY").workplane(offset=z0).ellipse(a, b)
    if inset:
        profile = profile.offset2D(-inset)
    wire = cq.Wire(BRepBuilderAPI_NurbsConvert(profile.val().wrapped, True).Shape())
    return cq.Workplane(obj=cq.Solid.extrudeLinear(cq.Face.makeFromWires(wire), cq.Vector(0, 0, height)))


def test_hollow_trimmed_exact_dome_is_hollow_and_survives_step(dome, tmp_path):
    cq = pytest.importorskip("cadquery")
    part = cq.Workplane(obj=cq.Solid(make_solid(dome, BASE))).intersect(_elliptic_prism(cq, A, B, BASE - 10, 100))
    core, deviation = make_offset_solid(dome, T, BASE - 1.0)
    cavity = cq.Workplane(obj=cq.Solid(core)).intersect(_elliptic_prism(cq, A, B, BASE - 10, 100, inset=T))
    hollow = part.cut(cavity).val()
    assert hollow.isValid() and len(hollow.Solids()) == 1

    # the cavity: points of the ellipse at least T inside its rim, from the base up to the offset surface
    rim = np.linspace(0, 2 * np.pi, 40001)
    tree = cKDTree(np.stack([A * np.cos(rim), B * np.sin(rim)], axis=-1))

    def inside(X, Y):
        d, _ = tree.query(np.stack([X.ravel(), Y.ravel()], axis=-1))
        return ((X / A) ** 2 + (Y / B) ** 2 < 1) & (d.reshape(X.shape) >= T)

    cavity_volume = midpoint_volume(dome, T, inside=inside, lower=BASE, nx=1000, ny=600)
    removed = part.val().Volume() - hollow.Volume()
    assert removed == pytest.approx(cavity_volume, rel=2e-4)  # measured 4e-5
    assert hollow.Volume() < 0.5 * part.val().Volume()  # OCC's shell left 7313 of 11377

    path = tmp_path / "hollow.step"
    back = step_round_trip(hollow.wrapped, path)
    assert BRepCheck_Analyzer(back).IsValid()
    assert volume(back) == pytest.approx(hollow.Volume(), rel=1e-6)

    gmsh = pytest.importorskip("gmsh")
    gmsh.initialize()
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.occ.importShapes(str(path))
        gmsh.model.occ.synchronize()
        volumes = gmsh.model.getEntities(3)
        assert len(volumes) == 1
        assert gmsh.model.occ.getMass(3, volumes[0][1]) == pytest.approx(hollow.Volume(), rel=1e-6)
        gmsh.option.setNumber("Mesh.MeshSizeMax", 3.0)
        gmsh.model.mesh.generate(3)
        assert len(gmsh.model.mesh.getNodes()[0]) > 100
    finally:
        gmsh.finalize()
