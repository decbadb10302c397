"""Exact mode: the spline itself as trimmed bicubic Bézier faces, a shell and a solid.

Every triangle of every cell becomes one face (``faces="triangle"``, the default): the
triangle's cubic written exactly as a bicubic ``Geom_BezierSurface`` over the cell
parameter square ``[0, 1]²`` (``u`` along x, ``v`` along y), trimmed by the triangle's
three edges.  Or every cell becomes one face (``faces="cell"``, half the faces): in the
cell's diagonal coordinates ``s = u − v``, ``t = u + v`` the cell's two cubics are the two
halves ``s <= 0`` and ``s >= 0`` of one bicubic ``Geom_BSplineSurface`` on ``[−1, 1] × [0, 2]``
with a double knot at ``s = 0`` (C¹ there, as the spline is across its diagonal), trimmed
by the cell's four edges; x and y are linear in ``(s, t)``, so the surface is the spline
itself (to rounding).  The topology is shared: one ``TopoDS_Vertex`` per grid node and one
``TopoDS_Edge`` per grid edge (horizontal, vertical, diagonal), carrying the
exact restriction of the surface (a cubic ``Geom_BezierCurve``) and, for
each adjacent face, a degree-1 ``Geom2d_BezierCurve`` on ``[0, 1]`` in that
face's ``(u, v)`` square, parametrised like the 3-D curve; interior edges are
marked G1 between their two faces (``BRep_Builder.Continuity``).  The B-rep is
put together with ``BRep_Builder`` (:mod:`._builder`: no sewing, no tolerance
growth); :func:`make_solid` adds the walls and base.
"""

from __future__ import annotations

import numpy as np
from OCP.Geom import Geom_BezierSurface, Geom_BSplineSurface
from OCP.Geom2d import Geom2d_BezierCurve
from OCP.GeomAbs import GeomAbs_G1
from OCP.gp import gp_Pnt
from OCP.TColgp import TColgp_Array2OfPnt
from OCP.TopoDS import TopoDS_Shell, TopoDS_Solid

from trispline_core import TriSpline
from trispline_core.evaluator.geometry import edge_control_points, patch_control_points

from ..shapes import ShapeLike, occ_shape
from ..splines import check_height_field
from ._builder import (
    FW,
    RV,
    Brep,
    Curve,
    bezier_curve,
    bezier_curve2d,
    close_with_walls,
    gc_paused,
    int_array,
    real_array,
)
from ._validation import check_base, check_spline
from .measured import MeasuredShell, MeasuredSolid, measured

__all__ = [
    "make_shell",
    "make_solid",
    "cut_solid",
    "check_exact_size",
    "build_exact",
    "grid_topology",
    "add_faces",
    "MAX_EXACT_FACES",
    "FACES",
    "check_faces",
    "exact_faces",
    "add_cell_faces",
    "add_surface_faces",
    "cell_control_points",
]

#: Largest number of faces (``2 m n``, two triangles per cell) an exact B-rep may have.
#: Beyond it :func:`make_shell` and :func:`make_solid` refuse before allocating anything:
#: an OCC face costs a few kilobytes and booleans on 10⁵ faces take minutes.  Use
#: :func:`make_bspline_solid` or a mesh for larger grids.
MAX_EXACT_FACES = 200_000

#: The exact faces' layouts (``faces=``): one trimmed Bézier face per triangle, or one trimmed
#: B-spline face per cell (half the faces and a third fewer edges; STEP bytes about the same,
#: booleans faster: ``benchmarks/bench_compact.py --step``).
FACES = ("triangle", "cell")

#: How :func:`check_exact_size` words a refusal for callers of the Python API.
_TOO_MANY_FACES = (
    "`spline` has {m}×{n} cells, i.e. {faces} exact faces, more than "
    "MAX_EXACT_FACES = {limit}; use make_bspline_solid (surface='bspline') or a mesh instead"
)


def check_faces(value, name: str = "faces") -> str:
    """``value`` if it is one of :data:`FACES`, else ValueError naming ``name``."""
    if not isinstance(value, str) or value not in FACES:
        raise ValueError(f"unknown `{name}` {value!r}; choose one of " + ", ".join(repr(f) for f in FACES))
    return value


