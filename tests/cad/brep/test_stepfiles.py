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
    kinds = (
        "ADVANCED_FACE",
        "EDGE_CURVE",
        "VERTEX_POINT",
        "ORIENTED_EDGE",
        "EDGE_LOOP",
        "CARTESIAN_POINT",
        "B_SPLINE_SURFACE_WITH_KNOTS",
        "PCURVE",
    )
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
    assert sorted(p.name for p in tmp_path.iterdir()) == ["part.step"]  # no scratch file left
    back = read_step(path)
    assert BRepCheck_Analyzer(back).IsValid()
    assert volume(back) == pytest.approx(volume(solid), rel=1e-9)


@pytest.mark.parametrize("pcurves", [True, False])
def test_compact_step_halves_the_file_and_reads_back_the_same_solid(make_spline, tmp_path, pcurves):
    s = make_spline(10, 12, 3)
    solid = make_solid(s, float(s.z.min()) - 0.5)
    path = _raw_step(solid, tmp_path / "part.step", pcurves)  # OCC's writer alone
    original = read_step(path)
    text = path.read_text(encoding="latin-1")
    before, after = compact_step(path)
    assert before == len(text.encode("latin-1")) and after == path.stat().st_size
    faces = 2 * 10 * 12 + 5
    assert before / faces > (3500 if pcurves else 2200)  # measured 4.1 KB with pcurves, 2.6 KB without
    assert after / faces < (2000 if pcurves else 1500)  # measured 1.6 KB and 1.3 KB
    compact = path.read_text(encoding="latin-1")
    was, now = counts(text), counts(compact)
    for kind in ("ADVANCED_FACE", "EDGE_CURVE", "VERTEX_POINT", "ORIENTED_EDGE", "EDGE_LOOP"):
        assert now[kind] == was[kind]  # topology is never merged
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


# --------------------------------------------------------------------------- one pass (issue 23, item 6)

# what differs between two writes of one shape by OCC: FILE_NAME's time stamp, and the product's
# name, 'Open CASCADE STEP translator 7.9 <a count of the translations in this process>'
_STAMP = re.compile(rb"'\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d'|(?<=STEP translator )[\d.]+ \d+")


def _two_pass(shape, path, pcurves: bool) -> bytes:
    """What export wrote before: OCC's writer to the file, then the regular-expression compaction of it."""
    from trispline_cad.stepfiles import _compact_text

    _raw_step(shape, path, pcurves)
    return _compact_text(path.read_bytes().decode("latin-1")).encode("latin-1")


@pytest.mark.parametrize("pcurves", [True, False])
def test_export_in_one_pass_writes_the_bytes_of_the_two_passes(make_spline, tmp_path, pcurves):
    s = make_spline(10, 12, 3)
    solid = make_solid(s, float(s.z.min()) - 0.5)
    before = _two_pass(solid, tmp_path / "before.step", pcurves)
    now = export(solid, tmp_path / "now.step", pcurves=pcurves).read_bytes()
    assert _STAMP.sub(b"''", now) == _STAMP.sub(b"''", before)
    assert len(now) == len(before) and now.count(b"\n") == before.count(b"\n")
    raw = tmp_path / "raw.step"  # and compact_step on a file, the same
    _raw_step(solid, raw, pcurves)
    compact_step(raw)
    assert _STAMP.sub(b"''", raw.read_bytes()) == _STAMP.sub(b"''", before)


