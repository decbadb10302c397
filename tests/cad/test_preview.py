"""Tests of trispline_cad.preview: pictures, zebra stripes, curvature and the C⁰ twin."""

from __future__ import annotations

import numpy as np
import pytest
from trispline_cad.preview import STYLES, C0Twin, c0_twin, curvature, render, zebra_image

from trispline_core import TriSpline

PIL_Image = pytest.importorskip("PIL.Image")


def bump(x, y):
    return 0.6 * np.exp(-((x - 1.0) ** 2 + (y - 0.7) ** 2) / 0.2)


@pytest.fixture(scope="module")
def spline():
    x = np.linspace(0.0, 2.0, 7)
    y = np.array([0.0, 0.2, 0.5, 0.7, 1.0, 1.4])  # nonuniform on purpose
    return TriSpline(x, y, bump(x[:, None], y[None, :]))


def _pixels(path):
    with PIL_Image.open(path) as im:
        assert im.format == "PNG"
        return im.size, np.asarray(im.convert("RGB"), dtype=float)


# --------------------------------------------------------------------------- pictures


@pytest.mark.parametrize("style", STYLES)
def test_every_style_writes_a_png_of_the_requested_size(tmp_path, spline, style):
    path = tmp_path / f"{style}.png"
    fig = render(spline, path, style=style, size=(321, 243), dpi=80, samples=4)
    assert fig.get_size_inches() * fig.dpi == pytest.approx((321, 243))
    size, rgb = _pixels(path)
    assert size == (321, 243)
    assert rgb.std() > 20.0  # not a blank canvas
    colours = np.unique(rgb.reshape(-1, 3).astype(np.uint8), axis=0)
    assert len(colours) > 8
    assert [p.name for p in tmp_path.iterdir()] == [f"{style}.png"]  # no temporary left over


def test_render_without_path_writes_nothing_and_accepts_options(tmp_path, spline, monkeypatch):
    monkeypatch.chdir(tmp_path)
    fig = render(spline, style="shaded", size=(200, 150), samples=2, view=(50, 20), title="demo", show_grid=False)
    assert fig.axes and list(tmp_path.iterdir()) == []
    assert fig.get_suptitle() == "demo"


def test_render_overwrites_an_existing_file(tmp_path, spline):
    path = tmp_path / "p.png"
    path.write_bytes(b"old")
    render(spline, str(path), style="contours", size=(120, 90), samples=2)
    assert _pixels(path)[0] == (120, 90)


def test_render_accepts_any_object_with_the_interface(tmp_path, spline):
    path = tmp_path / "twin.png"
    render(c0_twin(spline), path, style="curvature", size=(300, 200), samples=3)
    assert _pixels(path)[0] == (300, 200)


@pytest.mark.parametrize("style", STYLES)
def test_flat_and_long_grids_render(style):
    flat = TriSpline([0.0, 1.0, 2.0], [0.0, 1.0], np.full((3, 2), 0.25))
    long = np.linspace(0.0, 50.0, 201)  # 200 cells: no grid lines, uniform sampling
    wavy = TriSpline(long, [0.0, 0.5, 1.0], np.sin(long)[:, None] * np.ones(3))
    for surface in (flat, wavy):
        fig = render(surface, style=style, size=(320, 200))
        fig.canvas.draw()
        assert np.asarray(fig.canvas.buffer_rgba()).shape == (200, 320, 4)


# --------------------------------------------------------------------------- failures


@pytest.mark.parametrize("style", ["Shaded", "zebras", "", 3])
def test_unknown_style_lists_the_styles(spline, style):
    with pytest.raises(ValueError, match="unknown `style`.*shaded, zebra, curvature, contours"):
        render(spline, style=style)


@pytest.mark.parametrize(
    "size", [(0, 100), (100,), (100, 100, 3), (10.5, 100), "800x600", (True, 100), (100, 10**5), None]
)
def test_bad_size(spline, size):
    with pytest.raises(ValueError, match="`size`"):
        render(spline, size=size)


