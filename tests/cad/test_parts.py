"""A part within a tolerance of the data (trispline_cad.parts): the spline grid, the fit and the faces."""

from __future__ import annotations

import numpy as np
import pytest
from OCP.BRepCheck import BRepCheck_Analyzer
from trispline_cad.brep import AUTO_EXACT_FACES, bspline
from trispline_cad.brep.bspline import DataCheck, make_bspline_solid
from trispline_cad.parts import DEFAULT_TOLERANCE, FIT_SHARE, make_part, parse_tolerance, plan_grid_part

from trispline_core import TriSpline, interpolate


def dem(step: int = 2):
    from matplotlib import cbook

    d = cbook.get_sample_data("jacksboro_fault_dem.npz")
    z = d["elevation"].astype(float)[::step, ::step]
    return np.arange(z.shape[0]) * 92.6 * step, np.arange(z.shape[1]) * 74.4 * step, z


def faces(shape) -> int:
    from OCP.TopAbs import TopAbs_FACE
    from OCP.TopExp import TopExp
    from OCP.TopTools import TopTools_IndexedMapOfShape

    found = TopTools_IndexedMapOfShape()
    TopExp.MapShapes_s(shape, TopAbs_FACE, found)
    return found.Extent()


def test_tolerances_absolute_or_relative():
    assert parse_tolerance("1%", 840.0) == pytest.approx(8.4)
    assert parse_tolerance(2.5, 840.0) == 2.5 and parse_tolerance("0.5", 1.0) == 0.5
    assert DEFAULT_TOLERANCE == "1%"
    for bad in ("-1%", "abc", 0.0, float("inf")):
        with pytest.raises(ValueError, match=r"`tolerance` must be"):
            parse_tolerance(bad, 1.0)
    with pytest.raises(ValueError, match=r"relative to the data's z range, which is 0"):
        parse_tolerance("1%", 0.0)


def test_a_small_designed_grid_keeps_its_data_grid_and_is_interpolated():
    x = np.linspace(0, 4, 21)
    y = np.linspace(0, 3, 16)
    z = np.sin(x)[:, None] * np.cos(y)[None, :]
    plan = plan_grid_part(x, y, z)
    assert plan.grid == "data" and plan.spline.cells == (20, 15) and plan.surface == "exact"
    assert plan.report.method == "recursion" and plan.report.max_deviation == 0.0
    np.testing.assert_array_equal(plan.spline.sxy, interpolate(x, y, z)[0].sxy)


def test_a_small_under_resolved_dem_is_fitted_within_the_tolerance_not_left_to_gcv():
    """Every 12th node of the DEM (29×34, a small exact part): the recursion rings and GCV smooths
    by RMS 57 m, far beyond the 1 % tolerance (7.8 m); grid='auto' then takes the largest λ within
    it on the same grid (the README's second example).  grid='data' keeps GCV's fit and says how
    far it is."""
    x, y, z = dem(12)
    T = 0.01 * float(np.ptp(z))
    data = plan_grid_part(x, y, z, grid="data")
    assert data.grid == "data" and data.report.rms > T
    plan = plan_grid_part(x, y, z)
    rms = float(np.sqrt(np.mean((plan.spline.grid(x, y) - z) ** 2)))
    assert plan.grid == "data" and plan.spline.cells == (len(x) - 1, len(y) - 1)
    assert 0.8 * T < rms <= T and plan.report.rms == pytest.approx(rms, rel=1e-9)  # the largest λ: near T
    assert plan.report.smoothing < data.report.smoothing
    assert "deviates by RMS" in plan.grid_why and "the largest λ within it" in plan.grid_why


def test_a_dem_gets_a_compact_grid_within_the_tolerance_at_every_node():
    x, y, z = dem(2)
    span = float(np.ptp(z))
    plan = plan_grid_part(x, y, z, tolerance="2%", norm="max", surface="exact")
    m, n = plan.spline.cells
    assert plan.grid == "compact" and 2 * m * n < 2 * (len(x) - 1) * (len(y) - 1)
    residual = np.abs(plan.spline.grid(x, y) - z)
    assert residual.max() <= 0.02 * span  # met at every data node (exact faces: the whole)
    assert plan.report.max_deviation == pytest.approx(residual.max(), rel=1e-9)


def test_an_exact_dem_part_with_a_face_per_cell_is_valid_within_the_tolerance_at_the_data():
    """faces='cell' (issue 21): the exact part of the DEM (every 2nd node) within RMS 2 % has one face per
    cell, half the triangles' count, and the planner counts its faces so (auto: exact from 5000 cells down)."""
    x, y, z = dem(2)
    solid = make_part(x, y, z, base=float(z.min()) - 20.0, tolerance="2%", surface="exact", faces="cell")
    plan = solid.plan
    m, n = plan.spline.cells
    assert BRepCheck_Analyzer(solid).IsValid() and plan.faces == "cell"
    assert faces(solid) == m * n + 5
    residual = plan.spline.grid(x, y) - z
    assert np.sqrt(np.mean(residual**2)) <= 0.02 * float(np.ptp(z))
    auto = plan_grid_part(x, y, z, tolerance="2%", faces="cell")
    assert auto.surface == ("exact" if m * n <= AUTO_EXACT_FACES else "bspline"), auto.surface_why