def exact_faces(cells: tuple[int, int], faces: str = "triangle") -> int:
    """How many faces the exact surface of a grid of ``cells`` has: ``2 m n`` triangles or ``m n`` cells."""
    m, n = cells
    return (2 if check_faces(faces) == "triangle" else 1) * m * n


def check_exact_size(spline: TriSpline, message: str = _TOO_MANY_FACES, faces: str = "triangle") -> None:
    """ValueError if an exact B-rep of ``spline`` would have more than :data:`MAX_EXACT_FACES` faces.

    ``message`` is formatted with ``m``, ``n`` (cells), ``faces`` and ``limit``,
    so that the command line can word the same refusal in terms of its options.
    """
    m, n = spline.cells
    count = exact_faces((m, n), faces)
    if count > MAX_EXACT_FACES:
        raise ValueError(message.format(m=m, n=n, faces=count, limit=MAX_EXACT_FACES))


# ---------------------------------------------------------------------------- exact surface
def _unit_pcurves() -> dict[str, Geom2d_BezierCurve]:
    """The five degree-1 pcurves of the cell square on ``[0, 1]``.

    Every face has its own pcurve entry on each of its edges, but the five
    ``Geom2d`` objects are shared (OCC treats geometry as immutable and
    replaces, never edits, a pcurve); this saves ~0.3 s per 10⁴ faces.
    """
    return {
        "v=0": bezier_curve2d([(0, 0), (1, 0)]),
        "v=1": bezier_curve2d([(0, 1), (1, 1)]),
        "u=0": bezier_curve2d([(0, 0), (0, 1)]),
        "u=1": bezier_curve2d([(1, 0), (1, 1)]),
        "u=v": bezier_curve2d([(0, 0), (1, 1)]),
    }


def build_exact(spline: TriSpline, brep: Brep, shell: TopoDS_Shell, grid: dict | None = None, faces: str = "triangle"):
    """Add the exact faces to ``shell`` (``2 m n`` triangles, or ``m n`` cells with
    ``faces='cell'``); return the boundary for the walls.

    Boundary: ``(corner vertices, corner points, sides)`` where ``sides[k]`` lists
    ``(edge, along, Curve)`` from corner k to corner k+1 (corners counter-clockwise
    from ``(x_0, y_0)``), ``along`` telling whether the edge runs that way.
    ``grid``, if given, receives the topology: vertices ``V[i][j]``, edges
    ``H[i][j]``, ``Ve[i][j]``, ``D[i][j]``, faces ``F[i][j][tri]``, node points and
    the edge poles (with ``faces='cell'``, ``D`` is None and ``F[i][j]`` the cell's face).
    """
    m, n = spline.cells
    horiz, vert, diag = edge_control_points(spline)
    nodes = np.stack(np.broadcast_arrays(spline.x[:, None], spline.y[None, :], spline.z), axis=-1).tolist()
    V, H, Ve, D, F = add_surface_faces(brep, shell, spline, nodes, horiz, vert, diag, faces)
    if grid is not None:
        grid.update(V=V, H=H, Ve=Ve, D=D, F=F, nodes=nodes, horiz=horiz, vert=vert)
    corners_v = [V[0][0], V[m][0], V[m][n], V[0][n]]
    corners_p = np.array([nodes[0][0], nodes[m][0], nodes[m][n], nodes[0][n]])
    sides = [
        [(H[i][0], True, Curve(horiz[i, 0])) for i in range(m)],
        [(Ve[m][j], True, Curve(vert[m, j])) for j in range(n)],
        [(H[i][n], False, Curve(horiz[i, n])) for i in range(m - 1, -1, -1)],
        [(Ve[0][j], False, Curve(vert[0, j])) for j in range(n - 1, -1, -1)],
    ]
    return corners_v, corners_p, sides


