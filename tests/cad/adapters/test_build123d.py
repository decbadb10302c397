"""build123d adapter: TriSplineSolid in builder and algebra mode, build123d_trispline_surface, build123d_trisurface."""

import pytest

bd = pytest.importorskip("build123d")

from build123d import Align, Box, BuildPart, Locations, Mode, Pos  # noqa: E402
from trispline_cad.adapters.build123d import TriSplineSolid, build123d_trispline_surface  # noqa: E402

from trispline_core import TriSpline  # noqa: E402

from ..conftest import cap_volume, dome_grid  # noqa: E402


def one_valid_solid(part):
    solids = part.solids()
    assert len(solids) == 1
    assert solids[0].is_valid
    return solids[0]


def test_builder_mode_on_a_box():
    x, y, z = dome_grid()
    s = TriSpline(x, y, z)
    with BuildPart() as bp:
        Box(20, 20, 5, align=(Align.CENTER, Align.CENTER, Align.MAX))  # top face at z = 0
        obj = TriSplineSolid(x, y, z, base=0)
    solid = one_valid_solid(bp.part)
    assert solid.volume == pytest.approx(2000 + cap_volume(s, 0), rel=1e-6)
    assert obj.spline.cells == (4, 5) and obj.surface == "exact" and obj.deviation is None


def test_builder_locations_place_copies():
    x, y, z = dome_grid(3, 3, half=4.0, seed=1)
    s = TriSpline(x, y, z)
    with BuildPart() as bp:
        Box(40, 20, 2, align=(Align.CENTER, Align.CENTER, Align.MAX))
        with Locations((-10, 0, 0), (10, 0, 0)):
            TriSplineSolid(s, base=0)
    solid = one_valid_solid(bp.part)
    assert solid.volume == pytest.approx(40 * 20 * 2 + 2 * cap_volume(s, 0), rel=1e-6)
    bb = solid.bounding_box()
    assert (bb.min.X, bb.max.X) == pytest.approx((-20, 20), abs=1e-6)


def test_algebra_mode():
    x, y, z = dome_grid(seed=2)
    s = TriSpline(x, y, z)
    part = Box(20, 20, 5) + Pos(0, 0, 2.5) * TriSplineSolid(s, base=0)
    solid = one_valid_solid(part)
    assert solid.volume == pytest.approx(2000 + cap_volume(s, 0), rel=1e-6)


def test_subtract_dome_pocket_from_below():
    x, y, z = dome_grid(4, 4, half=5.0, seed=3, top=3.0)  # 0 < S <= 3, footprint [-5, 5]²
    s = TriSpline(x, y, z)
    with BuildPart() as bp:
        Box(20, 20, 10, align=(Align.CENTER, Align.CENTER, Align.MIN))  # z in [0, 10]
        TriSplineSolid(s, base=-1, mode=Mode.SUBTRACT)
    solid = one_valid_solid(bp.part)
    assert 4000 - solid.volume == pytest.approx(cap_volume(s, 0), rel=1e-6)


def test_rotated_dome_pocket_in_algebra_mode():
    x, y, z = dome_grid(4, 3, half=5.0, seed=4, top=3.0)
    s = TriSpline(x, y, z)
    block = Box(20, 20, 10, align=(Align.CENTER, Align.CENTER, Align.MAX))  # z in [-10, 0]
    # upside down: the spline becomes the floor of the pocket, z = -S(x, -y) <= 0
    tool = TriSplineSolid(s, base=-2, rotation=(180, 0, 0))
    bb = tool.bounding_box()
    assert bb.max.Z == pytest.approx(2, abs=1e-6)
    solid = one_valid_solid(block - tool)
    assert 4000 - solid.volume == pytest.approx(cap_volume(s, 0), rel=1e-6)


def test_align_none_keeps_grid_coordinates_and_align_moves():
    x, y, z = dome_grid(3, 3, half=2.0, seed=5)
    x = x + 7.0
    kept = TriSplineSolid(x, y, z, base=-1).bounding_box()
    assert (kept.min.X, kept.min.Y, kept.min.Z) == pytest.approx((5, -2, -1), abs=1e-6)
    low = TriSplineSolid(x, y, z, base=-1, align=Align.MIN).bounding_box()
    assert (low.min.X, low.min.Y, low.min.Z) == pytest.approx((0, 0, 0), abs=1e-6)
    mid = TriSplineSolid(x, y, z, base=-1, align=(Align.CENTER, Align.CENTER, Align.MIN))
    c = mid.bounding_box().center()
    assert (c.X, c.Y) == pytest.approx((0, 0), abs=1e-6)


def test_bspline_surface_option():
    x, y, z = dome_grid(4, 4, seed=6)
    s = TriSpline(x, y, z)
    obj = TriSplineSolid(s, base=0, surface="bspline", tolerance=1e-3)
    assert obj.surface == "bspline" and 0 <= obj.deviation <= 1e-3
    solid = one_valid_solid(obj)
    assert abs(solid.volume - cap_volume(s, 0)) <= 1e-3 * 400 * 1.01


