"""Hollowing trispline parts from CadQuery and build123d (issue 24, item 3).

CadQuery's own ``faces("<Z").shell(-2)`` on the exact dome trimmed by an elliptic
cylinder returns a solid BRepCheck rejects (measured here: ``benchmarks/bench_shell.py``,
``docs/shell_offset.md``).  ``Workplane.trishell`` and ``build123d_trishell`` build the
cavity from the spline's offset instead; ``check_solid(..., shelled_from=part)`` catches
the framework's result and names the plugin's method, and following that advice gives a
valid hollow solid.  Expected volumes come from an independent midpoint quadrature of
the offset surface (:func:`~trispline_cad.brep.thicken.offset_heights`).
"""

from __future__ import annotations

import numpy as np
import pytest

cq = pytest.importorskip("cadquery")

import trispline_cad  # noqa: E402  (registers Workplane.trispline / trishell)
from OCP.BRepCheck import BRepCheck_Analyzer  # noqa: E402
from trispline_cad.brep.thicken import offset_heights  # noqa: E402
from trispline_cad.files import export, read_step  # noqa: E402

from trispline_core import TriSpline  # noqa: E402

BASE, T, A, B = -2.0, 2.0, 30.0, 20.0


@pytest.fixture(scope="module")
def dome() -> TriSpline:
    x, y = np.linspace(-50, 50, 21), np.linspace(-30, 30, 21)
    return TriSpline(x, y, 8 * np.exp(-(x[:, None] ** 2 + y[None, :] ** 2) / 400))


def _ellipse(z0=BASE - 10):
    return cq.Workplane("XY").workplane(offset=z0).ellipse(A, B).extrude(200)


def _inside_ellipse(X, Y, t=T):
    from scipy.spatial import cKDTree

    rim = np.linspace(0, 2 * np.pi, 40001)
    d, _ = cKDTree(np.stack([A * np.cos(rim), B * np.sin(rim)], axis=-1)).query(
        np.stack([X.ravel(), Y.ravel()], axis=-1)
    )
    return ((X / A) ** 2 + (Y / B) ** 2 < 1) & (d.reshape(X.shape) >= t)


def cavity_volume(spline, inside, floor, nx=1000, ny=600):
    """∫∫ max(g − floor, 0) over the points where ``inside`` (midpoint rule), g the offset surface at T."""
    x0, x1, y0, y1 = spline.bounds
    gx, gy = np.linspace(x0, x1, nx + 1), np.linspace(y0, y1, ny + 1)
    X, Y = np.meshgrid((gx[1:] + gx[:-1]) / 2, (gy[1:] + gy[:-1]) / 2, indexing="ij")
    keep = inside(X, Y)
    height = np.maximum(offset_heights(spline, T, X[keep], Y[keep]) - floor, 0.0)  # no cavity where g < floor
    return float(height.sum()) * (gx[1] - gx[0]) * (gy[1] - gy[0])


def _rectangle(spline):
    x0, x1, y0, y1 = spline.bounds
    return lambda X, Y: (X > x0 + T) & (X < x1 - T) & (Y > y0 + T) & (Y < y1 - T)


def assert_survives_step(shape, path):
    export(shape, path)
    back = read_step(path)
    assert BRepCheck_Analyzer(back).IsValid()
    return back


@pytest.fixture(scope="module")
def trimmed(dome):
    return cq.Workplane().trispline(dome, base=BASE, surface="exact").intersect(_ellipse())


@pytest.fixture(scope="module")
def trimmed_hollow(trimmed):
    return trimmed.faces("<Z").trishell(-T)


# ---------------------------------------------------------------------------- CadQuery
def test_trishell_is_registered():
    assert cq.Workplane.trishell is trispline_cad.adapters.cadquery.trishell


def test_trishell_of_the_trimmed_exact_dome_is_hollow_valid_and_survives_step(dome, trimmed, trimmed_hollow, tmp_path):
    hollow = trimmed_hollow.val()
    assert isinstance(hollow, cq.Solid) and hollow.isValid()
    expected = trimmed.val().Volume() - cavity_volume(dome, _inside_ellipse, BASE)
    assert hollow.Volume() == pytest.approx(expected, rel=2e-4)  # measured 4e-5
    assert hollow.Volume() < 0.5 * trimmed.val().Volume()
    back = assert_survives_step(hollow.wrapped, tmp_path / "hollow.step")
    assert trispline_cad.hollow.__module__ == "trispline_cad.brep.hollow"
    from trispline_cad.brep.hollow import _volume

    assert _volume(back) == pytest.approx(hollow.Volume(), rel=1e-6)
    trispline_cad.check_solid(hollow, "trishell", shelled_from=trimmed, thickness=T)


