"""Tests of trispline_cad.files: formats, round trips, atomic writes."""

from __future__ import annotations

import io
import os
import stat
import xml.etree.ElementTree as ET
import zipfile

import cadquery as cq
import numpy as np
import pytest
import trimesh
from OCP.BRepGProp import BRepGProp
from OCP.GProp import GProp_GProps
from OCP.Interface import Interface_Static
from OCP.TopAbs import TopAbs_FACE, TopAbs_SOLID
from OCP.TopExp import TopExp
from OCP.TopoDS import TopoDS_Shape
from OCP.TopTools import TopTools_IndexedMapOfShape
from trispline_cad.brep import make_solid
from trispline_cad.files import FORMATS, WRITERS, Writer, export, is_valid, read_brep, read_step, shape_to_mesh
from trispline_cad.mesh import to_mesh
from trispline_cad.outputs import check_destination

from trispline_core import TriSpline


def volume(shape) -> float:
    props = GProp_GProps()
    BRepGProp.VolumeProperties_s(shape, props, 1e-9)
    return props.Mass()


def count(shape, kind) -> int:
    found = TopTools_IndexedMapOfShape()
    TopExp.MapShapes_s(shape, kind, found)
    return found.Extent()


@pytest.fixture(scope="module")
def part():
    """A cadquery solid with planar and cylindrical (fillet, hole) faces."""
    return cq.Workplane().box(10, 6, 4).edges("|Z").fillet(1.5).faces(">Z").workplane().hole(2.0).val()


@pytest.fixture(scope="module")
def spline():
    rng = np.random.default_rng(0)
    x = np.concatenate([[0.0], np.cumsum(rng.uniform(0.5, 1.5, 6))])
    y = np.concatenate([[0.0], np.cumsum(rng.uniform(0.5, 1.5, 4))])
    return TriSpline(x, y, 2 + np.sin(x[:, None]) * np.cos(0.7 * y[None, :]))


@pytest.fixture(scope="module")
def solid_mesh(spline):
    return to_mesh(spline, base=0.0, samples=2)


def files(folder) -> list[str]:
    return sorted(os.listdir(folder))


# --------------------------------------------------------------------------- STEP


@pytest.mark.parametrize("name", ["part.step", "part.stp", "PART.STEP"])
def test_step_round_trip_is_one_valid_solid_of_the_same_volume(tmp_path, part, name):
    out = export(part, tmp_path / name)
    assert out == tmp_path / name and files(tmp_path) == [name]
    back = read_step(out)
    assert count(back, TopAbs_SOLID) == 1 and is_valid(back)
    assert volume(back) == pytest.approx(volume(part.wrapped), rel=1e-5)
    assert count(back, TopAbs_FACE) == count(part.wrapped, TopAbs_FACE)


def test_step_of_the_exact_spline_solid(tmp_path, spline):
    solid = make_solid(spline, 0.0)
    back = read_step(export(solid, tmp_path / "s.step"))
    assert count(back, TopAbs_SOLID) == 1 and is_valid(back)
    assert volume(back) == pytest.approx(spline.integral(), rel=1e-5)


def test_step_without_pcurves_is_smaller_valid_and_restores_the_setting(tmp_path, part):
    before = Interface_Static.IVal_s("write.surfacecurve.mode")
    full = export(part, tmp_path / "full.step")
    lean = export(part, tmp_path / "lean.step", pcurves=False)
    assert Interface_Static.IVal_s("write.surfacecurve.mode") == before
    assert lean.stat().st_size < 0.8 * full.stat().st_size
    back = read_step(lean)
    assert count(back, TopAbs_SOLID) == 1 and is_valid(back)
    assert volume(back) == pytest.approx(volume(part.wrapped), rel=1e-5)


def test_wrappers_and_workplanes_are_accepted(tmp_path, part):
    for obj in (part.wrapped, part, cq.Workplane().add(part)):
        out = export(obj, tmp_path / "w.brep")
        assert volume(read_brep(out)) == pytest.approx(volume(part.wrapped), rel=1e-12)


# --------------------------------------------------------------------------- BREP


