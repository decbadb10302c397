"""Exact B-rep of a surface through a grid of 3-D points: a vector :class:`~trispline_core.TriSpline`.

``interpolate(u, v, P, method="global")`` with points ``P`` of shape ``(m+1, n+1, 3)``
is a map ``(u, v) -> (x, y, z)`` whose three components are the paper's C¹ cubics
on the same triangulated parameter grid.  Each triangle is therefore one cubic
triangle in space, written exactly as a bicubic ``Geom_BezierSurface`` over its
cell square with 3-D poles (:meth:`TriSpline.bicubic_control_points`) and trimmed
by its three edges, like the height fields of :mod:`.exact`.  Vertices and edges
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
from OCP.BRepGProp import BRepGProp
from OCP.GProp import GProp_GProps
from OCP.TopoDS import TopoDS_Shell, TopoDS_Solid

from trispline_core import TriSpline

from ._builder import Brep, gc_paused
from .exact import MAX_EXACT_FACES, add_faces, edge_ordinates, grid_topology

__all__ = ["make_point_shell", "make_point_solid", "enclosed_volume"]


def _check_point_spline(spline) -> TriSpline:
    if not isinstance(spline, TriSpline):
        raise TypeError(f"`spline` must be a TriSpline, got {type(spline).__name__}")
    if spline.value_shape != (3,):
        raise ValueError("`spline` must have values of 3 components (a surface through a grid of points of "
                         f"shape (m+1, n+1, 3)); this one has value shape {spline.value_shape}: build a "
                         "height field with make_shell / make_solid instead")
    m, n = spline.cells
    if 2 * m * n > MAX_EXACT_FACES:
        raise ValueError(f"`spline` has {m}×{n} cells, i.e. {2 * m * n} exact faces, more than "
                         f"MAX_EXACT_FACES = {MAX_EXACT_FACES}: use fewer points (e.g. points[::2, ::2])")
    return spline


def _check_no_pole(spline: TriSpline, horiz, vert) -> None:
    """ValueError naming a line of equal points (a pole) or the first grid edge of (near) zero length."""
    scale = float(np.ptp(spline.z.reshape(-1, 3), axis=0).max()) or 1.0
    nodes = spline.z
    for axis, name, what in ((0, "u", "points[:, {}]"), (1, "v", "points[{}, :]")):
        spread = np.ptp(nodes, axis=axis).max(axis=-1)           # per line along this axis
        bad = np.flatnonzero(spread <= 1e-9 * scale)
        if bad.size:
            raise ValueError(f"{what.format(int(bad[0]))} are all one point (a pole: edges of zero length "
                             f"along {name}), which the exact B-rep does not support; end the grid at a small "
                             "circle around the pole (a cap) or leave that line out")
    for name, poles, index in (("u", horiz, "points[{0}, {1}] to points[{2}, {1}]"),
                               ("v", vert, "points[{0}, {1}] to points[{0}, {2}]")):
        length = np.linalg.norm(np.diff(poles, axis=-2), axis=-1).sum(axis=-1)
        bad = np.argwhere(length <= 1e-9 * scale)
        if bad.size:
            i, j = (int(a) for a in bad[0])
            where = index.format(i, j, (i + 1) if name == "u" else (j + 1))
            raise ValueError(f"the surface has an edge of zero length along {name} ({where}): a row of equal "
                             "points (a pole) is not supported by the exact B-rep; end the grid at a small "
                             "circle around the pole (a cap) or leave that row out")


def _build(spline: TriSpline, brep: Brep, shell: TopoDS_Shell) -> None:
    """The faces of :func:`exact.add_faces` on the shared vertices and edges of
    :func:`exact.grid_topology`, with 3-D poles and the seams of closed directions."""
    horiz, vert, diag = edge_ordinates(spline.bezier_ordinates())
    _check_no_pole(spline, horiz, vert)
    _, H, Ve, D = grid_topology(brep, spline.z.tolist(), horiz, vert, diag, spline.periodic)
    add_faces(brep, shell, spline.bicubic_control_points(), H, Ve, D, spline.periodic)


def make_point_shell(spline: TriSpline) -> TopoDS_Shell:
    """Exact OCC shell of a surface through 3-D points: one trimmed bicubic Bézier face per triangle.

    Parameters
    ----------
    spline : TriSpline
        Values of 3 components, ``interpolate(u, v, points, method="global", ...)``
        (``u, v`` e.g. from :func:`trispline_core.grid_parameters`); with
        ``periodic=`` the closed directions' seams are shared edges.

    Returns
    -------
    OCP.TopoDS.TopoDS_Shell
        ``2 m n`` faces; vertices and edges shared, interior and seam edges marked G1;
        closed when both directions are.

    Raises
    ------
    ValueError
        A row of equal points (a pole: edges of zero length), or too many cells.
    """
    _check_point_spline(spline)
    brep = Brep()
    shell = TopoDS_Shell()
    brep.b.MakeShell(shell)
    with gc_paused():
        _build(spline, brep, shell)
    shell.Closed(all(spline.periodic))
    return shell


def make_point_solid(spline: TriSpline) -> TopoDS_Solid:
    """The solid bounded by a surface closed in both directions (a torus-like shell), outward-facing.

    Raises ValueError unless ``spline.periodic == (True, True)``.
    """
    _check_point_spline(spline)
    if not all(spline.periodic):
        raise ValueError(f"a solid needs a surface closed in both directions; this one has "
                         f"periodic={spline.periodic}: fit it with periodic=(True, True), or use "
                         "make_point_shell for an open surface (and thicken it in your CAD tool)")
    shell = make_point_shell(spline)
    solid = TopoDS_Solid()
    b = BRep_Builder()
    b.MakeSolid(solid)
    b.Add(solid, shell)
    props = GProp_GProps()
    BRepGProp.VolumeProperties_s(solid, props)
    if props.Mass() < 0:                       # faces point inwards: turn the shell round
        solid = TopoDS_Solid()
        b.MakeSolid(solid)
        b.Add(solid, shell.Reversed())
    return solid


def enclosed_volume(spline: TriSpline) -> float:
    """Exact signed volume ``(1/3) ∬ S · (S_u × S_v) du dv`` enclosed by a closed vector spline.

    The integrand is a polynomial of degree 7 on each triangle, integrated exactly by a
    collapsed 5 × 5 Gauss rule; positive when ``S_u × S_v`` points outwards.
    """
    _check_point_spline(spline)
    if not all(spline.periodic):
        raise ValueError(f"the enclosed volume needs a surface closed in both directions; this one has "
                         f"periodic={spline.periodic}")
    g, w = np.polynomial.legendre.leggauss(5)
    g, w = 0.5 * (g + 1), 0.5 * w
    a, c = np.meshgrid(g, g, indexing="ij")
    wa = np.outer(w, w) * (1 - a)                       # Duffy: (s, t) = (a, c (1 − a)) on s + t <= 1
    s, t = a.ravel(), (c * (1 - a)).ravel()
    wa = wa.ravel()
    total = 0.0
    x, y = spline.x, spline.y
    for tri in (0, 1):
        # triangle I: u = s, v = s + t (v >= u); triangle II: v = s, u = s + t
        for i in range(len(x) - 1):
            h = x[i + 1] - x[i]
            ku = y[:-1, None] + np.diff(y)[:, None] * ((s + t) if tri == 0 else s)[None, :]
            uu = x[i] + h * (s if tri == 0 else s + t)
            U = np.broadcast_to(uu, ku.shape)
            val, du, dv = spline.value_and_gradient(U, ku)
            cross = np.cross(du, dv)
            jac = h * np.diff(y)[:, None]               # du dv = h k ds dt for both triangles
            total += float(np.sum(np.einsum("...c,...c->...", val, cross) * wa * jac))
    return total / 3.0
