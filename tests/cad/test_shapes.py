"""The one shape coercion (trispline_cad.shapes): every entry point that takes a shape takes every kind.

A table: each entry point (export to STEP and STL, render, part_triangles, shape_to_mesh,
is_valid, cut_solid's tool, check_solid) against each kind of object a user holds (an OCC
shape, a CadQuery Shape and Workplane, build123d shapes, parts, part objects, builders and
lists, a shape of our builders, a trimesh mesh).  A mesh goes where a mesh makes sense
(the mesh formats, pictures) and is refused by name elsewhere.
"""

from __future__ import annotations

import numpy as np
import pytest

cq = pytest.importorskip("cadquery")
bd = pytest.importorskip("build123d")
trimesh = pytest.importorskip("trimesh")

import trispline_cad  # noqa: E402
from trispline_cad import shapes  # noqa: E402

from trispline_core import TriSpline  # noqa: E402

SIDE = 4.0


def _dome() -> TriSpline:
    x = np.linspace(-15, 15, 7)
    y = np.linspace(-10, 10, 5)
    return TriSpline(x, y, 4 + 4 * np.exp(-(x[:, None] ** 2 + y[None, :] ** 2) / 300))


def _bump() -> TriSpline:
    x = y = np.linspace(-SIDE / 2, SIDE / 2, 3)
    return TriSpline(x, y, 1 + 0.1 * np.add.outer(x, y))


def _occ_box():
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox
    from OCP.gp import gp_Pnt

    return BRepPrimAPI_MakeBox(gp_Pnt(-SIDE / 2, -SIDE / 2, -1), SIDE, SIDE, SIDE).Solid()


def _build_part():
    with bd.BuildPart() as part:
        bd.Box(SIDE, SIDE, SIDE)
    return part


#: Each kind of shape a user may hold: a factory of the object (a solid of a few cubic millimetres
#: about the origin, where it cuts the dome) and whether it is a mesh.
KINDS = {
    "TopoDS_Solid": (_occ_box, False),
    "cq.Solid": (lambda: cq.Solid(_occ_box()), False),
    "cq.Workplane": (lambda: cq.Workplane().box(SIDE, SIDE, SIDE), False),
    "cq.Workplane of two": (lambda: cq.Workplane().pushPoints([(-1, 0), (1, 0)]).box(2, 2, 2, combine=False), False),
    "bd.Part (Box)": (lambda: bd.Box(SIDE, SIDE, SIDE), False),
    "bd.Solid": (lambda: bd.Solid(_occ_box()), False),
    "bd.BuildPart": (_build_part, False),
    "bd.ShapeList": (lambda: bd.ShapeList([bd.Solid(_occ_box())]), False),
    "list of cq.Solid": (lambda: [cq.Solid(_occ_box())], False),
    "TriSplineSolid": (lambda: trispline_cad.TriSplineSolid(_bump(), base=-1.0), False),
    "make_solid's MeasuredSolid": (lambda: trispline_cad.make_solid(_bump(), -1.0), False),
    "trimesh": (lambda: trispline_cad.to_mesh(_bump(), base=-1.0), True),
}


def _export_step(obj, tmp_path):
    return trispline_cad.export(obj, tmp_path / "p.step").stat().st_size > 0


def _export_stl(obj, tmp_path):
    return trispline_cad.export(obj, tmp_path / "p.stl").stat().st_size > 84


def _render(obj, tmp_path):
    return trispline_cad.render(obj, tmp_path / "p.png", size=(64, 48)).get_figwidth() > 0


def _part_triangles(obj, tmp_path):
    from trispline_cad.preview import part_triangles

    return len(part_triangles(obj)[0]) >= 12


def _shape_to_mesh(obj, tmp_path):
    return len(trispline_cad.shape_to_mesh(obj).faces) >= 12


def _is_valid(obj, tmp_path):
    from trispline_cad.files import is_valid

    return is_valid(obj)