def test_build123d_trispline_surface_is_a_shell_either_way():
    x, y, z = dome_grid(3, 4, seed=7)
    shell = build123d_trispline_surface(x, y, z)
    assert isinstance(shell, bd.Shell) and len(shell.faces()) == 2 * 3 * 4 and shell.is_valid
    assert shell.deviation is None  # exact faces
    s = TriSpline(x, y, z)
    few = build123d_trispline_surface(s, surface="bspline", tolerance=1e-3)
    assert isinstance(few, bd.Shell) and len(few.faces()) == 1  # few knot spans: a shell of one face
    assert 0 < few.deviation <= 1e-3
    assert few.area == pytest.approx(shell.area, rel=1e-3)


def test_bad_inputs():
    x, y, z = dome_grid(3, 3)
    s = TriSpline(x, y, z)
    with pytest.raises(ValueError, match=r"unknown `surface` 'mesh'; choose one of 'auto', 'exact', 'bspline'"):
        TriSplineSolid(s, base=0, surface="mesh")
    with pytest.raises(TypeError, match="`mode` must be a build123d Mode"):
        TriSplineSolid(s, base=0, mode="exact")
    with pytest.raises(TypeError, match="build123d_trispline_surface has no option `mode`"):
        build123d_trispline_surface(s, mode="exact")
    with pytest.raises(TypeError, match="base"):
        TriSplineSolid(s)  # base is required
    with pytest.raises(TypeError, match="`base` is required"):
        TriSplineSolid(s, base=None)
    with pytest.raises(ValueError, match="base"):
        TriSplineSolid(s, base=100.0)  # above the surface
    with pytest.raises(TypeError, match="`y` must not be given"):
        TriSplineSolid(s, y, base=0)
    with pytest.raises(ValueError, match="`tolerance` must be a positive finite number, got 0.0"):
        TriSplineSolid(s, base=0, surface="bspline", tolerance=0.0)
    with pytest.raises(ValueError, match="`tolerance` must be a positive finite number, got inf"):
        build123d_trispline_surface(s, tolerance=float("inf"))
    with pytest.raises(TypeError, match="`z` missing"):
        build123d_trispline_surface(x, y)
    with pytest.raises(ValueError, match=r"unknown `surface` 'exactly'"):
        build123d_trispline_surface(s, surface="exactly")
    with pytest.raises(ValueError, match="`z` must have shape"):
        build123d_trispline_surface(x, y, z[:, :-1])


def test_trisurface_is_a_shell_that_thickens_and_a_closed_torus_is_a_solid():
    import numpy as np
    from build123d import Shell, Solid, thicken
    from trispline_cad import build123d_trisurface

    a, b = np.meshgrid(np.linspace(0, np.pi / 2, 7), np.linspace(0, np.pi / 2, 6), indexing="ij")
    sheet = np.stack([(3 + np.cos(b)) * np.cos(a), (3 + np.cos(b)) * np.sin(a), np.sin(b)], axis=-1)
    shell = build123d_trisurface(sheet)
    assert isinstance(shell, Shell) and shell.is_valid and len(shell.faces()) == 2 * 6 * 5
    wall = thicken(shell.faces()[0], 0.1)
    assert wall.is_valid and wall.volume > 0
    a, b = np.meshgrid(np.linspace(0, 2 * np.pi, 13), np.linspace(0, 2 * np.pi, 9), indexing="ij")
    torus = np.stack([(3 + np.cos(b)) * np.cos(a), (3 + np.cos(b)) * np.sin(a), np.sin(b)], axis=-1)
    torus[-1], torus[:, -1] = torus[0], torus[:, 0]
    solid = build123d_trisurface(torus, periodic=(True, True))  # evenly spaced parameters: through the points
    assert isinstance(solid, Solid) and solid.is_valid
    verts = np.array([tuple(v) for v in solid.vertices()])
    assert np.linalg.norm(torus.reshape(-1, 1, 3) - verts[None], axis=-1).min(axis=1).max() < 1e-9
    assert abs(solid.volume - 2 * np.pi**2 * 3) < 0.05 * solid.volume
    cells = build123d_trisurface(torus, periodic=(True, True), faces="cell")
    assert isinstance(cells, Solid) and cells.is_valid and len(cells.faces()) == 12 * 8
    assert cells.volume == pytest.approx(solid.volume, rel=1e-6)


def test_faces_per_cell_through_the_builder_and_the_surface():
    """faces='cell': half the exact faces, the same solid (volume) and the same surface."""
    x, y, z = dome_grid()
    s = TriSpline(x, y, z)
    with BuildPart() as bp:
        Box(20, 20, 5, align=(Align.CENTER, Align.CENTER, Align.MAX))
        obj = TriSplineSolid(x, y, z, base=0, faces="cell")
    solid = one_valid_solid(bp.part)
    assert solid.volume == pytest.approx(2000 + cap_volume(s, 0), rel=1e-6)
    assert obj.surface == "exact"
    shell = build123d_trispline_surface(s, surface="exact", faces="cell")
    assert len(shell.faces()) == 4 * 5 and shell.is_valid