def test_brep_round_trip_is_exact(tmp_path, part):
    back = read_brep(export(part, tmp_path / "part.brep"))
    assert is_valid(back)
    assert volume(back) == pytest.approx(volume(part.wrapped), rel=1e-14)
    assert count(back, TopAbs_FACE) == count(part.wrapped, TopAbs_FACE)
    # OCC writes BREP text with 15 significant digits: equal up to the last bit or two
    ours = np.array(sorted(v.toTuple() for v in cq.Shape.cast(back).Vertices()))
    theirs = np.array(sorted(v.toTuple() for v in part.Vertices()))
    np.testing.assert_allclose(ours, theirs, rtol=0, atol=1e-14 * np.abs(theirs).max())


def test_brep_of_binary_fractions_is_bit_exact(tmp_path):
    box = cq.Workplane().box(1.5, 2.25, 0.75).val()
    back = read_brep(export(box, tmp_path / "b.brep"))
    assert sorted(v.toTuple() for v in cq.Shape.cast(back).Vertices()) == sorted(v.toTuple() for v in box.Vertices())
    assert volume(back) == volume(box.wrapped)


# --------------------------------------------------------------------------- meshes


@pytest.mark.parametrize("ext", ["stl", "ply", "glb"])
def test_mesh_formats_reload_with_the_same_vertices_and_volume(tmp_path, solid_mesh, ext):
    out = export(solid_mesh, tmp_path / f"m.{ext}")
    back = trimesh.load(out, force="mesh")
    assert len(back.vertices) == len(solid_mesh.vertices)
    assert len(back.faces) == len(solid_mesh.faces)
    rel = 1e-6  # trimesh writes float32 coordinates
    assert back.volume == pytest.approx(solid_mesh.volume, rel=rel)
    assert back.is_watertight


def read_3mf(path):
    """Parse a 3MF file with the standard library: (vertices, triangles)."""
    with zipfile.ZipFile(path) as archive:
        assert {"[Content_Types].xml", "_rels/.rels", "3D/3dmodel.model"} <= set(archive.namelist())
        root = ET.fromstring(archive.read("3D/3dmodel.model"))
    ns = {"m": "http://schemas.microsoft.com/3dmanufacturing/core/2015/02"}
    vertices = np.array([[float(v.get(k)) for k in "xyz"] for v in root.iterfind(".//m:vertex", ns)])
    triangles = np.array([[int(t.get(k)) for k in ("v1", "v2", "v3")] for t in root.iterfind(".//m:triangle", ns)])
    assert root.find("m:build/m:item", ns).get("objectid") == "1"
    return vertices, triangles


def test_3mf_is_exact_and_reloads(tmp_path, solid_mesh):
    out = export(solid_mesh, tmp_path / "m.3mf")
    vertices, triangles = read_3mf(out)
    np.testing.assert_array_equal(vertices, solid_mesh.vertices)  # repr() round trip
    np.testing.assert_array_equal(triangles, solid_mesh.faces)
    pytest.importorskip("lxml")
    pytest.importorskip("networkx")
    back = trimesh.load(out, force="mesh")
    assert back.volume == pytest.approx(solid_mesh.volume, rel=1e-12)


def read_obj(path):
    """Parse an OBJ file with the standard library: (vertices, normals, triangles, normal indices)."""
    v, vn, f, fn = [], [], [], []
    for line in path.read_text(encoding="ascii").splitlines():
        kind, *rest = line.split()
        if kind == "v":
            v.append([float(t) for t in rest])
        elif kind == "vn":
            vn.append([float(t) for t in rest])
        elif kind == "f":
            pairs = [t.split("//") for t in rest]
            f.append([int(a) - 1 for a, _ in pairs])
            fn.append([int(b) - 1 for _, b in pairs])
        else:
            assert kind == "#", line
    return np.array(v), np.array(vn), np.array(f), np.array(fn)