@pytest.mark.parametrize("dpi", [0, -3, "100", True, 1e9])
def test_bad_dpi(spline, dpi):
    with pytest.raises(ValueError, match="`dpi`"):
        render(spline, dpi=dpi)


def test_bad_paths(tmp_path, spline):
    with pytest.raises(ValueError, match="does not exist"):
        render(spline, tmp_path / "missing" / "p.png")
    with pytest.raises(ValueError, match=r"\.png"):
        render(spline, tmp_path / "p.jpg")
    (tmp_path / "d.png").mkdir()
    with pytest.raises(ValueError, match="is a directory"):
        render(spline, tmp_path / "d.png")
    with pytest.raises(TypeError, match="`path`"):
        render(spline, 42)
    assert not (tmp_path / "missing").exists() and not (tmp_path / "p.jpg").exists()


@pytest.mark.parametrize(
    "kwargs, error, match",
    [
        (dict(samples=0), ValueError, "`samples`"),
        (dict(samples=2.5), TypeError, "`samples`"),
        (dict(view=(30,)), ValueError, "`view`"),
        (dict(view="top"), ValueError, "`view`"),
        (dict(view=(np.nan, 0)), ValueError, "`view`"),
        (dict(title=3), TypeError, "`title`"),
    ],
)
def test_bad_options(spline, kwargs, error, match):
    with pytest.raises(error, match=match):
        render(spline, **kwargs)


def test_objects_without_the_interface_are_refused(spline):
    with pytest.raises(TypeError, match="`spline` must have the evaluation interface"):
        render(np.zeros((3, 3)))
    with pytest.raises(TypeError, match="`spline`"):
        curvature(object(), 0.5, 0.5)
    with pytest.raises(TypeError, match="twists `sxy`"):
        c0_twin(c0_twin(spline))


def test_failed_write_leaves_no_partial_file(tmp_path, spline, monkeypatch):
    from matplotlib.figure import Figure

    def broken_savefig(self, handle, **kwargs):
        handle.write(b"\x89PNG half a picture")
        raise OSError("disk full")

    path = tmp_path / "p.png"
    path.write_bytes(b"previous")
    monkeypatch.setattr(Figure, "savefig", broken_savefig)
    with pytest.raises(OSError, match="disk full"):
        render(spline, path, style="zebra", size=(100, 80), samples=2)
    assert path.read_bytes() == b"previous"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.png"]


# --------------------------------------------------------------------------- zebra


def _mismatches(image, col):
    """Rows whose stripe colour differs between the sample columns either side of ``col``."""
    return int(np.count_nonzero(image[col - 1] != image[col + 1]))


