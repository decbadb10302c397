"""Tests of trispline_cad.mesh.to_mesh: shared vertices sampled from the exact patches."""

from __future__ import annotations

import importlib

import numpy as np
import pytest
import trimesh
from trispline_cad.mesh import to_mesh

from trispline_core import TriSpline
from trispline_core.evaluator.geometry import refined_axis

mesh_module = importlib.import_module("trispline_cad.mesh")


def smooth(X, Y, a=1.0, b=0.5):
    return np.sin(a * X) * np.cos(b * Y) + 0.2 * X * Y


def uneven_axis(rng, count, length):
    steps = rng.uniform(0.5, 1.5, count)
    return np.concatenate([[0.0], np.cumsum(steps)]) * (length / steps.sum())


def random_spline(seed, m=7, n=5):
    rng = np.random.default_rng(seed)
    x = uneven_axis(rng, m, rng.uniform(1.0, 3.0)) + rng.uniform(-2, 2)
    y = uneven_axis(rng, n, rng.uniform(1.0, 3.0)) + rng.uniform(-2, 2)
    a, b = rng.uniform(0.5, 1.5, 2)
    exact = lambda X, Y: (
        a * np.cos(a * X) * np.cos(b * Y) + 0.2 * Y,
        -b * np.sin(a * X) * np.sin(b * Y) + 0.2 * X,
        -a * b * np.cos(a * X) * np.sin(b * Y) + 0.2,
    )
    return TriSpline(x, y, smooth(x[:, None], y[None, :], a, b), boundary=exact)


def cell_of(nodes, q):
    return np.clip(np.searchsorted(nodes, q, side="right") - 1, 0, nodes.size - 2)


@pytest.mark.parametrize("samples", [1, 2, 3])
def test_vertices_shared_and_sampled_from_the_patches(samples):
    s = random_spline(1)
    m, n = s.cells
    surface = to_mesh(s, samples=samples)
    rows, cols = m * samples + 1, n * samples + 1
    assert surface.vertices.shape == (rows * cols, 3)
    assert surface.faces.shape == (2 * m * n * samples**2, 3)
    assert len(np.unique(surface.vertices[:, :2], axis=0)) == rows * cols  # no duplicates
    assert np.all(np.bincount(surface.faces.ravel(), minlength=rows * cols) > 0)
    xs, ys = refined_axis(s.x, samples), refined_axis(s.y, samples)
    grid = surface.vertices.reshape(rows, cols, 3)
    np.testing.assert_array_equal(grid[:, 0, 0], xs)
    np.testing.assert_array_equal(grid[0, :, 1], ys)
    np.testing.assert_allclose(grid[..., 2], s.grid(xs, ys), rtol=0, atol=1e-13)
    # at the nodes the mesh interpolates the data
    np.testing.assert_allclose(grid[::samples, ::samples, 2], s.z, rtol=0, atol=1e-12)


def test_vertex_normals_are_the_exact_unit_normals():
    s = random_spline(2)
    surface = to_mesh(s, samples=2)
    v = surface.vertices
    sx = s(v[:, 0], v[:, 1], nu=(1, 0))
    sy = s(v[:, 0], v[:, 1], nu=(0, 1))
    expected = np.stack([-sx, -sy, np.ones_like(sx)], axis=1)
    expected /= np.linalg.norm(expected, axis=1)[:, None]
    np.testing.assert_allclose(surface.vertex_normals, expected, rtol=0, atol=1e-12)


@pytest.mark.parametrize("seed", range(3))
def test_triangles_follow_the_cell_diagonals(seed):
    s = random_spline(seed)
    surface = to_mesh(s, samples=3)
    corners = surface.vertices[surface.faces]  # (F, 3, 3)
    centre = corners.mean(axis=1)
    i, j = cell_of(s.x, centre[:, 0]), cell_of(s.y, centre[:, 1])
    u = (corners[..., 0] - s.x[i, None]) / np.diff(s.x)[i, None]
    v = (corners[..., 1] - s.y[j, None]) / np.diff(s.y)[j, None]
    assert np.all((u > -1e-9) & (u < 1 + 1e-9) & (v > -1e-9) & (v < 1 + 1e-9))  # inside one cell
    above = np.all(v >= u - 1e-9, axis=1)  # triangle I
    below = np.all(u >= v - 1e-9, axis=1)  # triangle II
    assert np.all(above ^ below)  # each face in exactly one triangle
    assert above.sum() == below.sum() == len(surface.faces) // 2
    assert np.all(surface.face_normals[:, 2] > 0)  # counter-clockwise seen from above


def test_open_surface_has_one_boundary_loop():
    s = random_spline(3)
    samples = 2
    m, n = s.cells
    surface = to_mesh(s, samples=samples)
    assert not surface.is_watertight
    assert surface.is_winding_consistent
    edges, counts = np.unique(surface.edges_sorted, axis=0, return_counts=True)
    assert set(counts.tolist()) == {1, 2}
    assert (counts == 1).sum() == 2 * samples * (m + n)