def add_surface_faces(
    brep: Brep,
    shell: TopoDS_Shell,
    spline: TriSpline,
    nodes: list,
    horiz,
    vert,
    diag,
    faces: str = "triangle",
    periodic: tuple[bool, bool] = (False, False),
):
    """The shared vertices and edges of :func:`grid_topology` and the exact faces on them, added to
    ``shell``: ``(V, H, Ve, D, F)``.  One face per triangle (:func:`add_faces`; a height field's
    poles from its x and y, a surface through 3-D points' its own) or per cell
    (:func:`add_cell_faces`, ``D`` None)."""
    if check_faces(faces) == "cell":
        V, H, Ve, D = grid_topology(brep, nodes, horiz, vert, None, periodic)
        return V, H, Ve, D, add_cell_faces(brep, shell, cell_control_points(spline), H, Ve, periodic)
    V, H, Ve, D = grid_topology(brep, nodes, horiz, vert, diag, periodic)
    poles = spline.bicubic_control_points() if spline.value_shape == (3,) else patch_control_points(spline)
    return V, H, Ve, D, add_faces(brep, shell, poles, H, Ve, D, periodic)


def grid_topology(brep: Brep, nodes: list, horiz, vert, diag, periodic: tuple[bool, bool] = (False, False)):
    """The shared vertices and edges of the triangulated grid: ``(V, H, Ve, D)``.

    ``nodes[i][j]`` the node points, ``horiz, vert, diag`` the edges' control points
    (:func:`~trispline_core.evaluator.geometry.edge_control_points`; ``diag`` None: no
    diagonal edges, ``D`` None, for one face per cell).  ``V[i][j]`` for
    ``i <= m, j <= n``; ``H[i][j]`` from node ``(i, j)`` to ``(i+1, j)``, ``Ve[i][j]`` to
    ``(i, j+1)``, ``D[i][j]`` to ``(i+1, j+1)``.
    A closed direction's last row (column) of vertices and edges *is* its first one
    (the same objects), so the seam is shared.
    """
    pu, pv = periodic
    m, n = len(horiz), len(vert[0])
    V = [[None] * (n + 1) for _ in range(m + 1)]
    for i in range(m if pu else m + 1):
        for j in range(n if pv else n + 1):
            V[i][j] = brep.vertex(nodes[i][j])
    if pv:
        for i in range(m if pu else m + 1):
            V[i][n] = V[i][0]
    if pu:
        V[m] = V[0]
    hl, vl = horiz.tolist(), vert.tolist()
    dl = None if diag is None else diag.tolist()
    H = [[None] * (n + 1) for _ in range(m)]
    for i in range(m):
        for j in range(n if pv else n + 1):
            H[i][j] = brep.edge(bezier_curve(hl[i][j]), V[i][j], V[i + 1][j], 0.0, 1.0)
        if pv:
            H[i][n] = H[i][0]
    Ve = [[None] * n for _ in range(m + 1)]
    for i in range(m if pu else m + 1):
        for j in range(n):
            Ve[i][j] = brep.edge(bezier_curve(vl[i][j]), V[i][j], V[i][j + 1], 0.0, 1.0)
    if pu:
        Ve[m] = Ve[0]
    if diag is None:  # one face per cell: no diagonal edges
        return V, H, Ve, None
    D = [[None] * n for _ in range(m)]
    for i in range(m):
        for j in range(n):
            D[i][j] = brep.edge(bezier_curve(dl[i][j]), V[i][j], V[i + 1][j + 1], 0.0, 1.0)
    return V, H, Ve, D


