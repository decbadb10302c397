"""Tests of trispline_cad.brep.bspline: the single B-spline face within a tolerance."""

from __future__ import annotations

import math
import pathlib
import subprocess
import sys

import numpy as np
import pytest
from OCP.BRep import BRep_Tool
from OCP.BRepCheck import BRepCheck_Analyzer
from OCP.Geom import Geom_BSplineSurface
from trispline_cad.brep import bspline, make_bspline_face, make_bspline_solid

from .conftest import area, edge_faces, faces_of, volume


@pytest.mark.parametrize("bad", [0.0, -1e-3, math.nan, math.inf])
def test_tolerance_must_be_positive_and_finite(small_spline, bad):
    with pytest.raises(ValueError, match="`tolerance` must be"):
        make_bspline_face(small_spline, bad)
    with pytest.raises(ValueError, match="`tolerance` must be"):
        make_bspline_solid(small_spline, -5.0, bad)


def test_tolerance_must_be_a_number(small_spline):
    with pytest.raises(TypeError, match="`tolerance` must be a real number, got str"):
        make_bspline_face(small_spline, "1e-3")


def occ_deviation(face, spline, per_cell: int = 32) -> float:
    """max |B - S| measured here, independently, on OCC's own surface evaluation."""
    surface = BRep_Tool.Surface_s(face)
    t = np.linspace(0, 1, per_cell + 1)
    xs = np.unique((spline.x[:-1, None] + np.diff(spline.x)[:, None] * t).ravel())
    ys = np.unique((spline.y[:-1, None] + np.diff(spline.y)[:, None] * t).ravel())
    X, Y = (a.ravel() for a in np.meshgrid(xs, ys, indexing="ij"))
    pts = np.array([(p.X(), p.Y(), p.Z()) for p in map(surface.Value, X.tolist(), Y.tolist())])
    np.testing.assert_allclose(pts[:, :2], np.stack([X, Y], axis=1), atol=1e-12)  # (u, v) = (x, y)
    return float(np.abs(pts[:, 2] - spline(X, Y)).max())


