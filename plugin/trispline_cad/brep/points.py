"""Exact B-rep of a surface through a grid of 3-D points: a vector :class:`~trispline_core.TriSpline`.

``interpolate(u, v, P, method="global")`` with points ``P`` of shape ``(m+1, n+1, 3)``
is a map ``(u, v) -> (x, y, z)`` whose three components are the paper's C¹ cubics
on the same triangulated parameter grid.  Each triangle is therefore one cubic
triangle in space, written exactly as a bicubic ``Geom_BezierSurface`` over its
cell square with 3-D poles (:meth:`TriSpline.bicubic_control_points`) and trimmed
by its three edges, like the height fields of :mod:`.exact`; with ``faces="cell"`` each
cell's two cubics are one trimmed bicubic B-spline face instead
(:func:`~.exact.cell_control_points`: half the faces, no diagonal edges, the same
surface).  Vertices and edges
are shared; with ``periodic=`` the seam's vertices and edges are shared too (no
free edges there) and every interior and seam edge is marked G1.

The surface is C¹ in ``(u, v)``; its normals agree across every edge wherever
``S_u × S_v`` does not vanish.  A row or column of equal points (a pole, e.g. the
tip of a sphere) makes edges of zero length, which this module refuses with a
ValueError: close a sphere-like shape by a small cap instead, or leave the pole out.
"""

from __future__ import annotations

import numpy as np
from OCP.BRep import BRep_Builder
from OCP.TopoDS import TopoDS_Shell, TopoDS_Solid

from trispline_core import TriSpline
from trispline_core.evaluator.geometry import edge_ordinates, enclosed_volume

from ..splines import check_point_spline
from ._builder import Brep, gc_paused
from .exact import MAX_EXACT_FACES, add_surface_faces, check_faces, exact_faces
from .measured import MeasuredShell, MeasuredSolid, measured

__all__ = ["make_point_shell", "make_point_solid"]


def _check_point_spline(spline, builder: str, faces: str = "triangle") -> TriSpline:
    check_point_spline(spline, builder)
    m, n = spline.cells
    count = exact_faces((m, n), faces)
    if count > MAX_EXACT_FACES:
        advice = "" if faces == "cell" else "faces='cell' (half the faces) or "
        raise ValueError(
            f"`spline` has {m}×{n} cells, i.e. {count} exact faces, more than "
            f"MAX_EXACT_FACES = {MAX_EXACT_FACES}: use {advice}fewer points (e.g. points[::2, ::2])"
        )
    return spline


def _check_no_pole(spline: TriSpline, horiz, vert) -> None:
    """ValueError naming a line of equal points (a pole) or the first grid edge of (near) zero length."""
    scale = float(np.ptp(spline.z.reshape(-1, 3), axis=0).max()) or 1.0
    nodes = spline.z
    for axis, name, what in ((0, "u", "points[:, {}]"), (1, "v", "points[{}, :]")):
        spread = np.ptp(nodes, axis=axis).max(axis=-1)  # per line along this axis
        bad = np.flatnonzero(spread <= 1e-9 * scale)
        if bad.size:
            raise ValueError(
                f"{what.format(int(bad[0]))} are all one point (a pole: edges of zero length "
                f"along {name}), which the exact B-rep does not support; end the grid at a small "
                "circle around the pole (a cap) or leave that line out"
            )
    for name, poles, index in (
        ("u", horiz, "points[{0}, {1}] to points[{2}, {1}]"),
        ("v", vert, "points[{0}, {1}] to points[{0}, {2}]"),
    ):
        length = np.linalg.norm(np.diff(poles, axis=-2), axis=-1).sum(axis=-1)
        bad = np.argwhere(length <= 1e-9 * scale)
        if bad.size:
            i, j = (int(a) for a in bad[0])
            where = index.format(i, j, (i + 1) if name == "u" else (j + 1))
            raise ValueError(
                f"the surface has an edge of zero length along {name} ({where}): a row of equal "
                "points (a pole) is not supported by the exact B-rep; end the grid at a small "
                "circle around the pole (a cap) or leave that row out"
            )


def _build(spline: TriSpline, brep: Brep, shell: TopoDS_Shell, faces: str = "triangle") -> None:
    """The faces of :func:`exact.add_surface_faces` with 3-D poles and the seams of closed directions."""
    horiz, vert, diag = edge_ordinates(spline.bezier_ordinates())
    _check_no_pole(spline, horiz, vert)
    add_surface_faces(brep, shell, spline, spline.z.tolist(), horiz, vert, diag, faces, spline.periodic)


def make_point_shell(spline: TriSpline, *, faces: str = "triangle") -> MeasuredShell:
    """Exact OCC shell of a surface through 3-D points: one trimmed bicubic Bézier face per triangle.

    Parameters
    ----------
    spline : TriSpline
        Values of 3 components, ``interpolate(u, v, points, method="global", ...)``
        (``u, v`` e.g. from :func:`trispline_core.grid_parameters`); with
        ``periodic=`` the closed directions' seams are shared edges.
    faces : {'triangle', 'cell'}, optional
        One face per triangle (default), or one trimmed B-spline face per cell: half the
        faces, no diagonal edges, the same surface.

    Returns
    -------
    MeasuredShell
        A ``TopoDS_Shell`` (``deviation`` None: exact faces) of ``2 m n`` faces (``m n`` cells);
        vertices and edges shared, interior and seam edges marked G1; closed when
        both directions are (its solid is :func:`make_point_solid`).

    Raises
    ------
    ValueError
        A row of equal points (a pole: edges of zero length), too many cells, or
        a height field (scalar values: :func:`~.exact.make_shell` builds those).
    """
    faces = check_faces(faces)
    _check_point_spline(spline, "make_point_shell", faces)
    brep = Brep()
    shell = TopoDS_Shell()
    brep.b.MakeShell(shell)
    with gc_paused():
        _build(spline, brep, shell, faces)
    shell.Closed(all(spline.periodic))
    return measured(shell, None)


def make_point_solid(spline: TriSpline, *, faces: str = "triangle") -> MeasuredSolid:
    """The solid bounded by a surface closed in both directions (a torus-like shell), outward-facing.

    Returns a ``TopoDS_Solid`` (``deviation`` None); its exact volume is
    :func:`~trispline_core.evaluator.geometry.enclosed_volume` ``(spline)``.  ``faces`` as in
    :func:`make_point_shell`.  Raises ValueError unless ``spline.periodic == (True, True)``.
    """
    faces = check_faces(faces)
    _check_point_spline(spline, "make_point_solid", faces)
    if not all(spline.periodic):
        raise ValueError(
            f"a solid needs a surface closed in both directions; this one has "
            f"periodic={spline.periodic}: fit it with periodic=(True, True), or use "
            "make_point_shell for an open surface (and thicken it in your CAD tool)"
        )
    shell = make_point_shell(spline, faces=faces)
    solid = TopoDS_Solid()
    b = BRep_Builder()
    b.MakeSolid(solid)
    b.Add(solid, shell)
    # the faces' normals are S_u × S_v (cell faces: S_s × S_t = ½ S_u × S_v), whose sign the exact
    # enclosed volume gives without OCC's quadrature of every face (a quarter of the build)
    if enclosed_volume(spline) < 0:  # faces point inwards: turn the shell round
        solid = TopoDS_Solid()
        b.MakeSolid(solid)
        b.Add(solid, shell.Reversed())
    return measured(solid, None)