def add_faces(
    brep: Brep, shell: TopoDS_Shell, poles: np.ndarray, H, Ve, D, periodic: tuple[bool, bool] = (False, False)
) -> list:
    """Add one trimmed bicubic Bézier face per triangle to ``shell``; return ``F[i][j][tri]``.

    ``poles`` the control nets ``(m, n, 2, 4, 4, 3)`` (:func:`~trispline_core.evaluator.geometry.
    patch_control_points`, or a
    vector spline's own control points), ``H, Ve, D`` the edges of :func:`grid_topology`.
    Every interior edge, and the seam of a closed direction, is marked G1 between its
    two faces (``BRep_Builder.Continuity``).
    """
    m, n = len(D), len(D[0])
    pc = _unit_pcurves()
    nets = poles.tolist()
    b = brep.b
    F = [[[None, None] for _ in range(n)] for _ in range(m)]
    for i in range(m):
        for j in range(n):
            for tri in (0, 1):
                net = nets[i][j][tri]
                arr = TColgp_Array2OfPnt(1, 4, 1, 4)
                for p in range(4):
                    row = net[p]
                    for q in range(4):
                        arr.SetValue(p + 1, q + 1, gp_Pnt(*row[q]))
                surface = Geom_BezierSurface(arr)
                if tri == 0:  # triangle I: (0,0) -> (1,1) -> (0,1) -> (0,0)
                    loop = ((D[i][j], FW, pc["u=v"]), (H[i][j + 1], RV, pc["v=1"]), (Ve[i][j], RV, pc["u=0"]))
                else:  # triangle II: (0,0) -> (1,0) -> (1,1) -> (0,0)
                    loop = ((H[i][j], FW, pc["v=0"]), (Ve[i + 1][j], FW, pc["u=1"]), (D[i][j], RV, pc["u=v"]))
                face = F[i][j][tri] = brep.face(surface, loop)
                b.Add(shell, face)
    # record that S is G1 (tangent-continuous) across every interior edge (and closed seam)
    pu, pv = periodic
    for i in range(m):
        for j in range(n):
            b.Continuity(D[i][j], F[i][j][0], F[i][j][1], GeomAbs_G1)
            if j > 0 or pv:
                b.Continuity(H[i][j], F[i][j][1], F[i][j - 1][0], GeomAbs_G1)
            if i > 0 or pu:
                b.Continuity(Ve[i][j], F[i][j][0], F[i - 1][j][1], GeomAbs_G1)
    return F


_T = np.arange(4) / 3.0


def _bernstein(t: np.ndarray) -> np.ndarray:
    """The cubic Bernstein polynomials at ``t``: shape ``t.shape + (4,)``."""
    t = np.asarray(t, dtype=float)[..., None]
    k = np.arange(4)
    return np.array([1.0, 3.0, 3.0, 1.0]) * t**k * (1.0 - t) ** (3 - k)


#: Greville abscissae of the cell faces' knots: s on (−1⁴, 0², 1⁴), t on (0⁴, 2⁴).
_S_GREVILLE = np.array([-1.0, -2.0 / 3.0, -1.0 / 3.0, 1.0 / 3.0, 2.0 / 3.0, 1.0])
_T_GREVILLE = 2.0 * _T


def cell_control_points(spline: TriSpline) -> np.ndarray:
    """Each cell's two cubics as one C¹ bicubic B-spline net in space, ``(m, n, 6, 4, 3)``.

    Parameters ``s = u − v`` on knots ``(−1, −1, −1, −1, 0, 0, 1, 1, 1, 1)`` and ``t = u + v``
    on ``(0, 0, 0, 0, 2, 2, 2, 2)``, ``(u, v)`` the cell's unit square: the half ``s <= 0`` is
    triangle I (``v >= u``), ``s >= 0`` triangle II.  Each half's cubic is a bicubic in
    ``(s, t)`` (a cubic of ``(u, v)`` stays a cubic under a linear change of variables); its
    Bézier net follows from its values at the 4 × 4 points ``(s, t)`` of the thirds (exact
    for a bicubic), and the two nets share the column ``s = 0`` (the diagonal) and meet C¹
    there, so the junction pole is the mean of its neighbours and drops out (a double knot).
    x and y are linear in ``(s, t)``: their poles are their values at the Greville abscissae.
    A surface through 3-D points (a vector spline of 3 components) has all three components
    cubic, and each is treated as z is here.
    """
    c = spline.bicubic_control_points()  # (m, n, 2, 4, 4[, 3]): poles over (u, v) in [0, 1]²
    if c.ndim == 5:
        c = c[..., None]
    inverse = np.linalg.inv(_bernstein(_T))  # values at the thirds -> Bézier poles
    halves = []
    for tri, (s0, s1) in ((0, (-1.0, 0.0)), (1, (0.0, 1.0))):
        S, Tt = np.meshgrid(s0 + (s1 - s0) * _T, 2.0 * _T, indexing="ij")
        bu, bv = _bernstein((S + Tt) / 2.0), _bernstein((Tt - S) / 2.0)
        values = np.einsum("abp,abq,mnpqc->mnabc", bu, bv, c[:, :, tri], optimize=True)
        halves.append(np.einsum("ia,mnabc,jb->mnijc", inverse, values, inverse, optimize=True))
    poles = np.concatenate([halves[0][:, :, :3], halves[1][:, :, 1:]], axis=2)  # (m, n, 6, 4, components)
    if poles.shape[-1] == 3:  # 3-D points: every coordinate is a cubic
        return poles
    z = poles[..., 0]
    S, Tt = np.meshgrid(_S_GREVILLE, _T_GREVILLE, indexing="ij")
    u, v = (S + Tt) / 2.0, (Tt - S) / 2.0
    x, y = spline.x, spline.y
    xs = x[:-1, None, None, None] + np.diff(x)[:, None, None, None] * u
    ys = y[None, :-1, None, None] + np.diff(y)[None, :, None, None] * v
    return np.stack(np.broadcast_arrays(xs, ys, z), axis=-1)