_DATA = """ISO-10303-21;
HEADER;
FILE_NAME('a;b','2026',('x'),(''),'','','');
ENDSEC;
DATA;
#1 = CARTESIAN_POINT('',(0.,0.,1.));
#2 = CARTESIAN_POINT ( '' , ( 0. , 0. ,
   1. ) ) ;
#3 = VERTEX_POINT('a ; #2 '' #1',#2);
#4 = LINE('',#5,#06);
#5 = CARTESIAN_POINT('',(0.,0.,1.));
#6 = VECTOR('',#7,1.);
#7 = DIRECTION('',(1.,0.,0.));
#8 = LINE('',#1,#6);
#9 = ( GEOMETRIC_REPRESENTATION_CONTEXT(2) PARAMETRIC_REPRESENTATION_CONTEXT() REPRESENTATION_CONTEXT('2D SPACE','') );
#10 = ( GEOMETRIC_REPRESENTATION_CONTEXT(2) PARAMETRIC_REPRESENTATION_CONTEXT() REPRESENTATION_CONTEXT('2D SPACE','') );
#11 = DEFINITIONAL_REPRESENTATION('',(#4),#9);#12 = DEFINITIONAL_REPRESENTATION('',(#8),#10);
#13 = EDGE_CURVE('',#3,#3,# 1 2,.T.);
#14 = PCURVE('',#15,#11);
#15 = PCURVE('',#14,#12);
#16 = PRODUCT('it''s; #4','''''',(#13,#14, #15));
#17 = CARTESIAN_POINT('',(2.,0.,1.));
#18 = CARTESIAN_POINT('x',(2.,0.,1.));
#19 = CARTESIAN_POINT('x',(2.,0.,1.));
ENDSEC;
END-ISO-10303-21;
"""


def _both(text: str):
    from trispline_cad.stepfiles import _compact_data, _compact_text

    raw = text.encode("latin-1")
    begin, end = raw.find(b"\nDATA;") + 6, raw.find(b"\nENDSEC;", raw.find(b"\nDATA;"))
    return _compact_data(raw, begin, end), _compact_text(text)


def test_the_compiled_path_writes_what_the_regular_expressions_write():
    """Strings with ';', '#n' and quotes, spaces and lines anywhere, a leading zero, a complex
    instance, forward references and a cycle of mergeable entities: the same bytes."""
    from trispline_cad.stepfiles import compact_step_bytes

    fast, text = _both(_DATA)
    assert fast is not None
    assert compact_step_bytes(_DATA.encode("latin-1")) == text.encode("latin-1")
    lines = text.split("\nDATA;\n")[1].split("ENDSEC;")[0].splitlines()
    assert "#2=CARTESIAN_POINT('',(0.,0.,1.));" not in lines  # merged into #1
    assert "#3=VERTEX_POINT('a ; #2 '' #1',#1);" in lines  # strings verbatim
    assert "#4=LINE('',#1,#6);" in lines and not any(line.startswith("#8=") for line in lines)
    assert not any(line.startswith("#10=") for line in lines)
    assert "#13=EDGE_CURVE('',#3,#3,#11,.T.);" in lines  # '# 1 2' is #12, now #11
    assert "#19=CARTESIAN_POINT('x',(2.,0.,1.));" not in lines


@pytest.mark.parametrize(
    "change",
    [
        ("#7 = DIRECTION('',", "#7 = DIRECTION(\x0b'',"),  # whitespace only Python's \s knows
        ("#18 = CARTESIAN_POINT('x',", "#18 = CARTESIAN_POINT('x,"),  # an unterminated string
        ("#6 = VECTOR", "# 6 = VECTOR"),  # not an entity: the file is left alone
        ("#19 =", "#18 ="),  # a number twice
        ("#17 = CARTESIAN_POINT('',(2.,0.,1.));", "#17 = CARTESIAN_POINT('',(2.,0.,1.));\n#99999999 = X(#1);"),
    ],
)
def test_files_outside_the_compiled_path_go_through_the_regular_expressions(change):
    from trispline_cad.stepfiles import compact_step_bytes

    text = _DATA.replace(*change)
    fast, slow = _both(text)
    assert fast is None
    assert compact_step_bytes(text.encode("latin-1")) == (None if slow is None else slow.encode("latin-1"))


def test_a_dangling_reference_fails_as_before():
    from trispline_cad.stepfiles import compact_step_bytes

    text = _DATA.replace("#7 = DIRECTION", "#70 = DIRECTION")
    with pytest.raises(KeyError):
        compact_step_bytes(text.encode("latin-1"))