def test_obj_is_exact_with_the_exact_normals_and_reloads(tmp_path, solid_mesh):
    out = export(solid_mesh, tmp_path / "m.obj")
    vertices, normals, triangles, normal_index = read_obj(out)
    np.testing.assert_array_equal(vertices, solid_mesh.vertices)  # repr() round trip
    np.testing.assert_array_equal(normals, solid_mesh.vertex_normals)  # to_mesh's exact normals
    np.testing.assert_array_equal(triangles, solid_mesh.faces)  # 1-based in the file
    np.testing.assert_array_equal(normal_index, solid_mesh.faces)
    back = trimesh.load(out, force="mesh", process=False)
    assert len(back.faces) == len(solid_mesh.faces)
    assert back.is_watertight
    assert back.volume == pytest.approx(solid_mesh.volume, rel=1e-12)


@pytest.mark.parametrize("ext", ["stl", "3mf", "obj"])
def test_occ_shapes_are_meshed_watertight(tmp_path, part, ext):
    out = export(part, tmp_path / f"p.{ext}", deflection=0.01)
    back = (
        trimesh.load(out, force="mesh")
        if ext == "stl"
        else trimesh.Trimesh(*read_3mf(out))
        if ext == "3mf"
        else trimesh.Trimesh(read_obj(out)[0], read_obj(out)[2])
    )
    back.merge_vertices()
    assert back.is_watertight
    assert back.volume == pytest.approx(volume(part.wrapped), rel=1e-2)


def test_shape_to_mesh_gets_finer_with_the_deflection(part):
    coarse = shape_to_mesh(cq.Workplane().cylinder(2, 1).val().wrapped, deflection=0.05)
    fine = shape_to_mesh(cq.Workplane().cylinder(2, 1).val().wrapped, deflection=0.001)
    exact = np.pi * 2
    assert coarse.is_watertight and fine.is_watertight
    assert abs(fine.volume - exact) < abs(coarse.volume - exact)


# --------------------------------------------------------------------------- atomic writes


def test_a_failing_writer_leaves_nothing_behind(tmp_path, solid_mesh, monkeypatch):
    def broken(mesh, tmp):
        tmp.write_bytes(b"partial")
        raise OSError("disk full")

    monkeypatch.setitem(WRITERS, ".stl", Writer("mesh", broken, "a writer that fails"))
    with pytest.raises(OSError, match="disk full"):
        export(solid_mesh, tmp_path / "m.stl")
    assert files(tmp_path) == []
    (tmp_path / "old.stl").write_bytes(b"keep me")
    with pytest.raises(OSError, match="disk full"):
        export(solid_mesh, tmp_path / "old.stl")
    assert files(tmp_path) == ["old.stl"] and (tmp_path / "old.stl").read_bytes() == b"keep me"


def test_written_files_get_ordinary_permissions(tmp_path, part):
    old = os.umask(0o022)
    try:
        out = export(part, tmp_path / "p.brep")
    finally:
        os.umask(old)
    assert stat.S_IMODE(out.stat().st_mode) == 0o644


# --------------------------------------------------------------------------- validation


def test_unknown_extension_lists_the_allowed_ones(tmp_path, part):
    with pytest.raises(
        ValueError,
        match=r"unknown output extension '\.iges'.*choose one of \.step, \.stp, "
        r"\.brep, \.stl, \.ply, \.glb, \.3mf, \.obj",
    ):
        export(part, tmp_path / "p.iges")
    with pytest.raises(ValueError, match="unknown output extension ''"):
        export(part, tmp_path / "noext")
    assert FORMATS == (".step", ".stp", ".brep", ".stl", ".ply", ".glb", ".3mf", ".obj")
    assert files(tmp_path) == []


def test_bad_destinations(tmp_path, part):
    (tmp_path / "dir.step").mkdir()
    with pytest.raises(ValueError, match="is a directory"):
        export(part, tmp_path / "dir.step")
    with pytest.raises(ValueError, match="output directory .* does not exist"):
        export(part, tmp_path / "missing" / "p.step")
    (tmp_path / "file").write_text("x")
    with pytest.raises(ValueError, match="output directory .* is not a directory"):
        export(part, tmp_path / "file" / "p.step")
    with pytest.raises(TypeError, match="`path` must be a str or os.PathLike"):
        check_destination(42)
    assert files(tmp_path) == ["dir.step", "file"]


@pytest.mark.skipif(os.name != "posix" or os.geteuid() == 0, reason="root may write anywhere")
def test_unwritable_directory(tmp_path, part):
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        with pytest.raises(PermissionError, match="is not writable"):
            export(part, locked / "p.step")
    finally:
        locked.chmod(0o700)