def add_cell_faces(
    brep: Brep, shell: TopoDS_Shell, poles: np.ndarray, H, Ve, periodic: tuple[bool, bool] = (False, False)
) -> list:
    """Add one trimmed bicubic B-spline face per cell to ``shell``; return ``F[i][j]``.

    ``poles`` the nets ``(m, n, 6, 4, 3)`` of :func:`cell_control_points`, ``H, Ve`` the edges
    of :func:`grid_topology`; the cell's edges run in ``(s, t)`` from (0, 0) to (1, 1) (bottom),
    (1, 1) to (0, 2) (right), (−1, 1) to (0, 2) (top) and (0, 0) to (−1, 1) (left).  Interior
    edges, and the seam of a closed direction, are marked G1 between their two faces.
    """
    m, n = poles.shape[:2]
    pc = {
        "bottom": bezier_curve2d([(0, 0), (1, 1)]),
        "right": bezier_curve2d([(1, 1), (0, 2)]),
        "top": bezier_curve2d([(-1, 1), (0, 2)]),
        "left": bezier_curve2d([(0, 0), (-1, 1)]),
    }
    uk, um = real_array([-1.0, 0.0, 1.0]), int_array([4, 2, 4])
    vk, vm = real_array([0.0, 2.0]), int_array([4, 4])
    nets = poles.tolist()
    b = brep.b
    F = [[None] * n for _ in range(m)]
    for i in range(m):
        for j in range(n):
            net = nets[i][j]
            arr = TColgp_Array2OfPnt(1, 6, 1, 4)
            for p in range(6):
                row = net[p]
                for q in range(4):
                    arr.SetValue(p + 1, q + 1, gp_Pnt(*row[q]))
            surface = Geom_BSplineSurface(arr, uk, vk, um, vm, 3, 3)
            loop = (
                (H[i][j], FW, pc["bottom"]),
                (Ve[i + 1][j], FW, pc["right"]),
                (H[i][j + 1], RV, pc["top"]),
                (Ve[i][j], RV, pc["left"]),
            )
            F[i][j] = brep.face(surface, loop)
            b.Add(shell, F[i][j])
    pu, pv = periodic
    for i in range(m):
        for j in range(n):
            if j > 0 or pv:
                b.Continuity(H[i][j], F[i][j], F[i][j - 1], GeomAbs_G1)
            if i > 0 or pu:
                b.Continuity(Ve[i][j], F[i][j], F[i - 1][j], GeomAbs_G1)
    return F