def test_trishell_of_the_untrimmed_dome_on_a_moved_workplane(dome, tmp_path):
    part = cq.Workplane().workplane(offset=5).center(3, -4).trispline(dome, base=BASE, surface="bspline")
    hollow = part.faces("<Z").trishell(-T).val()
    assert hollow.isValid()
    expected = part.val().Volume() - cavity_volume(dome, _rectangle(dome), BASE)
    assert hollow.Volume() == pytest.approx(expected, rel=2e-4)
    bb, ref = hollow.BoundingBox(), part.val().BoundingBox()
    assert (bb.xmin, bb.ymin, bb.zmin) == pytest.approx((ref.xmin, ref.ymin, ref.zmin), abs=1e-6)
    assert_survives_step(hollow.wrapped, tmp_path / "moved.step")


def test_trishell_without_an_opening_leaves_a_closed_cavity(dome, trimmed):
    hollow = trimmed.trishell(-T).val()
    assert hollow.isValid() and len(hollow.Shells()) == 2
    expected = trimmed.val().Volume() - cavity_volume(dome, _inside_ellipse, BASE + T)
    assert hollow.Volume() == pytest.approx(expected, rel=2e-4)


def test_trishell_refuses_what_it_cannot_do(dome, trimmed):
    with pytest.raises(ValueError, match=r"outward shells are not supported.*trishell\(-2.0\)"):
        trimmed.faces("<Z").trishell(2.0)
    with pytest.raises(ValueError, match="no solid made by Workplane.trispline"):
        cq.Workplane().box(10, 10, 10).faces("<Z").trishell(-1)
    with pytest.raises(ValueError, match="opens only the part's flat bottom"):
        trimmed.faces(">Y").trishell(-T)
    sphere = cq.Workplane().sphere(25)
    with pytest.raises(ValueError, match="not the trispline solid trimmed by the vertical prism"):
        cq.Workplane().trispline(dome, base=BASE, surface="bspline").intersect(sphere).faces("<Z").trishell(-T)


# ---------------------------------------------------------------------------- the framework's own call
def test_check_solid_catches_cadquerys_shell_and_its_advice_works(dome, trimmed, trimmed_hollow):
    try:
        shelled = trimmed.faces("<Z").shell(-T)
    except Exception:  # OCC may also refuse outright: nothing to export then
        pytest.skip("CadQuery's shell raised on this OCC build")
    with pytest.raises(ValueError) as caught:
        trispline_cad.check_solid(shelled, "shell(-2)", shelled_from=trimmed, thickness=T)
    message = str(caught.value)
    assert "trishell(-t)" in message and "build123d_trishell" in message
    # following the advice (trishell on the same chain) gives a valid hollow solid that passes the same check
    fixed = trimmed.faces("<Z").trishell(-T)
    assert fixed.val().Volume() == pytest.approx(trimmed_hollow.val().Volume(), rel=1e-9)
    trispline_cad.check_solid(fixed, "trishell(-2)", shelled_from=trimmed, thickness=T)


def test_the_frameworks_own_shell_of_cell_faces_passes_the_check(dome, trimmed_hollow):
    """The advice's other branch: the same trimmed dome built with one face per cell (faces='cell');
    CadQuery's own shell of it is valid, hollow, survives STEP and has the plugin's volume (the triangle
    faces' shell is invalid: the test above)."""
    assert "faces='cell'" in trispline_cad.brep._validation.SHELL_ADVICE
    part = cq.Workplane().trispline(dome, base=BASE, surface="exact", faces="cell").intersect(_ellipse())
    shelled = part.faces("<Z").shell(-T)
    trispline_cad.check_solid(shelled, "shell(-2)", shelled_from=part, thickness=T)
    assert shelled.val().Volume() == pytest.approx(trimmed_hollow.val().Volume(), rel=2e-4)


def test_check_solid_finds_a_missing_cavity_and_a_bad_step_volume(trimmed):
    # the part itself as the "shell": valid, but nothing was removed
    with pytest.raises(ValueError, match=r"not hollow: .* 1\.000 of the original.*trishell"):
        trispline_cad.check_solid(trimmed, "shell", shelled_from=trimmed)
    box = cq.Workplane().box(10, 10, 10)
    thin = box.faces(">Z").shell(-1)
    trispline_cad.check_solid(thin, "box shell", shelled_from=box, thickness=1)  # a correct shell passes
    with pytest.raises(ValueError, match="exceeds 1.25 × area × thickness"):
        trispline_cad.check_solid(thin, "box shell", shelled_from=box, thickness=0.1)
    assert trispline_cad.check_solid(box, "box", step=True) is not None


