"""cq.Workplane.trispline: registration, placement, combination, booleans, validation."""

import math

import numpy as np
import pytest

cq = pytest.importorskip("cadquery")

import trispline_cad  # noqa: E402  (registers the Workplane method)

from trispline_core import TriSpline  # noqa: E402

from ..conftest import cap_volume, dome_grid  # noqa: E402


def test_method_registered_on_import():
    assert callable(getattr(cq.Workplane, "trispline", None))
    assert cq.Workplane.trispline is trispline_cad.adapters.cadquery.trispline


def test_box_with_trispline_top_is_one_valid_solid():
    x, y, z = dome_grid()
    s = TriSpline(x, y, z)
    part = cq.Workplane().box(20, 20, 5).faces(">Z").workplane().trispline(x, y, z, base=0)
    solids = part.solids().vals()
    assert len(solids) == 1
    assert solids[0].isValid()
    assert solids[0].Volume() == pytest.approx(20 * 20 * 5 + cap_volume(s, 0.0), rel=1e-6)
    bb = solids[0].BoundingBox()
    assert bb.zmin == pytest.approx(-2.5, abs=1e-6)
    assert bb.zmax == pytest.approx(2.5 + float(s(0.0, 0.0)), abs=1e-3)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_grid_coordinates_are_relative_to_workplane_origin(seed):
    rng = np.random.default_rng(seed)
    dx, dy, dz = rng.uniform(-20, 20, 3)
    x, y, z = dome_grid(3, 3, half=2.0, seed=seed)
    s = TriSpline(x, y, z)
    shifted = cq.Workplane().workplane(offset=dz).center(dx, dy).trispline(s, base=-1).val()
    plain = cq.Workplane().trispline(s, base=-1).val()
    b0, b1 = plain.BoundingBox(), shifted.BoundingBox()
    assert (b1.xmin - b0.xmin, b1.ymin - b0.ymin, b1.zmin - b0.zmin) == pytest.approx((dx, dy, dz), abs=1e-6)
    assert b0.xmin == pytest.approx(-2.0, abs=1e-6) and b0.zmin == pytest.approx(-1.0, abs=1e-6)
    assert shifted.Volume() == pytest.approx(cap_volume(s, -1.0), rel=1e-9)


def test_z_follows_the_workplane_normal():
    x, y, z = dome_grid(3, 3, half=2.0, seed=8)
    s = TriSpline(x, y, z)
    # on "XZ" local x = X, local y = Z and the normal (local z) is -Y
    bb = cq.Workplane("XZ").trispline(s, base=-1).val().BoundingBox()
    assert (bb.xmin, bb.zmin, bb.zmax) == pytest.approx((-2, -2, 2), abs=1e-6)
    assert bb.ymax == pytest.approx(1.0, abs=1e-6)
    assert bb.ymin == pytest.approx(
        -float(s(np.linspace(-2, 2, 201)[:, None], np.linspace(-2, 2, 201)).max()), abs=1e-3
    )


def test_lone_solid_is_returned_as_built():
    x, y, z = dome_grid(3, 4, seed=9)
    solid = cq.Workplane().trispline(x, y, z, base=0).val()
    assert isinstance(solid, cq.Solid)
    assert len(solid.Faces()) == 2 * 3 * 4 + 5  # surface, four walls, base


def test_rarray_places_one_copy_per_point_and_fuses():
    x, y, z = dome_grid(3, 3, half=4.0, seed=1)
    s = TriSpline(x, y, z)
    top = cq.Workplane().box(40, 40, 2).faces(">Z").workplane().rarray(20, 20, 2, 2)
    fused = top.trispline(s, base=0)
    assert len(fused.solids().vals()) == 1
    assert fused.val().isValid()
    assert fused.val().Volume() == pytest.approx(40 * 40 * 2 + 4 * cap_volume(s, 0), rel=1e-6)

    separate = top.trispline(s, base=0, combine=False).vals()
    assert len(separate) == 4
    centers = sorted((round(v.BoundingBox().center.x, 6), round(v.BoundingBox().center.y, 6)) for v in separate)
    assert centers == [(-10, -10), (-10, 10), (10, -10), (10, 10)]
    # built once: every copy shares the same OCC geometry, only the location differs
    assert all(v.wrapped.IsPartner(separate[0].wrapped) for v in separate)