# ---------------------------------------------------------------------------- public: exact
def make_shell(spline: TriSpline, *, faces: str = "triangle") -> MeasuredShell:
    """Exact C¹ OCC shell of ``spline``: one trimmed bicubic Bézier face per triangle.

    Parameters
    ----------
    spline : TriSpline
        At most ``MAX_EXACT_FACES / 2`` cells (``MAX_EXACT_FACES`` with ``faces='cell'``).
    faces : {'triangle', 'cell'}, optional
        One face per triangle (default), or one per cell (:func:`cell_control_points`):
        half the faces, no diagonal edges, the same surface.

    Returns
    -------
    MeasuredShell
        A ``TopoDS_Shell`` (:mod:`.measured`; ``deviation`` None: the faces are the
        spline itself): ``2 m n`` faces (triangle I then II of each cell, cells in
        ``i``-major order), ``(m+1)(n+1)`` vertices and ``m(n+1) + (m+1)n + mn``
        edges, all shared between neighbouring faces.  Face normals point up (+z).

    Raises
    ------
    ValueError
        If the grid is too large, or ``spline`` has vector values (a surface through
        3-D points is :func:`.points.make_point_shell`'s).

    Notes
    -----
    The face of triangle I (II) of cell ``(i, j)`` lies on the Bézier surface
    with poles ``(x_i + h p/3, y_j + k q/3, c_pq)``, ``c`` from
    :meth:`TriSpline.bicubic_control_points`, trimmed to ``v >= u``
    (``u >= v``).  The edge curves are the exact cubics whose control ordinates
    are the triangle's Bézier ordinates along that edge.  Since S is C¹, the
    normals of the two faces at an interior edge agree (to rounding).

    Examples
    --------
    >>> import numpy as np
    >>> from trispline_core import TriSpline
    >>> x = np.linspace(0, 1, 4); y = np.linspace(0, 1, 3)
    >>> s = TriSpline(x, y, np.add.outer(x ** 2, y))
    >>> from OCP.BRepCheck import BRepCheck_Analyzer
    >>> shell = make_shell(s)
    >>> BRepCheck_Analyzer(shell).IsValid()
    True
    """
    check_height_field(spline, "make_shell")
    check_spline(spline)
    check_exact_size(spline, faces=check_faces(faces))
    brep = Brep()
    shell = TopoDS_Shell()
    brep.b.MakeShell(shell)
    with gc_paused():
        build_exact(spline, brep, shell, faces=faces)
    shell.Closed(False)
    return measured(shell, None)


def make_solid(spline: TriSpline, base: float, *, faces: str = "triangle") -> MeasuredSolid:
    """Exact OCC solid under ``spline`` down to the plane ``z = base``.

    Parameters
    ----------
    spline : TriSpline
        At most ``MAX_EXACT_FACES / 2`` cells (``MAX_EXACT_FACES`` with ``faces='cell'``).
    base : float
        Height of the flat bottom; must lie strictly below the surface minimum
        (decided exactly, by Bernstein–Bézier subdivision).
    faces : {'triangle', 'cell'}, optional
        As for :func:`make_shell`.  With ``'cell'``, OCC's default volume integration
        (``BRepGProp.VolumeProperties_s`` without a tolerance, what CadQuery's ``Volume()``
        calls) is off by about 1e-7 relative on the trimmed B-spline faces; with a
        tolerance (``VolumeProperties_s(solid, props, 1e-9)``) it is exact.

    Returns
    -------
    MeasuredSolid
        A ``TopoDS_Solid`` (``deviation`` None): the shell of :func:`make_shell`
        closed by four planar side walls (bounded above by the very boundary edges
        of the surface) and a planar base; its volume is
        :func:`~trispline_core.evaluator.geometry.solid_volume` ``(spline, base)``.

    Raises
    ------
    ValueError
        If ``base`` is not finite or not below the surface, the grid is too large,
        or ``spline`` has vector values.

    Notes
    -----
    Interior edges are marked G1, so OCC sees one smooth top.  The solid works
    in CadQuery booleans (holes, cuts, intersections, unions) and STEP/BREP
    round trips, and OCC's ``shell``/offset works on the solid itself; after a
    boolean has trimmed the top it may not (it can return the trimmed faces plus
    one offset face): use :func:`.thicken.make_offset_solid` for the cavity.
    Fillets work on the base edges and along chains of wall/top edges up to the
    wall height, except through the corners ``(x_0, y_0)`` and ``(x_m, y_n)``,
    where the corner cell's diagonal ends at the corner vertex: there OCC fails
    ("command not done") for radii below about 0.2 of the corner cell and
    returns an invalid solid, without error, from about 0.8 of it (measured,
    ``tests/cad/brep/test_exact_fillets.py``).  On a vertical wall edge only with
    a radius small next to the corner cell.  With ``faces='cell'`` no diagonal ends at a
    corner and those chains fillet validly at every radius measured (0.1–0.8 of the cell);
    OCC's own ``shell``/offset is then right on trimmed parts too (``docs/shell_offset.md``).
    Check OCC's results with
    :func:`._validation.check_solid`.
    """
    check_height_field(spline, "make_solid")
    check_spline(spline)
    check_exact_size(spline, faces=check_faces(faces))
    base = check_base(spline, base)
    brep = Brep()
    shell = TopoDS_Shell()
    brep.b.MakeShell(shell)
    with gc_paused():
        boundary = build_exact(spline, brep, shell, faces=faces)
        return measured(close_with_walls(brep, shell, base, *boundary), None)


