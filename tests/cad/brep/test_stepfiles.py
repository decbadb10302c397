"""Tests of trispline_cad.stepfiles.compact_step: repeated geometry of exact STEP files written once (issue 16.3)."""

from __future__ import annotations

import re

import pytest
from OCP.BRepCheck import BRepCheck_Analyzer
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_VERTEX
from trispline_cad.brep import make_solid
from trispline_cad.files import export, read_step
from trispline_cad.stepfiles import compact_step

from .conftest import unique, volume


def counts(text: str) -> dict[str, int]:
    kinds = ("ADVANCED_FACE", "EDGE_CURVE", "VERTEX_POINT", "ORIENTED_EDGE", "EDGE_LOOP", "CARTESIAN_POINT",
             "B_SPLINE_SURFACE_WITH_KNOTS", "PCURVE")
    return {k: len(re.findall(rf"=\s*{k}\(", text)) for k in kinds}


def _raw_step(shape, path, pcurves: bool):
    """The STEP file of the writer without compaction."""
    from trispline_cad.files import _write_step
    _write_step(shape, path, pcurves=pcurves, compact=False)
    return path


def test_export_writes_compact_step_files(make_spline, tmp_path):
    """files.export compacts what it writes (the staging file, in place): about 1.6 KB per face."""
    s = make_spline(10, 12, 3)
    solid = make_solid(s, float(s.z.min()) - 0.5)
    path = export(solid, tmp_path / "part.step")
    assert path.stat().st_size / (2 * 10 * 12 + 5) < 2000
    assert sorted(p.name for p in tmp_path.iterdir()) == ["part.step"]        # no scratch file left
    back = read_step(path)
    assert BRepCheck_Analyzer(back).IsValid()
    assert volume(back) == pytest.approx(volume(solid), rel=1e-9)


@pytest.mark.parametrize("pcurves", [True, False])
def test_compact_step_halves_the_file_and_reads_back_the_same_solid(make_spline, tmp_path, pcurves):
    s = make_spline(10, 12, 3)
    solid = make_solid(s, float(s.z.min()) - 0.5)
    path = _raw_step(solid, tmp_path / "part.step", pcurves)      # OCC's writer alone
    original = read_step(path)
    text = path.read_text(encoding="latin-1")
    before, after = compact_step(path)
    assert before == len(text.encode("latin-1")) and after == path.stat().st_size
    faces = 2 * 10 * 12 + 5
    assert before / faces > (3500 if pcurves else 2200)   # measured 4.1 KB with pcurves, 2.6 KB without
    assert after / faces < (2000 if pcurves else 1500)    # measured 1.6 KB and 1.3 KB
    compact = path.read_text(encoding="latin-1")
    was, now = counts(text), counts(compact)
    for kind in ("ADVANCED_FACE", "EDGE_CURVE", "VERTEX_POINT", "ORIENTED_EDGE", "EDGE_LOOP"):
        assert now[kind] == was[kind]                     # topology is never merged
    assert now["CARTESIAN_POINT"] < 0.6 * was["CARTESIAN_POINT"]
    back = read_step(path)
    assert BRepCheck_Analyzer(back).IsValid()
    assert volume(back) == pytest.approx(volume(original), rel=1e-12)
    for kind in (TopAbs_FACE, TopAbs_EDGE, TopAbs_VERTEX):
        assert len(unique(back, kind)) == len(unique(original, kind))


def test_compacted_exact_step_meshes_in_gmsh(make_spline, tmp_path):
    gmsh = pytest.importorskip("gmsh")
    s = make_spline(6, 5, 1)
    solid = make_solid(s, float(s.z.min()) - 0.5)
    path = export(solid, tmp_path / "part.step")
    compact_step(path)
    gmsh.initialize()
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.occ.importShapes(str(path))
        gmsh.model.occ.synchronize()
        volumes = gmsh.model.getEntities(3)
        assert len(volumes) == 1
        assert gmsh.model.occ.getMass(3, volumes[0][1]) == pytest.approx(volume(solid), rel=1e-9)
        gmsh.option.setNumber("Mesh.MeshSizeMax", 0.2)
        gmsh.model.mesh.generate(3)
        assert len(gmsh.model.mesh.getNodes()[0]) > 50
    finally:
        gmsh.finalize()


def test_compact_step_leaves_other_files_alone(tmp_path):
    path = tmp_path / "notes.step"
    path.write_text("not a STEP file\n")
    assert compact_step(path) == (16, 16)
    assert path.read_text() == "not a STEP file\n"
    assert not list(tmp_path.glob("*.compact"))