def test_combine_cut_makes_a_pocket():
    x, y, z = dome_grid(3, 4, half=5.0, seed=2)
    s = TriSpline(x, y, z)  # 0 < S <= 4, footprint [-5, 5]²
    block = cq.Workplane().box(20, 20, 10, centered=(True, True, False))  # z in [0, 10]
    # a workplane on the bottom face, facing up: the stack is empty, the block is the context solid
    pocket = block.faces("<Z").workplane(invert=True).trispline(s, base=-1, combine="cut")
    assert pocket.val().isValid()
    assert block.val().Volume() - pocket.val().Volume() == pytest.approx(cap_volume(s, 0), rel=1e-6)


def test_hole_through_trispline_solid_is_valid():
    x, y, z = dome_grid(4, 4, seed=3)
    s = TriSpline(x, y, z)
    part = cq.Workplane().box(20, 20, 5).faces(">Z").workplane().trispline(s, base=0)
    before = part.val().Volume()
    drilled = part.faces("<Z").workplane(centerOption="CenterOfBoundBox").hole(3)
    solid = drilled.val()
    assert solid.isValid() and len(drilled.solids().vals()) == 1
    r2 = math.pi * 1.5**2
    # the removed column runs from the bottom (z = -2.5) to the surface (2.5 + S)
    samples = 2.5 + 2.5 + s(np.linspace(-1.5, 1.5, 7)[:, None], np.linspace(-1.5, 1.5, 7))
    assert r2 * samples.min() * 0.999 < before - solid.Volume() < r2 * samples.max() * 1.001


def test_hole_from_the_spline_top_face():
    x, y, z = dome_grid(4, 4, seed=4)
    part = cq.Workplane().trispline(x, y, z, base=-3)
    drilled = part.faces(">Z").workplane(centerOption="CenterOfBoundBox").hole(2)
    assert drilled.val().isValid()
    assert drilled.val().Volume() < part.val().Volume()


def test_surface_without_base():
    x, y, z = dome_grid(3, 4, seed=5)
    shell = cq.Workplane().trispline(x, y, z).val()
    assert isinstance(shell, cq.Shell)
    assert len(shell.Faces()) == 2 * 3 * 4
    assert shell.isValid()
    bspline = cq.Workplane().trispline(x, y, z, surface="bspline", tolerance=1e-3).val()
    assert isinstance(bspline, cq.Shell) and len(bspline.Faces()) == 1  # a shell, even of one face
    # surface area agrees with the exact shell to the approximation tolerance
    assert bspline.Area() == pytest.approx(shell.Area(), rel=1e-3)


def test_bspline_solid_volume_within_tolerance():
    x, y, z = dome_grid(4, 4, seed=6)
    s = TriSpline(x, y, z)
    tol = 1e-3
    solid = cq.Workplane().trispline(s, base=0, surface="bspline", tolerance=tol).val()
    assert solid.isValid()
    assert abs(solid.Volume() - cap_volume(s, 0)) <= tol * 400 * 1.01


def test_spline_options_are_passed_through():
    x, y, z = dome_grid(3, 3, seed=7)
    exact = lambda X, Y: (np.zeros_like(X), np.zeros_like(X), np.zeros_like(X))
    a = cq.Workplane().trispline(x, y, z, base=0, boundary=exact).val()
    b = cq.Workplane().trispline(TriSpline(x, y, z, boundary=exact), base=0).val()
    assert a.Volume() == pytest.approx(b.Volume(), rel=1e-12)
    with pytest.raises(ValueError, match="boundary"):
        cq.Workplane().trispline(x, y, z, boundary="nope")


def test_passing_a_spline_with_arrays_is_a_type_error():
    x, y, z = dome_grid(3, 3)
    s = TriSpline(x, y, z)
    with pytest.raises(TypeError, match="`y`, `z` must not be given"):
        cq.Workplane().trispline(s, y, z)
    with pytest.raises(TypeError, match="`order` must not be given"):
        cq.Workplane().trispline(s, order="rows")
    with pytest.raises(TypeError, match="`z` missing"):
        cq.Workplane().trispline(x, y)
    with pytest.raises(TypeError, match="`y` and `z` missing"):
        cq.Workplane().trispline(x)