# ---------------------------------------------------------------------------- public: local cut
def _cell_range(nodes: np.ndarray, lo: float, hi: float, margin: int) -> tuple[int, int] | None:
    """Cells ``[a, b)`` covering ``[lo, hi]`` with ``margin`` more each side, or None if that leaves the grid."""
    a = int(np.searchsorted(nodes, lo, side="right")) - 1 - margin
    b = int(np.searchsorted(nodes, hi, side="left")) + margin
    if a < 0 or b > nodes.size - 1 or a >= b:
        return None
    return a, b


def _cut_everything(solid: TopoDS_Solid, tool) -> MeasuredSolid:
    """OCC's whole boolean ``solid − tool``: the one solid it holds, or its compound if it holds several."""
    from OCP.BRepAlgoAPI import BRepAlgoAPI_Cut
    from OCP.TopTools import TopTools_ListOfShape

    op = BRepAlgoAPI_Cut()
    args, tools = TopTools_ListOfShape(), TopTools_ListOfShape()
    args.Append(solid)
    tools.Append(tool)
    op.SetArguments(args)
    op.SetTools(tools)
    op.SetUseOBB(True)
    op.SetNonDestructive(True)
    op.Build()
    if not op.IsDone():
        raise ValueError("OCC's boolean cut failed")
    result = op.Shape()
    if _solids(result) == 1:
        from OCP.TopAbs import TopAbs_SOLID
        from OCP.TopExp import TopExp_Explorer

        result = TopExp_Explorer(result, TopAbs_SOLID).Current()
    return measured(result, None)