def _cut_solid(obj, tmp_path):
    s = _dome()
    whole = cq.Solid(trispline_cad.make_solid(s, 0.0)).Volume()
    return cq.Shape.cast(trispline_cad.cut_solid(s, 0.0, obj)).Volume() < whole - 1.0


def _check_solid(obj, tmp_path):
    return trispline_cad.check_solid(obj, "the part") is not None


#: Each entry point that takes a shape, and whether it takes a mesh.
ENTRY_POINTS = {
    "export .step": (_export_step, False),
    "export .stl": (_export_stl, True),
    "render": (_render, True),
    "part_triangles": (_part_triangles, False),
    "shape_to_mesh": (_shape_to_mesh, False),
    "is_valid": (_is_valid, False),
    "cut_solid tool": (_cut_solid, False),
    "check_solid": (_check_solid, False),
}


@pytest.mark.parametrize("kind", list(KINDS))
@pytest.mark.parametrize("entry", list(ENTRY_POINTS))
def test_every_entry_point_takes_every_kind_of_shape(entry, kind, tmp_path):
    call, takes_mesh = ENTRY_POINTS[entry]
    make, is_mesh = KINDS[kind]
    obj = make()
    if is_mesh and not takes_mesh:
        refusal = "cannot be written as .step" if entry == "export .step" else "must be an OCC TopoDS_Shape"
        with pytest.raises(TypeError, match=refusal):
            call(obj, tmp_path)
    else:
        assert bool(call(obj, tmp_path)) is True


@pytest.mark.parametrize("entry", list(ENTRY_POINTS))
def test_every_entry_point_refuses_what_is_not_a_shape_by_name(entry, tmp_path):
    call, takes_mesh = ENTRY_POINTS[entry]
    accepted = r"an OCC TopoDS_Shape, a CadQuery Workplane or Shape, a build123d shape, part or builder"
    with pytest.raises(TypeError, match=accepted + (".*a trimesh.Trimesh" if takes_mesh else "")):
        call(3.5, tmp_path)


@pytest.mark.parametrize("entry", list(ENTRY_POINTS))
@pytest.mark.parametrize(
    "empty, message",
    [
        (lambda: cq.Workplane(), "the Workplane holds no shape"),
        (lambda: bd.BuildPart(), r"the BuildPart holds no shape .*\(nothing was built in it"),
        (lambda: [], "empty list"),
        (lambda: bd.Part(), "empty build123d Part"),
    ],
    ids=["Workplane", "BuildPart", "list", "Part"],
)
def test_every_entry_point_refuses_an_empty_holder_by_name(entry, empty, message, tmp_path):
    call, _ = ENTRY_POINTS[entry]
    with pytest.raises(ValueError, match=message):
        call(empty(), tmp_path)


def test_a_workplane_or_list_of_several_shapes_is_one_compound():
    from OCP.TopAbs import TopAbs_COMPOUND

    two = KINDS["cq.Workplane of two"][0]()
    assert shapes.occ_shape(two).ShapeType() == TopAbs_COMPOUND
    assert shapes.occ_shape([cq.Solid(_occ_box()), _occ_box()]).ShapeType() == TopAbs_COMPOUND
    one = cq.Workplane().box(1, 1, 1)
    assert shapes.occ_shape(one).IsSame(one.val().wrapped)  # one shape: itself, no compound


def test_a_list_names_the_item_that_is_not_a_shape():
    with pytest.raises(TypeError, match=r"`tool\[1\]` must be .*; got builtins.str"):
        shapes.occ_shape([_occ_box(), "drill"], "tool")


def test_builders_results_stay_themselves_in_the_frameworks():
    """cq.Solid and bd.Solid hold the very shape a builder returned (its deviation included)."""
    solid = trispline_cad.make_brep(_bump(), -1.0, surface="bspline")
    assert cq.Solid(solid).wrapped.deviation == solid.deviation
    assert shapes.occ_shape(bd.Solid(solid)).IsSame(solid)