def test_the_default_part_of_a_dem_is_a_valid_solid_within_the_tolerance_at_the_data():
    x, y, z = dem(2)
    solid = make_part(x, y, z, base=float(z.min()) - 20.0)
    plan = solid.plan
    assert BRepCheck_Analyzer(solid).IsValid()
    assert plan.grid == "compact" and plan.tolerance == pytest.approx(0.01 * float(np.ptp(z)))
    assert plan.report.rms <= FIT_SHARE * plan.tolerance
    if plan.surface == "bspline":  # the faces' part at the data, measured
        rms, largest = solid.data_deviation
        assert rms <= plan.tolerance and solid.deviation is not None
        assert faces(solid) < 2 * plan.spline.cells[0] * plan.spline.cells[1]
    else:
        assert 2 * plan.spline.cells[0] * plan.spline.cells[1] <= AUTO_EXACT_FACES


def test_data_check_measures_the_faces_at_the_data():
    x, y, z = dem(4)
    s, _ = interpolate(x, y, z, method="global")
    check = DataCheck(x, y, z, "rms", 5.0, grid=True)
    solid = make_bspline_solid(s, float(z.min() - np.ptp(z)), 50.0, check=check)
    rms, largest = solid.data_deviation
    assert rms <= 5.0
    # independently: OCC's own surface at a sample of the data nodes
    from OCP.BRep import BRep_Tool
    from OCP.BRepAdaptor import BRepAdaptor_Surface
    from OCP.TopAbs import TopAbs_FACE
    from OCP.TopExp import TopExp_Explorer
    from OCP.TopoDS import TopoDS

    top = []
    explorer = TopExp_Explorer(solid, TopAbs_FACE)
    while explorer.More():
        face = TopoDS.Face_s(explorer.Current())
        surface = BRepAdaptor_Surface(face)
        if surface.GetType().name == "GeomAbs_BSplineSurface":
            top.append((face, BRep_Tool.Surface_s(face)))
        explorer.Next()
    assert top
    rng = np.random.default_rng(0)
    worst = 0.0
    for i, j in zip(rng.integers(0, len(x), 200), rng.integers(0, len(y), 200)):
        for face, surface in top:
            u0, u1, v0, v1 = surface.Bounds()
            if u0 <= x[i] <= u1 and v0 <= y[j] <= v1:
                worst = max(worst, abs(surface.Value(x[i], y[j]).Z() - z[i, j]))
                break
    assert worst <= largest + 1e-6


@pytest.mark.parametrize("with_check", [False, True])
def test_the_advice_of_an_unreachable_bspline_tolerance_works(monkeypatch, with_check):
    """'choose a tolerance of at least T' is followed by success at T (the deviation it names was
    measured at the finest refinement within the pole limit)."""
    monkeypatch.setattr(bspline, "MAX_BSPLINE_POLES", 6_000)
    x, y, z = dem(8)
    from trispline_core import smooth
    from trispline_core.fitting.knots import uniform

    s, _ = smooth(x, y, z, knots=(uniform(x[0], x[-1], 17), uniform(y[0], y[-1], 19)), smoothing=1e-6)
    base = float(z.min() - np.ptp(z))
    check = (lambda t: DataCheck(x, y, z, "max", t, grid=True)) if with_check else (lambda t: None)
    with pytest.raises(ValueError, match=r"choose a tolerance of at least ([0-9.e+-]+)") as info:
        make_bspline_solid(s, base, 0.01 if not with_check else 1e6, check=check(20.0))
    import re

    advised = float(re.search(r"choose a tolerance of at least ([0-9.e+-]+)", str(info.value)).group(1))
    solid = make_bspline_solid(s, base, advised if not with_check else 1e6, check=check(advised))
    assert BRepCheck_Analyzer(solid).IsValid()
    if with_check:
        assert solid.data_deviation[1] <= advised
    else:
        assert solid.deviation <= advised


def test_scattered_points_make_a_part_too():
    rng = np.random.default_rng(3)
    xp, yp = rng.uniform(0, 10, (2, 6000))
    zp = np.sin(xp / 2) * np.cos(yp / 3) * 5 + 10
    solid = make_part(xp, yp, zp, base=0.0, scattered=True, tolerance="1%")
    assert BRepCheck_Analyzer(solid).IsValid()
    assert solid.plan.report.rms <= FIT_SHARE * solid.plan.tolerance
    assert solid.plan.footprint[0] is xp


def test_grid_words_and_cells():
    x = np.linspace(0, 4, 41)
    y = np.linspace(0, 3, 31)
    z = np.sin(x)[:, None] * np.cos(y)[None, :]
    assert plan_grid_part(x, y, z, grid=(10, 8)).spline.cells == (10, 8)
    refined = plan_grid_part(x, y, z, grid=("x", 2), smoothing=1e-3)
    assert refined.spline.cells == (80, 60) and refined.grid == "refined"
    for bad, match in (
        ("coarse", r"unknown `grid` 'coarse'"),
        ((1, 5), r"two integers >= 2"),
        (("x", 0), r"\('x', r\) with r >= 1"),
    ):
        with pytest.raises(ValueError, match=match):
            plan_grid_part(x, y, z, grid=bad)
    assert isinstance(plan_grid_part(x, y, z, grid="data").spline, TriSpline)
