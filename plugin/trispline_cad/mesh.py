"""Triangle meshes sampled from the exact patches: :func:`to_mesh`.

The mesh is built on the refined tensor grid of the spline's nodes: every cell
edge is cut into ``samples`` sub-intervals, so the sample points include every
node.  Each sample point is ONE vertex (shared by all triangles around it);
every sub-cell is cut along the same direction as the cell's diagonal, from
lower left to upper right, so mesh edges run along the spline's diagonals and
the mesh never straddles the border between triangle I and triangle II.
Values and vertex normals come from :meth:`TriSpline.value_and_gradient`, that
is, from the patches themselves, not from the triangles.

Everything is vectorised numpy: no Python loop over cells.  Memory is what the
mesh holds (float64 vertices and normals, int64 faces: trimesh's types, 72 bytes
per surface vertex) plus fixed-size blocks: the surface is evaluated a few rows
at a time (``_POINTS_PER_BLOCK`` points) straight into the vertex and normal
arrays, and the returned :class:`SampledMesh` integrates its volume and moments in blocks of
faces instead of through trimesh's ``(F, 3, 3)`` triangle array, its cross
products and a dozen ``(F, 3)`` temporaries (about 850 bytes per vertex, most of
a whole mesh job's memory before).
"""

from __future__ import annotations

import numpy as np
import trimesh
from trimesh.caching import cache_decorator
from trimesh.triangles import MassProperties

from trispline_core import TriSpline
from trispline_core.evaluator.geometry import refined_axis

from .checks import check_count, check_real
from .splines import check_height_field

__all__ = ["to_mesh", "SampledMesh", "mass_properties", "MAX_MESH_VERTICES", "MESH_BYTES_PER_VERTEX", "mesh_memory"]

#: Peak memory of a whole mesh job (``trispline build … --samples``: fit, :func:`to_mesh`,
#: the volume, the write), bytes per mesh vertex beyond a fixed ~0.22 GB (imports), for
#: the costliest format (GLB: 296 measured from 1e5 to 1e6 vertices; PLY 252, OBJ 167,
#: 3MF 157, STL 153 with the streamed writer) by ``python benchmarks/bench_mesh.py memory``;
#: rounded up.
MESH_BYTES_PER_VERTEX = 320
#: Refuse meshes with more vertices than this, before any work: the largest
#: admitted job peaks at about 8 GB (0.3 GB + 24 M × 320 B).
MAX_MESH_VERTICES = 24_000_000
_FIXED_BYTES = 0.3e9


def mesh_memory(vertices: int) -> float:
    """Estimated peak memory, in bytes, of building and writing a mesh of ``vertices`` vertices."""
    return _FIXED_BYTES + vertices * MESH_BYTES_PER_VERTEX


#: Sample points evaluated at a time by :func:`to_mesh` (whole rows of the refined grid).
_POINTS_PER_BLOCK = 1 << 18
#: Faces integrated at a time by :func:`mass_properties`.
_FACES_PER_BLOCK = 1 << 13
# the denominators of the ten polyhedral integrals (Eberly), as in trimesh
_INTEGRAL_SCALE = np.array([6, 24, 24, 24, 60, 60, 60, 120, 120, 120], dtype=np.float64)


