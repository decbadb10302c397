"""Tests of trispline_cad.brep.exact.cut_solid: booleans done only on the cells under the tool (issue 16, item 2)."""

from __future__ import annotations

import pytest
from OCP.BRepAlgoAPI import BRepAlgoAPI_Cut
from OCP.BRepCheck import BRepCheck_Analyzer
from OCP.ShapeAnalysis import ShapeAnalysis_FreeBounds
from OCP.TopAbs import TopAbs_EDGE
from trispline_cad.brep import exact, make_solid
from trispline_cad.brep.exact import cut_solid

from ..conftest import build_spline
from .conftest import faces_of, unique, volume

cq = pytest.importorskip("cadquery")


def drill(x, y, z0, radius, depth):
    return cq.Workplane("XY").workplane(offset=z0).center(x, y).circle(radius).extrude(depth).val().wrapped


def block(x, y, dx, dy, z0, dz):
    return cq.Workplane("XY").box(dx, dy, dz, centered=False).translate((x, y, z0)).val().wrapped


@pytest.fixture(scope="module")
def spline():
    return build_spline(12, 10, seed=4)  # on [0, 1] x [0, 1.2]


def tools(base):
    return {
        "through hole": drill(0.5, 0.6, base - 1, 0.05, 10),
        "blind hole": drill(0.4, 0.5, base - 1, 0.04, 1.2),
        "pocket from the top": block(0.45, 0.55, 0.1, 0.12, base + 0.6, 10),
        "at the side (whole solid)": drill(0.0, 0.6, base - 1, 0.05, 10),
    }


@pytest.mark.parametrize("name", ["through hole", "blind hole", "pocket from the top", "at the side (whole solid)"])
def test_local_cut_equals_the_whole_boolean(spline, name, monkeypatch):
    base = float(spline.z.min()) - 0.5
    tool = tools(base)[name]
    solid = make_solid(spline, base)
    reference = BRepAlgoAPI_Cut(solid, tool).Shape()
    seen, cut = [], exact._cut_everything
    monkeypatch.setattr(exact, "_cut_everything", lambda s, t: seen.append(len(faces_of(s))) or cut(s, t))
    result = cut_solid(spline, base, tool)
    # OCC saw only the cells under the tool (and one more each side) plus 5 walls and base, or the whole solid
    assert seen == ([2 * 12 * 10 + 5] if name == "at the side (whole solid)" else [seen[0]])
    assert name == "at the side (whole solid)" or seen[0] <= 2 * 5 * 5 + 5
    assert BRepCheck_Analyzer(result).IsValid()
    free = ShapeAnalysis_FreeBounds(result)
    assert len(unique(free.GetOpenWires(), TopAbs_EDGE)) == 0
    removed, expected = volume(solid) - volume(result), volume(solid) - volume(reference)
    assert expected > 1e-4
    assert removed == pytest.approx(expected, rel=1e-7)
    if name != "at the side (whole solid)":
        # the untouched cells' faces are the very faces of a fresh build: 2 m n top faces minus those cut
        assert len(faces_of(result)) >= 2 * 12 * 10 - 2 * 3 * 3


def test_local_cut_survives_step(spline, tmp_path):
    from trispline_cad.files import export, read_step

    base = float(spline.z.min()) - 0.5
    result = cut_solid(spline, base, tools(base)["through hole"])
    export(result, tmp_path / "drilled.step")
    back = read_step(tmp_path / "drilled.step")
    assert BRepCheck_Analyzer(back).IsValid()
    assert volume(back) == pytest.approx(volume(result), rel=1e-6)


def test_local_cut_checks_its_arguments(spline):
    with pytest.raises(ValueError, match="must lie below the surface minimum"):
        cut_solid(spline, float(spline.z.max()), drill(0.5, 0.6, -5, 0.05, 10))
    with pytest.raises(TypeError, match="`spline` must be a trispline_core.TriSpline"):
        cut_solid(None, 0.0, drill(0.5, 0.6, -5, 0.05, 10))