@pytest.mark.parametrize("seed", range(4))
def test_solid_is_closed_outward_and_has_the_exact_volume(seed):
    s = random_spline(seed, m=12, n=10)
    base = float(s.z.min()) - np.ptp(s.z) - np.random.default_rng(seed).uniform(0.0, 1.0)
    solid = to_mesh(s, base=base, samples=2)
    assert solid.is_watertight and solid.is_winding_consistent and solid.is_volume
    x0, x1, y0, y1 = s.bounds
    exact = s.integral() - base * (x1 - x0) * (y1 - y0)
    assert solid.volume > 0
    assert abs(solid.volume - exact) <= 1e-3 * exact
    # outward: the base faces point down, every wall face points away from the centre
    normals, centres = solid.face_normals, solid.triangles_center
    flat = np.isclose(centres[:, 2], base)
    np.testing.assert_allclose(normals[flat], [[0, 0, -1]] * flat.sum(), atol=1e-12)
    top = len(solid.faces) - flat.sum()
    walls = slice(2 * s.cells[0] * s.cells[1] * 4, top)
    outward = centres[walls, :2] - [(x0 + x1) / 2, (y0 + y1) / 2]
    assert np.all(np.einsum("ij,ij->i", normals[walls, :2], outward) > 0)
    assert np.allclose(normals[walls, 2], 0)


def test_volume_error_falls_like_samples_squared():
    s = random_spline(5, m=4, n=3)
    base = float(s.z.min()) - 1.0
    x0, x1, y0, y1 = s.bounds
    exact = s.integral() - base * (x1 - x0) * (y1 - y0)
    errors = [abs(to_mesh(s, base=base, samples=k).volume - exact) for k in (2, 4, 8)]
    assert errors[0] > 0
    for coarse, fine in zip(errors, errors[1:]):
        assert 2.5 < coarse / fine < 6  # second order in 1/samples


def test_planar_data_gives_the_exact_volume():
    rng = np.random.default_rng(6)
    x = np.sort(rng.uniform(0, 2, 6))
    y = np.sort(rng.uniform(0, 1, 5))
    a, b, c = rng.uniform(-1, 1, 3)
    s = TriSpline(
        x,
        y,
        c + a * x[:, None] + b * y[None, :],
        boundary=lambda X, Y: (np.full_like(X, a), np.full_like(X, b), np.zeros_like(X)),
    )
    base = -5.0
    area = (x[-1] - x[0]) * (y[-1] - y[0])
    exact = s.integral() - base * area
    for samples in (1, 3):
        assert to_mesh(s, base=base, samples=samples).volume == pytest.approx(exact, rel=1e-12)


def test_solid_vertex_layout_and_input_not_mutated():
    s = random_spline(7)
    z_before = s.z.copy()
    samples = 2
    m, n = s.cells
    rows, cols = m * samples + 1, n * samples + 1
    solid = to_mesh(s, base=float(s.z.min()) - 1, samples=samples)
    ring = 2 * (rows - 1) + 2 * (cols - 1)
    assert len(solid.vertices) == rows * cols + ring + 1
    assert len(np.unique(solid.vertices, axis=0)) == len(solid.vertices)
    np.testing.assert_array_equal(solid.vertex_normals[rows * cols :], [[0, 0, -1]] * (ring + 1))
    np.testing.assert_array_equal(s.z, z_before)


def test_refined_axis_keeps_the_nodes():
    rng = np.random.default_rng(8)
    nodes = np.sort(rng.uniform(-3, 3, 9))
    for samples in (1, 2, 5):
        out = refined_axis(nodes, samples)
        assert out.size == 8 * samples + 1
        np.testing.assert_array_equal(out[::samples], nodes)
        assert np.all(np.diff(out) > 0)


def test_returns_a_trimesh_in_mesh_order():
    s = random_spline(9, m=2, n=2)
    surface = to_mesh(s, samples=1)
    assert isinstance(surface, trimesh.Trimesh)
    # cell (0, 0): triangle I = (0,0),(1,1),(0,1); triangle II = (0,0),(1,0),(1,1); cols = 3
    np.testing.assert_array_equal(surface.faces[:2], [[0, 4, 1], [0, 3, 4]])


# --------------------------------------------------------------------------- validation


def test_rejects_bad_samples():
    s = random_spline(10, m=2, n=2)
    with pytest.raises(ValueError, match="`samples` must be an integer >= 1, got 0"):
        to_mesh(s, samples=0)
    for bad in (1.5, "2", True, None):
        with pytest.raises(TypeError, match="`samples` must be an integer"):
            to_mesh(s, samples=bad)
    assert len(to_mesh(s, samples=np.int64(1)).faces) == 8


def test_rejects_bad_base():
    s = random_spline(11, m=3, n=3)
    lowest = float(s.z.min())
    with pytest.raises(ValueError, match="`base` = .* must lie below the surface; its sampled minimum"):
        to_mesh(s, base=lowest)
    with pytest.raises(ValueError, match="`base` = .* must lie below"):
        to_mesh(s, base=lowest + 10)
    with pytest.raises(ValueError, match="`base` must be finite"):
        to_mesh(s, base=float("nan"))
    for bad in ("0", True, [0.0]):
        with pytest.raises(TypeError, match="`base` must be a real number"):
            to_mesh(s, base=bad)


