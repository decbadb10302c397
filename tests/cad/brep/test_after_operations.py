"""The plugin's answers for what users do next, reachable from the package: fast holes in exact solids
(cut_solid) with CadQuery tools, and check_solid on CadQuery results."""

import cadquery as cq
import numpy as np
import pytest
import trispline_cad

from trispline_core import TriSpline


def _dome(cells=12):
    x = np.linspace(-30, 30, cells + 1)
    y = np.linspace(-20, 20, cells + 1)
    return TriSpline(x, y, 8 * np.exp(-(x[:, None] ** 2 + y[None, :] ** 2) / 300))


def test_cut_solid_takes_cadquery_tools_and_removes_what_the_full_boolean_removes():
    s = _dome()
    drill = cq.Workplane().center(3, 2).circle(2.5).extrude(30, both=True)
    fast = cq.Shape.cast(trispline_cad.cut_solid(s, 0.0, drill))
    full = cq.Solid(trispline_cad.make_solid(s, 0.0)).cut(drill.val())
    assert fast.isValid()
    assert fast.Volume() == pytest.approx(full.Volume(), rel=1e-9)
    assert full.Volume() < cq.Solid(trispline_cad.make_solid(s, 0.0)).Volume() - 100
    with pytest.raises(TypeError, match="`tool` must be an OCC TopoDS_Shape, a CadQuery Workplane or Shape"):
        trispline_cad.cut_solid(s, 0.0, "drill")


def test_check_solid_accepts_cadquery_results_and_names_a_wrong_volume():
    s = _dome()
    part = cq.Workplane().add(cq.Solid(trispline_cad.make_solid(s, 0.0)))
    volume = part.val().Volume()
    assert trispline_cad.check_solid(part, "plaque", volume) is not None
    with pytest.raises(ValueError, match="plaque"):
        trispline_cad.check_solid(part, "plaque", 2 * volume)