def test_bad_objects_and_options(tmp_path, part, solid_mesh):
    with pytest.raises(TypeError, match="a trimesh.Trimesh cannot be written as .step"):
        export(solid_mesh, tmp_path / "m.step")
    with pytest.raises(TypeError, match=r"`obj\[0\]` must be an OCC TopoDS_Shape.*got builtins.int"):
        export([1, 2], tmp_path / "m.step")
    with pytest.raises(TypeError, match="`obj` must be an OCC TopoDS_Shape.*a trimesh.Trimesh; got builtins.str"):
        export("part", tmp_path / "m.step")
    with pytest.raises(ValueError, match="null OCC shape"):
        export(TopoDS_Shape(), tmp_path / "m.brep")
    with pytest.raises(ValueError, match="the Workplane holds no shape to export"):
        export(cq.Workplane().pushPoints([(0, 0), (5, 0)]), tmp_path / "m.step")
    with pytest.raises(ValueError, match="a mesh without faces"):
        export(trimesh.Trimesh(), tmp_path / "m.stl")
    for bad in (0, -1.0, float("nan")):
        with pytest.raises(ValueError, match="`deflection` must be a positive finite number"):
            export(part, tmp_path / "m.stl", deflection=bad)
    for bad in ("0.1", True):
        with pytest.raises(TypeError, match="`deflection` must be a real number"):
            export(part, tmp_path / "m.stl", deflection=bad)
    with pytest.raises(TypeError, match="`pcurves` must be True or False"):
        export(part, tmp_path / "m.step", pcurves=0)
    assert files(tmp_path) == []


def test_readers_reject_bad_files(tmp_path):
    with pytest.raises(ValueError, match="no such file"):
        read_step(tmp_path / "none.step")
    with pytest.raises(ValueError, match="is not a file"):
        read_brep(tmp_path)
    junk = tmp_path / "junk.step"
    junk.write_text("ISO-10303-21;\nnot really\n")
    with pytest.raises(ValueError, match="could not be (read|transferred)|no shape"):
        read_step(junk)
    junk = tmp_path / "junk.brep"
    junk.write_bytes(b"\x00garbage")
    with pytest.raises(ValueError, match="could not be read as BREP"):
        read_brep(junk)


def test_mesh_bytes_match_trimesh(tmp_path, solid_mesh):
    out = export(solid_mesh, tmp_path / "m.ply")
    assert out.read_bytes() == solid_mesh.export(file_type="ply")
    loaded = trimesh.load(io.BytesIO(out.read_bytes()), file_type="ply", process=False)
    np.testing.assert_array_equal(loaded.vertices, solid_mesh.vertices.astype(np.float32))
    np.testing.assert_array_equal(loaded.faces, solid_mesh.faces)


@pytest.mark.parametrize("suffix", [".stl", ".ply", ".glb", ".3mf", ".obj"])
@pytest.mark.parametrize("far", [1e39, 1e300, np.inf])
def test_a_mesh_beyond_32_bit_floats_is_never_written(tmp_path, suffix, far):
    mesh = trimesh.Trimesh(vertices=[[0, 0, 0], [1, 0, 0], [0, 1, -far]], faces=[[0, 1, 2]], process=False)
    path = tmp_path / f"far{suffix}"
    with pytest.raises(ValueError, match=r"the mesh's coordinates reach .*32-bit floats.*nothing written"):
        export(mesh, path)
    assert sorted(os.listdir(tmp_path)) == []


def test_stl_is_byte_for_byte_trimesh_s_encoding(tmp_path):
    """The streamed writer must write what trimesh's encoder writes (degenerate triangles included)."""
    import trimesh
    from trispline_cad import export

    rng = np.random.default_rng(0)
    v = rng.standard_normal((300, 3))
    f = rng.integers(0, 300, (1000, 3))
    f[:5, 1] = f[:5, 0]  # degenerate: a zero normal
    mesh = trimesh.Trimesh(v, f, process=False)
    path = export(mesh, tmp_path / "m.stl")
    assert path.read_bytes() == trimesh.Trimesh(v, f, process=False).export(file_type="stl")