def test_bad_mode_base_combine():
    x, y, z = dome_grid(3, 3)
    s = TriSpline(x, y, z)
    with pytest.raises(ValueError, match=r"unknown `surface` 'mesh'; choose one of 'auto', 'exact', 'bspline'"):
        cq.Workplane().trispline(s, surface="mesh")
    with pytest.raises(TypeError, match=r"Workplane.trispline has no option `mode` .* is `surface`"):
        cq.Workplane().trispline(s, mode="bspline")
    with pytest.raises(ValueError, match="base"):
        cq.Workplane().trispline(s, base=10.0)  # above the surface
    with pytest.raises(ValueError, match="`base` must be finite"):
        cq.Workplane().trispline(s, base=float("nan"))
    with pytest.raises(TypeError, match="`base` must be a real number"):
        cq.Workplane().trispline(s, base="0")
    with pytest.raises(ValueError, match="`tolerance` must be a positive finite number, got -0.1"):
        cq.Workplane().trispline(s, tolerance=-0.1)
    with pytest.raises(TypeError, match="`tolerance` must be a real number"):
        cq.Workplane().trispline(s, surface="bspline", tolerance="fine")
    with pytest.raises(ValueError, match="unknown `combine` 'add'"):
        cq.Workplane().trispline(s, base=0, combine="add")


def test_trisurface_puts_the_exact_surface_through_points_on_the_stack():
    import numpy as np

    a, b = np.meshgrid(np.linspace(0, 1, 7), np.linspace(0, 2 * np.pi, 13), indexing="ij")
    tube = np.stack([np.cos(b) * (1 + 0.2 * a), np.sin(b) * (1 + 0.2 * a), 3 * a], axis=-1)
    tube[:, -1] = tube[:, 0]
    wp = cq.Workplane().pushPoints([(0, 0), (10, 0)]).trisurface(tube, periodic=(False, True))
    shells = wp.vals()
    assert len(shells) == 2 and all(isinstance(s, cq.Shell) and s.isValid() for s in shells)
    assert len(shells[0].Faces()) == 2 * 6 * 12
    assert abs(shells[1].Center().x - shells[0].Center().x - 10) < 1e-9
    # through every point, in the workplane's coordinates
    verts = np.array([v.toTuple() for v in shells[0].Vertices()])
    d = np.linalg.norm(tube.reshape(-1, 1, 3) - verts[None], axis=-1).min(axis=1)
    assert d.max() < 1e-9
    with pytest.raises(ValueError, match=r"`points` must have shape \(m\+1, n\+1, 3\)"):
        cq.Workplane().trisurface(tube[..., :2])
    cells = cq.Workplane().trisurface(tube, periodic=(False, True), faces="cell").val()
    assert isinstance(cells, cq.Shell) and cells.isValid() and len(cells.Faces()) == 6 * 12
    assert cells.Area() == pytest.approx(shells[0].Area(), rel=1e-6)


def test_the_adapter_uses_no_private_cadquery_api():
    """Only public names of CadQuery: no ``obj._name`` attribute anywhere in the adapter (eachpoint, findSolid …)."""
    import ast
    import inspect

    from trispline_cad.adapters import cadquery as adapter

    tree = ast.parse(inspect.getsource(adapter))
    private = sorted(
        {
            node.attr
            for node in ast.walk(tree)
            if isinstance(node, ast.Attribute) and node.attr.startswith("_") and not node.attr.startswith("__")
        }
    )
    assert private == []


def test_context_solid_is_what_combine_fuses_with():
    """findSolid's contract, which the adapter relies on: the solid on the stack or a parent, ValueError if none."""
    from trispline_cad.adapters.cadquery import context_solid

    assert context_solid(cq.Workplane()) is None
    assert context_solid(cq.Workplane().rect(2, 2)) is None
    box = cq.Workplane().box(2, 2, 2)
    assert context_solid(box).Volume() == pytest.approx(8.0)
    assert context_solid(box.faces(">Z").workplane()).Volume() == pytest.approx(8.0)  # found among the parents
    with pytest.raises(ValueError):
        cq.Workplane().findSolid()


def test_faces_per_cell_on_the_workplane():
    x, y, z = dome_grid()
    s = TriSpline(x, y, z)
    triangles = cq.Workplane().trispline(s, base=0, surface="exact")
    cells = cq.Workplane().trispline(s, base=0, surface="exact", faces="cell")
    assert len(triangles.faces().vals()) == 2 * 4 * 5 + 5 and len(cells.faces().vals()) == 4 * 5 + 5
    assert cells.val().isValid()
    assert cells.val().Volume() == pytest.approx(cap_volume(s, 0), rel=1e-6)