def test_zebra_breaks_along_c0_seams_only():
    x = np.linspace(0.0, 1.0, 7)
    y = np.linspace(0.0, 1.0, 7)
    z = np.sin(3 * x[:, None] + 1) * np.cos(2.5 * y[None, :])  # twists far from 0
    s = TriSpline(x, y, z)
    per_cell = 80
    seams = [c * per_cell for c in range(1, 6)]  # columns on x = x_1 … x_5
    middles = [c * per_cell + per_cell // 2 for c in range(6)]  # columns mid-cell
    counts = {}
    for name, surface in (("C1", s), ("C0", c0_twin(s))):
        X, Y, image = zebra_image(surface, samples_per_cell=per_cell, stripes=8)
        np.testing.assert_array_equal(X[seams], x[1:-1])
        assert set(np.unique(image)) <= {0.0, 1.0}
        counts[name] = (
            np.array([_mismatches(image, c) for c in seams]),
            np.array([_mismatches(image, c) for c in middles]),
        )
    c1_seam, c1_mid = counts["C1"]
    c0_seam, c0_mid = counts["C0"]
    # C¹: a seam looks like any other column; C⁰: stripes break along every seam
    assert c1_seam.mean() <= 1.5 * c1_mid.mean() + 5
    assert c0_seam.mean() >= 2.5 * c0_mid.mean()
    assert np.all(c0_seam > c1_seam) and c0_seam.mean() >= 3 * c1_seam.mean()


def test_zebra_depends_on_the_normal_line_only(spline):
    X, Y, a = zebra_image(spline, samples_per_cell=6, direction=30.0)
    _, _, b = zebra_image(spline, samples_per_cell=6, direction=210.0)  # d -> -d
    _, _, c = zebra_image(spline, samples_per_cell=6, direction=(np.cos(np.pi / 6), 0.5, 0.0))
    assert a.shape == (X.size, Y.size) == (6 * 6 + 1, 5 * 6 + 1)
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(a, c)
    assert 0.1 < a.mean() < 0.9


@pytest.mark.parametrize(
    "kwargs, error, match",
    [
        (dict(stripes=0), ValueError, "`stripes`"),
        (dict(stripes=2.0), TypeError, "`stripes`"),
        (dict(samples_per_cell=-1), ValueError, "`samples_per_cell`"),
        (dict(direction=(0, 0, 0)), ValueError, "`direction`"),
        (dict(direction=(1, 0)), ValueError, "`direction`"),
        (dict(direction="x"), ValueError, "`direction`"),
    ],
)
def test_zebra_bad_arguments(spline, kwargs, error, match):
    with pytest.raises(error, match=match):
        zebra_image(spline, **kwargs)


# --------------------------------------------------------------------------- curvature


def test_curvature_of_reproduced_cubics_matches_the_formula():
    rng = np.random.default_rng(6)
    a = rng.normal(size=7)

    def derivatives(X, Y):
        fx = 2 * a[0] * X + a[1] * Y + 3 * a[3] * X**2 + 2 * a[4] * X * Y
        fy = a[1] * X + 2 * a[2] * Y + a[4] * X**2 + 3 * a[5] * Y**2
        return fx, fy, a[1] + 2 * a[4] * X

    x = np.sort(np.concatenate([[0, 1], rng.uniform(0, 1, 4)]))
    y = np.linspace(-1, 1, 5)
    X, Y = x[:, None], y[None, :]
    z = a[0] * X**2 + a[1] * X * Y + a[2] * Y**2 + a[3] * X**3 + a[4] * X**2 * Y + a[5] * Y**3 + a[6]
    s = TriSpline(x, y, z, boundary=derivatives)
    xq, yq = rng.uniform(0, 1, 200), rng.uniform(-1, 1, 200)
    H, K = curvature(s, xq, yq)
    fx, fy, fxy = derivatives(xq, yq)
    fxx = 2 * a[0] + 6 * a[3] * xq + 2 * a[4] * yq
    fyy = 2 * a[2] + 6 * a[5] * yq
    g = 1 + fx**2 + fy**2
    np.testing.assert_allclose(K, (fxx * fyy - fxy**2) / g**2, rtol=1e-8, atol=1e-8)
    np.testing.assert_allclose(
        H, ((1 + fy**2) * fxx - 2 * fx * fy * fxy + (1 + fx**2) * fyy) / (2 * g**1.5), rtol=1e-8, atol=1e-8
    )


def test_curvature_of_a_paraboloid_at_its_apex_and_of_a_plane():
    x = y = np.linspace(-1, 1, 5)
    para = TriSpline(x, y, 0.5 * (x[:, None] ** 2 + y[None, :] ** 2), boundary=lambda X, Y: (X, Y, np.zeros_like(X)))
    H, K = curvature(para, [0.0], [0.0])
    np.testing.assert_allclose([H[0], K[0]], [1.0, 1.0], atol=1e-12)
    plane = TriSpline(x, y, 2 * x[:, None] - y[None, :] + 0 * y[None, :])
    H, K = curvature(plane, np.linspace(-1, 1, 9)[:, None], np.linspace(-1, 1, 9)[None, :])
    assert H.shape == K.shape == (9, 9)
    np.testing.assert_allclose(H, 0, atol=1e-10)
    np.testing.assert_allclose(K, 0, atol=1e-10)


# --------------------------------------------------------------------------- the C⁰ twin


def test_c0_twin_keeps_node_data_and_breaks_slopes_between_nodes(spline):
    twin = c0_twin(spline)
    assert isinstance(twin, C0Twin) and twin.x is not None and "C0Twin" in repr(twin)
    X, Y = np.meshgrid(spline.x, spline.y, indexing="ij")
    np.testing.assert_allclose(twin.value_and_gradient(X, Y), spline.value_and_gradient(X, Y), atol=1e-12)
    # across x = x_3, half-way between two nodes
    xe, ye = spline.x[3], 0.5 * (spline.y[2] + spline.y[3])
    eps = 1e-9
    jump_twin = np.diff(twin.value_and_gradient([xe - eps, xe + eps], [ye, ye])[1])
    jump_c1 = np.diff(spline.value_and_gradient([xe - eps, xe + eps], [ye, ye])[1])
    assert abs(jump_c1[0]) < 1e-6 and abs(jump_twin[0]) > 1e-3
    # values stay continuous
    assert abs(np.diff(twin([xe - eps, xe + eps], [ye, ye]))[0]) < 1e-7


def test_c0_twin_with_the_recursion_twists_is_the_spline(spline):
    twin = c0_twin(spline, twists=spline.sxy[:-1, :-1])
    rng = np.random.default_rng(1)
    xq, yq = rng.uniform(0, 2, 50), rng.uniform(0, 1.4, 50)
    for nu in ((0, 0), (1, 0), (0, 1), (2, 0), (1, 1), (0, 2)):
        np.testing.assert_allclose(twin(xq, yq, nu=nu), spline(xq, yq, nu=nu), atol=1e-12)


def test_c0_twin_derivatives_are_those_of_its_values(spline):
    twin = c0_twin(spline, twists=np.random.default_rng(2).normal(size=(6, 5)))
    rng = np.random.default_rng(3)
    # points well inside triangles (away from edges and diagonals)
    i, j = rng.integers(0, 6, 30), rng.integers(0, 5, 30)
    u, v = rng.uniform(0.1, 0.9, 30), rng.uniform(0.1, 0.9, 30)
    v = np.where(np.abs(u - v) < 0.1, np.clip(u + 0.3, 0, 0.95), v)
    xq = spline.x[i] + u * np.diff(spline.x)[i]
    yq = spline.y[j] + v * np.diff(spline.y)[j]
    d = 1e-6
    for nu, (dx, dy), lower in (
        ((1, 0), (d, 0), (0, 0)),
        ((0, 1), (0, d), (0, 0)),
        ((2, 0), (d, 0), (1, 0)),
        ((1, 1), (0, d), (1, 0)),
        ((0, 2), (0, d), (0, 1)),
    ):
        fd = (twin(xq + dx, yq + dy, nu=lower) - twin(xq - dx, yq - dy, nu=lower)) / (2 * d)
        np.testing.assert_allclose(twin(xq, yq, nu=nu), fd, rtol=1e-5, atol=1e-5)


@pytest.mark.parametrize("twists", [np.zeros((3, 3)), [np.nan], "zero"])
def test_c0_twin_bad_twists(spline, twists):
    with pytest.raises(ValueError, match="`twists`"):
        c0_twin(spline, twists=twists)


# --------------------------------------------------------------------------- finished parts


def _plate(hole: bool):
    cq = pytest.importorskip("cadquery")
    plate = cq.Workplane().box(40.0, 30.0, 8.0)  # top face at z = 4
    return plate.faces(">Z").workplane().hole(10.0) if hole else plate


def _rgb_at(fig, point):
    """The drawn colour at the projection of the 3-D ``point`` into the figure's first (3-D) axes."""
    from mpl_toolkits.mplot3d import proj3d

    fig.canvas.draw()
    ax = fig.axes[0]
    xp, yp, _ = proj3d.proj_transform(*point, ax.get_proj())
    col, row = ax.transData.transform((xp, yp))
    rgba = np.asarray(fig.canvas.buffer_rgba())
    return rgba[rgba.shape[0] - 1 - int(round(row)), int(round(col)), :3].astype(float)


def _is_background(rgb):
    return rgb.min() > 200 and np.ptp(rgb) < 12  # the light grey pane, or white


def test_a_holed_part_renders_with_its_hole(tmp_path):
    """From above, the through-hole shows the background; the plain plate is drawn there, and both
    pictures agree on the plate away from the hole."""
    top = dict(view=(90.0, -90.0), size=(400, 300))
    holed = render(_plate(True), tmp_path / "holed.png", **top)
    plain = render(_plate(False), **top)
    size, rgb = _pixels(tmp_path / "holed.png")
    assert size == (400, 300) and rgb.std() > 20.0
    centre = (2.0, 2.5, 4.0)  # in the hole (radius 5), off the axes' grid lines
    on_plate, corner = (12.0, 8.0, 4.0), (-17.0, -12.0, 4.0)
    assert _is_background(_rgb_at(holed, centre))
    assert not _is_background(_rgb_at(plain, centre))
    for point in (on_plate, corner):
        colour = _rgb_at(holed, point)
        assert not _is_background(colour)
        np.testing.assert_allclose(colour, _rgb_at(plain, point), atol=2)
        np.testing.assert_allclose(colour, _rgb_at(plain, centre), atol=2)  # the top face: one colour
    # the top is lit and coloured as the highest height of the colour map (viridis' yellow)
    yellow = _rgb_at(holed, on_plate)
    assert yellow[0] > 150 and yellow[1] > 150 and yellow[2] < 100


def test_a_holed_part_in_the_default_view_shows_its_inner_wall(tmp_path):
    path = tmp_path / "part.png"
    holed = render(_plate(True), path, size=(400, 300), title="plate")
    plain = render(_plate(False), size=(400, 300))
    assert holed.get_suptitle() == "plate"
    _, rgb = _pixels(path)
    assert len(np.unique(rgb.reshape(-1, 3).astype(np.uint8), axis=0)) > 8
    inner, top = _rgb_at(holed, (0.0, 0.0, 4.0)), _rgb_at(plain, (0.0, 0.0, 4.0))
    assert not _is_background(inner) and np.abs(inner - top).max() > 30  # a lower, darker wall
    np.testing.assert_allclose(_rgb_at(holed, (15.0, -10.0, 4.0)), _rgb_at(plain, (15.0, -10.0, 4.0)), atol=2)


def test_every_kind_of_part_gives_the_same_picture():
    b3d = pytest.importorskip("build123d")
    workplane = _plate(True)
    expected = None
    for part in (
        workplane,
        workplane.val(),
        workplane.val().wrapped,
        b3d.Part(workplane.val().wrapped),
        [workplane.val()],
    ):
        fig = render(part, size=(240, 180))
        fig.canvas.draw()
        image = np.asarray(fig.canvas.buffer_rgba()).copy()
        if expected is None:
            expected = image
        np.testing.assert_array_equal(image, expected, err_msg=type(part).__name__)


def test_build123d_parts_render_with_their_holes():
    b3d = pytest.importorskip("build123d")
    with b3d.BuildPart() as builder:
        b3d.Box(40.0, 30.0, 8.0)
        b3d.Hole(5.0)
    top = dict(view=(90.0, -90.0), size=(400, 300))
    for part in (builder, builder.part, b3d.Box(40.0, 30.0, 8.0) - b3d.Cylinder(5.0, 8.0)):
        fig = render(part, **top)
        assert _is_background(_rgb_at(fig, (2.0, 2.5, 4.0))), type(part).__name__
        assert not _is_background(_rgb_at(fig, (12.0, 8.0, 4.0)))


def test_part_triangles_are_outward_and_leave_the_part_untouched():
    from OCP.BRep import BRep_Tool
    from OCP.TopAbs import TopAbs_FACE
    from OCP.TopExp import TopExp_Explorer
    from OCP.TopLoc import TopLoc_Location
    from OCP.TopoDS import TopoDS
    from trispline_cad.preview import part_triangles

    shape = _plate(True).val()
    triangles, normals = part_triangles(shape)
    assert triangles.shape[1:] == (3, 3) and normals.shape == (len(triangles), 3)
    # outward: the divergence theorem gives the holed plate's volume (a polygonal hole: a bit less)
    volume = np.einsum("ij,ij->i", triangles[:, 0], np.cross(triangles[:, 1], triangles[:, 2])).sum() / 6
    exact = 40 * 30 * 8 - np.pi * 25 * 8
    assert exact < volume < exact + 0.02 * np.pi * 25 * 8
    top = np.isclose(triangles[..., 2], 4.0).all(axis=1)
    np.testing.assert_allclose(normals[top], [[0, 0, 1]] * top.sum(), atol=1e-12)
    explorer = TopExp_Explorer(shape.wrapped, TopAbs_FACE)
    while explorer.More():  # no triangulation left on the user's part
        assert BRep_Tool.Triangulation_s(TopoDS.Face_s(explorer.Current()), TopLoc_Location()) is None
        explorer.Next()


def test_parts_are_drawn_shaded_only_and_must_hold_a_shape():
    cq = pytest.importorskip("cadquery")
    for style in ("zebra", "curvature", "contours"):
        with pytest.raises(ValueError, match=f"`style` '{style}' needs a spline's exact derivatives"):
            render(_plate(True), style=style)
    with pytest.raises(ValueError, match="the Workplane holds no shape to draw"):
        render(cq.Workplane())
    from OCP.TopoDS import TopoDS_Shape

    with pytest.raises(ValueError, match="null OCC shape"):
        render(TopoDS_Shape())
    with pytest.raises(TypeError, match="render also draws finished parts"):
        render(object())


def test_a_sampled_solid_mesh_renders_like_the_part_it_approximates(monkeypatch):
    """A closed mesh (to_mesh with a base) is drawn as a part: from above, its top shows the surface's
    colours; a mesh beyond MAX_DRAWN_TRIANGLES is refused with the advice to draw the spline."""
    from trispline_cad import preview
    from trispline_cad.mesh import to_mesh

    x = np.linspace(-20.0, 20.0, 9)
    y = np.linspace(-15.0, 15.0, 7)
    s = TriSpline(x, y, 4.0 + 0.0 * x[:, None] * y[None, :])  # a flat top at z = 4
    solid = to_mesh(s, base=-4.0, samples=2)
    fig = render(solid, view=(90.0, -90.0), size=(400, 300))
    assert fig.get_suptitle() == "shaded (triangle mesh)"
    plate = render(_plate(False), view=(90.0, -90.0), size=(400, 300))
    for point in ((2.0, 2.5, 4.0), (12.0, 8.0, 4.0)):
        np.testing.assert_allclose(_rgb_at(fig, point), _rgb_at(plate, point), atol=2)
    monkeypatch.setattr(preview, "MAX_DRAWN_TRIANGLES", len(solid.faces) - 1)
    with pytest.raises(ValueError, match=r"the mesh has \d+ triangles, more than MAX_DRAWN_TRIANGLES .* spline"):
        render(solid)


def test_an_open_surface_shows_both_sides_and_a_solid_only_its_front(monkeypatch):
    """A tube seen from above: its inside is visible, so no triangle may be culled; a solid's
    back faces are hidden and left out."""
    import cadquery as cq
    from trispline_cad import preview
    from trispline_cad.preview import part_triangles

    kept = []
    split = preview._split_long
    monkeypatch.setattr(preview, "_split_long", lambda t, n, length: (kept.append(len(t)), split(t, n, length))[1])
    a, b = np.meshgrid(np.linspace(0, 1, 5), np.linspace(0, 2 * np.pi, 13), indexing="ij")
    tube = np.stack([np.cos(b) * (1 + a), np.sin(b) * (1 + a), 4 * a], axis=-1)
    tube[:, -1] = tube[:, 0]
    shell = cq.Workplane().trisurface(tube, periodic=(False, True)).val()
    box = cq.Workplane().box(2, 2, 2).val()
    for part, closed in ((shell, False), (box, True)):
        render(part)
        total = len(part_triangles(part)[0])
        assert (kept[-1] < total) if closed else (kept[-1] == total)