def cut_solid(spline: TriSpline, base: float, tool: ShapeLike, *, margin: int = 1) -> MeasuredSolid:
    """The exact solid of :func:`make_solid` minus ``tool``, the boolean done only where the tool is.

    The solid is built in two parts sharing their topology: the cells under the
    tool's bounding box (plus ``margin`` cells each side) closed by four inner
    walls, and the rest of the surface, walls and base (with a rectangular
    opening).  OCC cuts the small part (a few dozen faces instead of ``2 m n``);
    its faces, less the inner walls, join the rest along the untouched edges.
    A tool whose box (widened by the margin) leaves the grid is cut from the whole
    solid (``BRepAlgoAPI_Cut`` with oriented boxes, non-destructive).

    Parameters
    ----------
    spline, base
        As for :func:`make_solid`.
    tool : TopoDS_Shape, CadQuery Workplane or Shape, build123d shape, part or builder
        The solid to remove (a drill, a pocket, a box), in any form
        :func:`trispline_cad.shapes.occ_shape` takes.
    margin : int, optional
        Whole cells between the tool's box and the inner walls, ``>= 1``.

    Returns
    -------
    MeasuredSolid
        One solid (``deviation`` None): the join checked (the cut part valid, the
        inner walls and every edge along the opening kept), the rest valid by
        construction; or OCC's result of the whole boolean when the tool's box
        leaves the grid or the check fails (a ``MeasuredCompound`` if the tool cuts
        the solid apart).  Its volume is the solid's minus the removed part.
    """
    from OCP.Bnd import Bnd_Box
    from OCP.BRepBndLib import BRepBndLib
    from OCP.BRepCheck import BRepCheck_Analyzer
    from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE
    from OCP.TopExp import TopExp, TopExp_Explorer
    from OCP.TopoDS import TopoDS_Iterator
    from OCP.TopTools import TopTools_IndexedMapOfShape

    check_height_field(spline, "cut_solid")
    check_spline(spline)
    check_exact_size(spline)
    base = check_base(spline, base)
    tool = occ_shape(tool, "tool", "to cut with")
    box = Bnd_Box()
    BRepBndLib.Add_s(tool, box)
    xmin, ymin, _, xmax, ymax, _ = box.Get()
    cells_x = _cell_range(spline.x, xmin, xmax, margin)
    cells_y = _cell_range(spline.y, ymin, ymax, margin)
    if cells_x is None or cells_y is None:
        return _cut_everything(make_solid(spline, base), tool)
    (i0, i1), (j0, j1) = cells_x, cells_y
    brep = Brep()
    b = brep.b
    with gc_paused():
        top = TopoDS_Shell()
        b.MakeShell(top)
        g: dict = {}
        outer = build_exact(spline, brep, top, g)
        H, Ve, V, nodes, horiz, vert, F = g["H"], g["Ve"], g["V"], g["nodes"], g["horiz"], g["vert"], g["F"]
        del top  # its faces go to the two parts below
        rest, part = TopoDS_Shell(), TopoDS_Shell()
        b.MakeShell(rest)
        b.MakeShell(part)
        n = spline.cells[1]
        for i in range(spline.cells[0]):
            for j in range(n):
                for face in F[i][j]:
                    b.Add(part if i0 <= i < i1 and j0 <= j < j1 else rest, face)
        sides = [
            [(H[i][j0], True, Curve(horiz[i, j0])) for i in range(i0, i1)],
            [(Ve[i1][j], True, Curve(vert[i1, j])) for j in range(j0, j1)],
            [(H[i][j1], False, Curve(horiz[i, j1])) for i in range(i1 - 1, i0 - 1, -1)],
            [(Ve[i0][j], False, Curve(vert[i0, j])) for j in range(j1 - 1, j0 - 1, -1)],
        ]
        corners_v = [V[i0][j0], V[i1][j0], V[i1][j1], V[i0][j1]]
        corners_p = np.array([nodes[i0][j0], nodes[i1][j0], nodes[i1][j1], nodes[i0][j1]])
        inner: dict = {}
        small = close_with_walls(brep, part, base, corners_v, corners_p, sides, parts=inner)
        close_with_walls(brep, rest, base, *outer, holes=[inner["rims"]])
        result = _cut_everything(small, tool)
        shell = TopoDS_Shell()
        b.MakeShell(shell)
        it = TopoDS_Iterator(rest)
        while it.More():
            b.Add(shell, it.Value())
            it.Next()
        exp = TopExp_Explorer(result, TopAbs_FACE)
        walls = 0
        while exp.More():
            face = exp.Current()
            if any(face.IsSame(w) for w in inner["walls"]):
                walls += 1
            else:
                b.Add(shell, face)
            exp.Next()
        shell.Closed(True)
        solid = TopoDS_Solid()
        b.MakeSolid(solid)
        b.Add(solid, shell)
    # The rest is valid by construction; the join is, if the cut part is a valid solid that
    # kept the inner walls and every edge along the opening (checking the whole solid: 3.5 s at 100²).
    edges = TopTools_IndexedMapOfShape()
    TopExp.MapShapes_s(result, TopAbs_EDGE, edges)
    seam = [e for side in sides for e, _, _ in side] + [r[0] for r in inner["rims"]]
    if (
        walls != 4
        or not all(edges.Contains(e) for e in seam)
        or _solids(result) != 1
        or not BRepCheck_Analyzer(result).IsValid()
    ):
        return _cut_everything(make_solid(spline, base), tool)  # the tool reached an inner wall
    return measured(solid, None)


def _solids(shape) -> int:
    from OCP.TopAbs import TopAbs_SOLID
    from OCP.TopExp import TopExp_Explorer

    exp, count = TopExp_Explorer(shape, TopAbs_SOLID), 0
    while exp.More():
        count += 1
        exp.Next()
    return count
