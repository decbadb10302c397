"""Triangle meshes sampled from the exact patches: :func:`to_mesh`.

The mesh is built on the refined tensor grid of the spline's nodes: every cell
edge is cut into ``samples`` sub-intervals, so the sample points include every
node.  Each sample point is ONE vertex (shared by all triangles around it);
every sub-cell is cut along the same direction as the cell's diagonal, from
lower left to upper right, so mesh edges run along the spline's diagonals and
the mesh never straddles the border between triangle I and triangle II.
Values and vertex normals come from :meth:`TriSpline.value_and_gradient`, that
is, from the patches themselves, not from the triangles.

Everything is vectorised numpy: no Python loop over cells.
"""

from __future__ import annotations

import numpy as np
import trimesh

from trispline_core import TriSpline

from ._common import check_count, check_real, refined_axis

__all__ = ["to_mesh", "refined_axis", "MAX_MESH_VERTICES", "MESH_BYTES_PER_VERTEX",
           "mesh_memory"]

#: Peak memory of a whole mesh job (``trispline build … --samples``: fit, :func:`to_mesh`,
#: the volume, the write), bytes per mesh vertex beyond a fixed ~0.7 GB (imports):
#: 966 measured from 1e5 to 1e6 vertices, the same for every format, by
#: ``python benchmarks/bench_mesh.py memory``; rounded up.
MESH_BYTES_PER_VERTEX = 1000
#: Refuse meshes with more vertices than this, before any work: the largest
#: admitted job peaks at about 8 GB (0.7 GB + 7.2 M × 1 KB).
MAX_MESH_VERTICES = 7_200_000
_FIXED_BYTES = 0.7e9


def mesh_memory(vertices: int) -> float:
    """Estimated peak memory, in bytes, of building and writing a mesh of ``vertices`` vertices."""
    return _FIXED_BYTES + vertices * MESH_BYTES_PER_VERTEX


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
    return np.concatenate([
        idx[:-1, 0],          # bottom, y = y0, x increasing
        idx[-1, :-1],         # right,  x = x_m, y increasing
        idx[:0:-1, -1],       # top,    y = y_n, x decreasing
        idx[0, :0:-1],        # left,   x = x0,  y decreasing
    ])


def to_mesh(spline: TriSpline, *, base: float | None = None, samples: int = 2) -> trimesh.Trimesh:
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
    trimesh.Trimesh
        Built with ``process=False`` (nothing is merged or reordered).  Vertex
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
        If ``samples < 1``, the mesh would exceed :data:`MAX_MESH_VERTICES`,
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
    if not isinstance(spline, TriSpline):
        raise TypeError(f"`spline` must be a TriSpline, got {type(spline).__name__}")
    samples = check_count(samples, "samples")
    m, n = spline.cells
    rows, cols = m * samples + 1, n * samples + 1
    count = rows * cols + (0 if base is None else 2 * (rows + cols) - 3)
    if count > MAX_MESH_VERTICES:
        raise ValueError(f"a mesh of {m}×{n} cells at `samples` = {samples} would have {count:,} "
                         f"vertices, more than MAX_MESH_VERTICES = {MAX_MESH_VERTICES:,}: it would need "
                         f"about {mesh_memory(count) / 1e9:.0f} GB of memory to build and write (the limit "
                         f"keeps a job within about {mesh_memory(MAX_MESH_VERTICES) / 1e9:.0f} GB); "
                         "lower `samples`")
    if base is not None:
        base = check_real(base, "base")

    xs = refined_axis(spline.x, samples)
    ys = refined_axis(spline.y, samples)
    s, sx, sy = spline.value_and_gradient(xs[:, None], ys[None, :])
    if base is not None:
        lowest = float(s.min())
        if not base < lowest:
            raise ValueError(f"`base` = {base!r} must lie below the surface; its sampled "
                             f"minimum is {lowest!r}")

    surface_faces = 2 * (rows - 1) * (cols - 1)
    ring_size = 2 * (rows - 1) + 2 * (cols - 1)
    vertices = np.empty((count, 3))
    normals = np.empty((count, 3))
    faces = np.empty((surface_faces + (0 if base is None else 3 * ring_size), 3), dtype=np.int64)
    top = vertices[:rows * cols]
    grid = top.reshape(rows, cols, 3)
    grid[..., 0] = xs[:, None]
    grid[..., 1] = ys[None, :]
    grid[..., 2] = s
    unit = normals[:rows * cols].reshape(rows, cols, 3)
    inv = 1.0 / np.sqrt(1.0 + sx * sx + sy * sy)
    np.multiply(sx, -inv, out=unit[..., 0])
    np.multiply(sy, -inv, out=unit[..., 1])
    unit[..., 2] = inv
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
        walls = faces[surface_faces:surface_faces + 2 * ring_size].reshape(ring_size, 2, 3)
        walls[:, 0] = np.stack([ring, bottom, bottom[nxt]], axis=1)
        walls[:, 1] = np.stack([ring, bottom[nxt], ring[nxt]], axis=1)
        faces[surface_faces + 2 * ring_size:] = np.stack([np.full(ring_size, centre), bottom[nxt], bottom], axis=1)

    return trimesh.Trimesh(vertices=vertices, faces=faces, vertex_normals=normals,
                           process=False, validate=False)