def test_rejects_bad_spline_and_huge_meshes(monkeypatch):
    with pytest.raises(TypeError, match="`spline` must be a trispline_core.TriSpline, got ndarray"):
        to_mesh(np.zeros((3, 3)))
    s = random_spline(12, m=4, n=4)
    monkeypatch.setattr(mesh_module, "MAX_MESH_VERTICES", 100)
    with pytest.raises(ValueError, match="would have 289 vertices, more than MAX_MESH_VERTICES = 100"):
        to_mesh(s, samples=4)


# --------------------------------------------------------------------------- blocks


def test_block_wise_evaluation_gives_the_same_mesh(monkeypatch):
    """The surface is evaluated a few rows at a time: the blocks' seams change nothing."""
    s = random_spline(13, m=6, n=5)
    whole = to_mesh(s, base=float(s.z.min()) - 1.0, samples=3)
    for points in (1, 17, 2 * 16 + 5):  # one row per block; rows of 16 points
        monkeypatch.setattr(mesh_module, "_POINTS_PER_BLOCK", points)
        blocks = to_mesh(s, base=float(s.z.min()) - 1.0, samples=3)
        np.testing.assert_array_equal(blocks.vertices, whole.vertices)
        np.testing.assert_array_equal(blocks.vertex_normals, whole.vertex_normals)
        np.testing.assert_array_equal(blocks.faces, whole.faces)
    with pytest.raises(ValueError, match="must lie below the surface"):
        to_mesh(s, base=float(s.z.max()), samples=3)


def _assert_same_mass_properties(mine, theirs, scale):
    assert mine.volume == pytest.approx(theirs.volume, rel=1e-12)
    assert mine.mass == pytest.approx(theirs.mass, rel=1e-12)
    assert mine.density == theirs.density
    np.testing.assert_allclose(mine.center_mass, theirs.center_mass, rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(mine.inertia, theirs.inertia, rtol=0, atol=1e-11 * np.abs(theirs.inertia).max())


@pytest.mark.parametrize("seed", range(3))
def test_mass_properties_are_trimeshs(seed, monkeypatch):
    """Volume, centre of mass and inertia integrated in blocks equal trimesh's whole-mesh integration,
    for every block size, for the sampled solids and for any closed mesh far from the origin."""
    s = random_spline(seed, m=9, n=8)
    solid = to_mesh(s, base=float(s.z.min()) - 0.5 - seed, samples=2)
    assert isinstance(solid, mesh_module.SampledMesh) and isinstance(solid, trimesh.Trimesh)
    reference = trimesh.triangles.mass_properties(solid.triangles)
    _assert_same_mass_properties(solid.mass_properties, reference, 1.0)
    assert solid.volume == pytest.approx(reference.volume, rel=1e-12)
    sphere = trimesh.creation.icosphere(3)
    sphere.apply_transform(np.diag([1.0, 2.0, 0.5, 1.0]))
    sphere.apply_translation(np.random.default_rng(seed).uniform(-1e3, 1e3, 3))
    for faces_per_block in (1, 7, 1 << 13):
        monkeypatch.setattr(mesh_module, "_FACES_PER_BLOCK", faces_per_block)
        _assert_same_mass_properties(
            mesh_module.mass_properties(sphere.vertices, sphere.faces),
            trimesh.triangles.mass_properties(sphere.triangles),
            1e3,
        )


def test_mass_properties_honour_density_and_centre_overrides():
    s = random_spline(14)
    solid = to_mesh(s, base=float(s.z.min()) - 1.0, samples=2)
    plain = trimesh.Trimesh(solid.vertices, solid.faces, process=False)
    for mesh in (solid, plain):
        mesh.density = 2.5
        mesh.center_mass = [0.1, -0.2, 0.3]
    _assert_same_mass_properties(solid.mass_properties, plain.mass_properties, 1.0)
    assert solid.mass == pytest.approx(2.5 * solid.volume)
    np.testing.assert_array_equal(solid.center_mass, [0.1, -0.2, 0.3])
    empty = mesh_module.mass_properties(np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64))
    assert empty.volume == 0.0 and not empty.inertia.any()


def test_the_volume_does_not_use_trimeshs_whole_mesh_integration(monkeypatch):
    """trimesh's integration gathers the (F, 3, 3) triangles and a dozen (F, 3) temporaries at once
    (most of a mesh job's memory): the sampled mesh never calls it."""

    def whole_mesh(*args, **kwargs):
        raise AssertionError("trimesh.triangles.mass_properties was called")

    s = random_spline(15)
    base = float(s.z.min()) - 1.0
    expected = trimesh.triangles.mass_properties(to_mesh(s, base=base, samples=2).triangles)
    monkeypatch.setattr(trimesh.triangles, "mass_properties", whole_mesh)
    solid = to_mesh(s, base=base, samples=2)
    assert solid.volume == pytest.approx(expected.volume, rel=1e-12)
    np.testing.assert_allclose(solid.moment_inertia, expected.inertia, rtol=1e-10)
    np.testing.assert_allclose(solid.center_mass, expected.center_mass, rtol=1e-12)