def _block_integrals(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """The ten summed polyhedral integrals of the triangles with corners ``a``, ``b``, ``c``
    (each ``(3, k)``: x, y, z rows): trimesh's ``triangles.mass_properties`` sums, term by
    term, before scaling.  Coordinate rows keep numpy's loops long and contiguous; the sums
    use ``einsum``, not BLAS (whose threads stall when the cores are busy)."""
    e, f = b - a, c - b
    crosses = np.array([e[1] * f[2] - e[2] * f[1], e[2] * f[0] - e[0] * f[2], e[0] * f[1] - e[1] * f[0]])
    f1 = a + b + c
    squares = a * a + b * b
    f2 = squares + a * b + c * f1
    f3 = (a + b) * squares + c * f2
    g0 = f2 + (a + f1) * a
    g1 = f2 + (b + f1) * b
    g2 = f2 + (c + f1) * c
    shift = [1, 2, 0]  # row i times coordinate (i + 1) mod 3
    mixed = a[shift] * g0 + b[shift] * g1 + c[shift] * g2
    out = np.empty(10)
    out[0] = np.einsum("i,i->", crosses[0], f1[0])
    out[1:4] = np.einsum("ij,ij->i", crosses, f2)
    out[4:7] = np.einsum("ij,ij->i", crosses, f3)
    out[7:10] = np.einsum("ij,ij->i", crosses, mixed)
    return out


def mass_properties(
    vertices: np.ndarray, faces: np.ndarray, *, density: float | None = None, center_mass: np.ndarray | None = None
) -> MassProperties:
    """Volume, centre of mass and inertia of a closed triangle mesh, in blocks of faces.

    The same surface integrals as ``trimesh.triangles.mass_properties``
    (Eberly, *Polyhedral Mass Properties*; the divergence theorem over each
    triangle), summed over blocks of :data:`_FACES_PER_BLOCK` faces, so the
    memory is a few MB whatever the mesh size: trimesh's own version gathers
    the ``(F, 3, 3)`` triangle array, its ``(F, 3)`` cross products and a dozen
    ``(F, 3)`` temporaries at once (about 850 bytes per vertex of a grid mesh).

    Parameters
    ----------
    vertices : (V, 3) array_like
    faces : (F, 3) array_like of int
        Counter-clockwise seen from outside.
    density : float, optional
        Default 1.
    center_mass : (3,) array_like, optional
        Overrides the centre of mass used for the inertia (as trimesh's
        ``center_mass`` does).

    Returns
    -------
    trimesh.triangles.MassProperties
        ``density``, ``mass``, ``volume``, ``center_mass`` and ``inertia`` (at
        the centre of mass, in the global axes), as trimesh computes them, to
        rounding.

    Notes
    -----
    The integrals are taken about the centre of the vertices' bounding box
    (trimesh: of a sample of them) against cancellation far from the origin.
    """
    vertices = np.asarray(vertices, dtype=np.float64)
    faces = np.asarray(faces)
    density = 1.0 if density is None else float(density)
    if len(faces) == 0:
        return MassProperties(density=density, mass=0.0, volume=0.0, center_mass=np.zeros(3), inertia=np.zeros((3, 3)))
    if center_mass is None:
        offset = 0.5 * (vertices.min(axis=0) + vertices.max(axis=0))
    else:
        offset = np.zeros(3)
    integrated = np.zeros(10)
    rows = vertices.T  # (3, V), a view
    for start in range(0, len(faces), _FACES_PER_BLOCK):
        block = faces[start : start + _FACES_PER_BLOCK]
        corners = [rows[:, block[:, k]] for k in range(3)]
        for corner in corners:
            corner -= offset[:, None]
        integrated += _block_integrals(*corners)
    integrated /= _INTEGRAL_SCALE
    volume = float(integrated[0])
    com = integrated[1:4] / volume if center_mass is None else np.asarray(center_mass, dtype=float)
    result = MassProperties(density=density, mass=density * volume, volume=volume, center_mass=com + offset)
    inertia = np.empty((3, 3))
    inertia[0, 0] = integrated[5] + integrated[6] - volume * (com[1] ** 2 + com[2] ** 2)
    inertia[1, 1] = integrated[4] + integrated[6] - volume * (com[0] ** 2 + com[2] ** 2)
    inertia[2, 2] = integrated[4] + integrated[5] - volume * (com[0] ** 2 + com[1] ** 2)
    inertia[0, 1] = inertia[1, 0] = -(integrated[7] - volume * com[0] * com[1])
    inertia[1, 2] = inertia[2, 1] = -(integrated[8] - volume * com[1] * com[2])
    inertia[0, 2] = inertia[2, 0] = -(integrated[9] - volume * com[0] * com[2])
    result.inertia = inertia * density
    return result


class SampledMesh(trimesh.Trimesh):
    """A ``trimesh.Trimesh`` whose mass properties are integrated in blocks.

    What :func:`to_mesh` returns.  Everything is trimesh's except
    :attr:`mass_properties` (and with it ``volume``, ``mass``, ``center_mass``,
    ``moment_inertia``): the same integrals, by :func:`mass_properties`, in a
    few MB instead of about 850 bytes per vertex, and several times faster.
    """

    @cache_decorator
    def mass_properties(self) -> MassProperties:
        """Volume, centre of mass and inertia (see :func:`mass_properties`); honours a
        ``density`` or ``center_mass`` set on the mesh, as trimesh does."""
        # trimesh keeps the overrides in its data store and its own mass_properties reads them
        # there; test_mass_properties_honour_density_and_centre_overrides fails if that changes
        data = self._data.data
        return mass_properties(
            self.vertices.view(np.ndarray),
            self.faces.view(np.ndarray),
            density=data.get("density"),
            center_mass=data.get("center_mass"),
        )


def _grid_faces(rows: int, cols: int, out: np.ndarray) -> None:
    """Triangles of a ``rows × cols`` vertex grid (index ``i * cols + j``), cut along
    the (i, j)–(i+1, j+1) diagonal, counter-clockwise seen from +z, into ``out``
    (shape ``(2 (rows-1)(cols-1), 3)``, int64).

    Per sub-cell with lower-left vertex ``a``: triangle I ``(a, a + cols + 1, a + 1)``
    (above the diagonal), then triangle II ``(a, a + cols, a + cols + 1)``.
    """
    corner = (np.arange(rows - 1, dtype=np.int64) * cols)[:, None] + np.arange(cols - 1, dtype=np.int64)
    pairs = out.reshape(corner.size, 6)
    pairs[:] = corner.reshape(-1, 1)
    pairs += np.array([0, cols + 1, 1, 0, cols, cols + 1], dtype=np.int64)


def _boundary_ring(rows: int, cols: int) -> np.ndarray:
    """Indices of the grid's border vertices, counter-clockwise seen from +z,
    starting at (0, 0); length ``2 (rows - 1) + 2 (cols - 1)``."""
    idx = np.arange(rows * cols, dtype=np.int64).reshape(rows, cols)
    return np.concatenate(
        [
            idx[:-1, 0],  # bottom, y = y0, x increasing
            idx[-1, :-1],  # right,  x = x_m, y increasing
            idx[:0:-1, -1],  # top,    y = y_n, x decreasing
            idx[0, :0:-1],  # left,   x = x0,  y decreasing
        ]
    )


def to_mesh(spline: TriSpline, *, base: float | None = None, samples: int = 2) -> SampledMesh:
    """Triangle mesh of the C¹ spline surface, sampled from the exact patches.

    Parameters
    ----------
    spline : TriSpline
        The surface.
    base : float, optional
        Without it the result is the open surface.  With it, a closed solid:
        the surface on top, vertical side walls down to the plane ``z = base``
        and a flat base there, oriented outward.  Must lie strictly below every
        sampled surface value.
    samples : int, optional
        Sub-intervals per cell edge, ``>= 1`` (default 2): the mesh has
        ``(m samples + 1)(n samples + 1)`` surface vertices and
        ``2 m n samples²`` surface triangles.

    Returns
    -------
    SampledMesh
        A ``trimesh.Trimesh`` (whose volume and moments are integrated in blocks,
        see :class:`SampledMesh`), built with ``process=False`` (nothing is
        merged or reordered).  Vertex
        ``i (n samples + 1) + j`` is the sample point ``(xs[i], ys[j])`` with
        ``xs, ys = refined_axis(spline.x, samples), refined_axis(spline.y, samples)``;
        ``vertex_normals`` are the exact unit normals ``(−S_x, −S_y, 1) / |…|``
        (on the base, ``(0, 0, −1)``).  For a solid, the base vertices follow the
        surface vertices: first the border ring, counter-clockwise from
        ``(x_0, y_0)``, then the centre of the base, the hub of its triangle fan.
        Faces: the surface's, sub-cell by sub-cell (``i``-major), triangle I
        then II; for a solid then two per wall quad and the base fan.

    Raises
    ------
    TypeError
        If ``spline`` is not a TriSpline or ``samples`` not an integer.
    ValueError
        If ``spline`` has vector values (mesh its B-rep instead: ``shape_to_mesh(make_point_shell(s))``),
        ``samples < 1``, the mesh would exceed :data:`MAX_MESH_VERTICES`,
        or ``base`` is not finite or not below the sampled surface.

    Notes
    -----
    The solid's volume is that of the piecewise-linear interpolant of the
    samples; it tends to the exact ``spline.integral() − base · area`` as
    ``O(h² / samples²)`` on smooth data.

    Examples
    --------
    >>> import numpy as np
    >>> from trispline_core import TriSpline
    >>> x = np.linspace(0, 1, 5); y = np.linspace(0, 1, 4)
    >>> s = TriSpline(x, y, 1 + x[:, None] + 2 * y[None, :])
    >>> solid = to_mesh(s, base=0.0, samples=2)
    >>> solid.is_watertight, round(float(solid.volume), 12)
    (True, 2.5)
    """
    check_height_field(spline, "to_mesh")
    samples = check_count(samples, "samples")
    m, n = spline.cells
    rows, cols = m * samples + 1, n * samples + 1
    count = rows * cols + (0 if base is None else 2 * (rows + cols) - 3)
    if count > MAX_MESH_VERTICES:
        raise ValueError(
            f"a mesh of {m}×{n} cells at `samples` = {samples} would have {count:,} "
            f"vertices, more than MAX_MESH_VERTICES = {MAX_MESH_VERTICES:,}: it would need "
            f"about {mesh_memory(count) / 1e9:.0f} GB of memory to build and write (the limit "
            f"keeps a job within about {mesh_memory(MAX_MESH_VERTICES) / 1e9:.0f} GB); "
            "lower `samples`"
        )
    if base is not None:
        base = check_real(base, "base")

    xs = refined_axis(spline.x, samples)
    ys = refined_axis(spline.y, samples)
    surface_faces = 2 * (rows - 1) * (cols - 1)
    ring_size = 2 * (rows - 1) + 2 * (cols - 1)
    vertices = np.empty((count, 3))
    normals = np.empty((count, 3))
    top = vertices[: rows * cols]
    grid = top.reshape(rows, cols, 3)
    unit = normals[: rows * cols].reshape(rows, cols, 3)
    grid[..., 0] = xs[:, None]
    grid[..., 1] = ys[None, :]
    step = max(1, _POINTS_PER_BLOCK // cols)
    for start in range(0, rows, step):  # straight into the mesh, block by block
        block = slice(start, start + step)
        s, sx, sy = spline.value_and_gradient(xs[block, None], ys[None, :])
        grid[block, :, 2] = s
        inv = np.sqrt(1.0 + sx * sx + sy * sy)
        np.divide(1.0, inv, out=inv)
        np.multiply(sx, -inv, out=unit[block, :, 0])
        np.multiply(sy, -inv, out=unit[block, :, 1])
        unit[block, :, 2] = inv
    if base is not None:
        lowest = float(grid[..., 2].min())
        if not base < lowest:
            raise ValueError(f"`base` = {base!r} must lie below the surface; its sampled minimum is {lowest!r}")

    faces = np.empty((surface_faces + (0 if base is None else 3 * ring_size), 3), dtype=np.int64)
    _grid_faces(rows, cols, faces[:surface_faces])

    if base is not None:
        ring = _boundary_ring(rows, cols)
        first = rows * cols
        bottom = np.arange(first, first + ring_size, dtype=np.int64)
        centre = first + ring_size
        vertices[bottom, :2] = top[ring, :2]
        vertices[first:, 2] = base
        x0, x1, y0, y1 = spline.bounds
        vertices[centre, :2] = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
        normals[first:] = (0.0, 0.0, -1.0)
        nxt = np.roll(np.arange(ring_size), -1)
        walls = faces[surface_faces : surface_faces + 2 * ring_size].reshape(ring_size, 2, 3)
        walls[:, 0] = np.stack([ring, bottom, bottom[nxt]], axis=1)
        walls[:, 1] = np.stack([ring, bottom[nxt], ring[nxt]], axis=1)
        faces[surface_faces + 2 * ring_size :] = np.stack([np.full(ring_size, centre), bottom[nxt], bottom], axis=1)

    return SampledMesh(vertices=vertices, faces=faces, vertex_normals=normals, process=False, validate=False)