@pytest.mark.parametrize("tolerance", [1e-2, 1e-3])
def test_bspline_face_deviation_is_honest(make_spline, tolerance):
    s = make_spline(6, 5, 4)
    face = make_bspline_face(s, tolerance)
    deviation = face.deviation
    assert isinstance(deviation, float)
    assert BRepCheck_Analyzer(face).IsValid()
    surface = BRep_Tool.Surface_s(face)
    assert isinstance(surface, Geom_BSplineSurface)
    assert 0 < deviation <= tolerance
    # the module samples 8 r points per cell side (r = refinement, poles = m r + 1); sample twice as densely
    r = max((surface.NbUPoles() - 1) // 6, (surface.NbVPoles() - 1) // 5)
    measured = occ_deviation(face, s, per_cell=16 * r)
    assert measured <= tolerance
    assert measured <= 1.05 * deviation  # the reported number is a faithful measurement ...
    assert measured >= 0.95 * deviation  # ... and not a loose bound


def test_bspline_refines_for_a_smaller_tolerance(make_spline):
    s = make_spline(4, 4, 6)
    coarse = BRep_Tool.Surface_s(make_bspline_face(s, 1e-2))
    fine_face = make_bspline_face(s, 1e-5)
    deviation = fine_face.deviation
    fine = BRep_Tool.Surface_s(fine_face)
    assert deviation <= 1e-5
    assert fine.NbUPoles() > coarse.NbUPoles() and fine.NbVPoles() > coarse.NbVPoles()


def test_bspline_unreachable_tolerance_is_refused(small_spline, monkeypatch):
    monkeypatch.setattr(bspline, "MAX_BSPLINE_POLES", 2_000)
    with pytest.raises(
        ValueError,
        match=r"`tolerance` = 1e-12 cannot be reached.*choose a tolerance of at least "
        r"(\S+), the exact mode, or a mesh",
    ) as info:
        make_bspline_face(small_spline, 1e-12)
    advised = float(info.value.args[0].split("choose a tolerance of at least ")[1].split(",")[0])
    face = make_bspline_face(small_spline, advised)  # the advice works
    assert face.deviation <= advised


def test_bspline_refusal_does_not_advise_an_exact_mode_that_refuses_the_grid():
    from trispline_cad.brep import exact

    assert bspline._exact_advice(10, 10) == ", the exact mode"
    assert bspline._exact_advice(400, 400) == ""  # 320 000 faces > MAX_EXACT_FACES
    assert 2 * 400 * 400 > exact.MAX_EXACT_FACES


def bspline_faces(shape) -> list:
    return [f for f in faces_of(shape) if isinstance(BRep_Tool.Surface_s(f), Geom_BSplineSurface)]


def test_bspline_solid_is_valid_closed(make_spline):
    s = make_spline(5, 4, 8)
    base = float(s.z.min()) - 0.5
    solid = make_bspline_solid(s, base, 1e-4)
    deviation = solid.deviation
    assert BRepCheck_Analyzer(solid).IsValid()
    tops = bspline_faces(solid)
    assert len(faces_of(solid)) == len(tops) + 5 and len(tops) > 1  # 25 × 20 knot spans: cut into faces
    for f in tops:
        surface = BRep_Tool.Surface_s(f)
        assert max(surface.NbUKnots(), surface.NbVKnots()) - 1 <= bspline.SPANS_PER_FACE
    assert all(len(f) == 2 for _, f in edge_faces(solid))
    assert volume(solid) == pytest.approx(s.integral() - base * area(s), abs=deviation * area(s) * 1.01)


def test_bspline_solid_of_few_spans_is_one_face(make_spline):
    """A small smooth grid keeps the single face (and the same deviation as make_bspline_face)."""
    s = make_spline(6, 5, 4)
    face = make_bspline_face(s, 1e-2)
    face_deviation = face.deviation
    solid = make_bspline_solid(s, float(s.z.min()) - 0.5, 1e-2)
    deviation = solid.deviation
    assert len(faces_of(solid)) == 6 and len(bspline_faces(solid)) == 1
    assert deviation == face_deviation


def test_bspline_solid_and_face_are_the_same_surface(make_spline):
    """Cutting into faces changes neither the surface nor its certified deviation."""
    s = make_spline(5, 4, 8)
    face = make_bspline_face(s, 1e-4)
    face_deviation = face.deviation
    solid = make_bspline_solid(s, float(s.z.min()) - 0.5, 1e-4)
    deviation = solid.deviation
    assert deviation == pytest.approx(face_deviation, rel=0.05)  # the same lattice; OCC's samples differ
    whole = BRep_Tool.Surface_s(face)
    rng = np.random.default_rng(1)
    for f in bspline_faces(solid):
        surface = BRep_Tool.Surface_s(f)
        u0, u1, v0, v1 = surface.Bounds()
        for u, v in zip(rng.uniform(u0, u1, 20).tolist(), rng.uniform(v0, v1, 20).tolist()):
            assert surface.Value(u, v).Distance(whole.Value(u, v)) < 1e-12


def test_bspline_solid_base_checks(make_spline):
    s = make_spline(4, 4, 9, kind="bowl")
    with pytest.raises(ValueError, match="must lie below the surface minimum"):
        make_bspline_solid(s, 1e-6)


def test_bspline_tolerance_far_out_of_reach_is_refused_after_the_finest_pass_only(small_spline, monkeypatch):
    """The decay of the first pass says the finest refinement cannot reach the tolerance: it goes
    there at once (no passes in between) and names the deviation measured there, which works."""
    monkeypatch.setattr(bspline, "MAX_BSPLINE_POLES", 2_000)
    passes = []
    fit = bspline._fit
    monkeypatch.setattr(bspline, "_fit", lambda s, rx, ry: passes.append((rx, ry)) or fit(s, rx, ry))
    with pytest.raises(
        ValueError,
        match=r"`tolerance` = 1e-09 cannot be reached.*the finest refinement that fits "
        r"\(9×9 per cell\) deviates by .*choose a tolerance of at least",
    ) as info:
        make_bspline_face(small_spline, 1e-9)
    assert passes == [(1, 1), (9, 9)]
    best = float(info.value.args[0].split("choose a tolerance of at least ")[1].split(",")[0])
    assert 1e-9 < best < 1e-3
    assert make_bspline_face(small_spline, best).deviation <= best


def test_bspline_tolerance_below_rounding_is_refused_at_once():
    """1e-300 once iterated a refinement factor of about 1e149 in Python (a hang): run it in a child."""
    code = (
        "import sys; sys.path.insert(0, 'tests/cad')\n"
        "from conftest import build_spline\n"
        "from trispline_cad.brep import make_bspline_face\n"
        "try:\n"
        "    make_bspline_face(build_spline(4, 5, seed=0), 1e-300)\n"
        "except ValueError as e:\n"
        "    print(e)\n"
    )
    root = pathlib.Path(__file__).resolve().parents[3]
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, cwd=root)
    assert out.returncode == 0, out.stderr[-2000:]
    assert "`tolerance` = 1e-300 cannot be reached" in out.stdout
    best = float(out.stdout.split("choose a tolerance of at least ")[1].split(",")[0])
    assert 1e-300 < best < 1e-3


def test_bspline_solid_deviation_is_honest_on_its_faces(make_spline):
    """The solid's reported deviation, measured again here on OCC's evaluation of every cut face."""
    s = make_spline(6, 5, 4)
    tolerance = 1e-4
    solid = make_bspline_solid(s, float(s.z.min()) - 0.5, tolerance)
    deviation = solid.deviation
    tops = bspline_faces(solid)
    assert len(tops) > 1 and 0 < deviation <= tolerance
    t = np.linspace(0, 1, 65)
    xs = np.unique((s.x[:-1, None] + np.diff(s.x)[:, None] * t).ravel())
    ys = np.unique((s.y[:-1, None] + np.diff(s.y)[:, None] * t).ravel())
    worst, covered = 0.0, 0
    for f in tops:
        surface = BRep_Tool.Surface_s(f)
        u0, u1, v0, v1 = surface.Bounds()
        X, Y = np.meshgrid(xs[(xs >= u0) & (xs <= u1)], ys[(ys >= v0) & (ys <= v1)], indexing="ij")
        z = np.array([surface.Value(u, v).Z() for u, v in zip(X.ravel().tolist(), Y.ravel().tolist())])
        worst = max(worst, float(np.abs(z - s(X.ravel(), Y.ravel())).max()))
        covered += X.size
    assert covered >= xs.size * ys.size
    assert 0.95 * deviation <= worst <= tolerance