# ---------------------------------------------------------------------------- build123d
def test_build123d_trishell_matches_and_is_valid(dome, trimmed_hollow, tmp_path):
    bd = pytest.importorskip("build123d")
    from trispline_cad import TriSplineSolid, build123d_trishell

    ts = TriSplineSolid(dome, base=BASE, surface="exact")
    part = ts & bd.Pos(0, 0, BASE - 10) * bd.extrude(bd.Ellipse(A, B), 200)
    hollow = build123d_trishell(part, -T, part.faces().sort_by(bd.Axis.Z)[0], spline=ts.spline, base=ts.base)
    assert isinstance(hollow, bd.Solid) and hollow.is_valid
    assert hollow.volume == pytest.approx(trimmed_hollow.val().Volume(), rel=1e-5)
    assert_survives_step(hollow.wrapped, tmp_path / "b123d.step")
    closed = build123d_trishell(ts, -T)  # a TriSplineSolid carries its spline and base
    expected = ts.volume - cavity_volume(dome, _rectangle(dome), BASE + T)
    assert closed.volume == pytest.approx(expected, rel=2e-4)
    with pytest.raises(TypeError, match="needs the `spline` and `base`"):
        build123d_trishell(part, -T)
    with pytest.raises(ValueError, match="outward shells are not supported"):
        build123d_trishell(ts, T)


# ---------------------------------------------------------------------------- a circular outline
def test_the_inset_of_a_circular_footprint_stays_a_circle_with_its_exact_area():
    """The 2-D inset of a disc is a circle; converting it to a rational B-spline (as offset curves of other
    outlines must be, for STEP) made OCC's GProp miss its area by 0.16 % and trishell refuse a right result."""
    from OCP.BRepGProp import BRepGProp
    from OCP.GProp import GProp_GProps
    from trispline_cad.brep.hollow import _inset

    disc = cq.Workplane().circle(25.0).extrude(1.0).faces("<Z").val().wrapped
    props = GProp_GProps()
    BRepGProp.SurfaceProperties_s(_inset(disc, 1.5), props)
    assert abs(props.Mass()) == pytest.approx(np.pi * 23.5**2, rel=1e-9)


@pytest.mark.slow
def test_trishell_of_the_circle_trimmed_dem_plaque(tmp_path):
    """The packaged DEM plaque cut by a cylinder of radius 25 (docs/shell_offset.md's `dem` part): trishell
    used to refuse it (its volume check saw the inset circle's B-spline area); now it is valid, hollow, has
    the quadrature's volume (to the midpoint rule's error at the circular rim, ~3e-4) and passes check_solid."""
    import pathlib

    data = np.load(pathlib.Path(trispline_cad.__file__).parent / "data" / "demo_grid.npz")
    dem = TriSpline(data["x"], data["y"], data["z"])
    base, t, cx, cy, r = 3.0, 1.5, 50.0, 30.0, 25.0
    tool = cq.Workplane().workplane(offset=base - 10).center(cx, cy).circle(r).extrude(200)
    part = cq.Workplane().trispline(dem, base=base, surface="exact").intersect(tool)
    hollow = part.faces("<Z").trishell(-t)
    solid = hollow.val()
    assert solid.isValid()
    x0, x1, y0, y1 = dem.bounds
    gx, gy = np.linspace(x0, x1, 2001), np.linspace(y0, y1, 1201)
    X, Y = np.meshgrid((gx[1:] + gx[:-1]) / 2, (gy[1:] + gy[:-1]) / 2, indexing="ij")
    keep = np.hypot(X - cx, Y - cy) < r - t
    cavity = float(np.maximum(offset_heights(dem, t, X[keep], Y[keep]) - base, 0.0).sum()) * (gx[1] - gx[0]) ** 2
    assert solid.Volume() == pytest.approx(part.val().Volume() - cavity, rel=5e-4)  # measured 2.4e-4
    trispline_cad.check_solid(hollow, "trishell(-1.5)", shelled_from=part, thickness=t)
    assert_survives_step(solid.wrapped, tmp_path / "plaque.step")
