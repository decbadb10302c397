"""Thin walls from a spline: the exact surface and its offset, built directly instead of by OCC's offset.

OCC's ``BRepOffsetAPI_MakeThickSolid`` (CadQuery ``shell``, build123d ``offset``)
handles the exact solid of :func:`~.exact.make_solid` as it is, but not always
after a boolean has trimmed it: with an elliptic cylinder cutting through the
Bézier faces it returns, for some cylinder sizes, the untouched faces plus one
offset face (no cavity, or a shell BRepCheck rejects), whatever the thickness
(0.5 to 3 mm, inward or outward), the surface type (Bézier or B-spline), the
G1 marks, the tolerances (1e-7 to 1e-4) or the extent of the faces' surfaces.
This module does not ask OCC to offset anything:

* :func:`offset_heights` — the offset surface ``P − d n`` as a height field
  ``g(x, y)`` on the grid's rectangle (foot points by a fixed-point iteration;
  refused where the offset folds over itself, ``d`` beyond the radius of
  curvature);
* :func:`make_offset_shell` — a bicubic B-spline surface within ``tolerance`` of
  ``g`` (its deviation measured like the B-spline mode's), cut into patches;
* :func:`thicken` — the sheet between the exact surface and its offset: exact
  Bézier faces on one side, the offset face on the other, four planar walls;
* :func:`make_offset_solid` — the solid under the offset surface down to a base
  (the core that hollowing removes: ``part.cut(core ∩ inner tool)``).

Each result is checked (:func:`check_solid`) before it is returned.
"""

from __future__ import annotations

import math

import numpy as np
from OCP.Geom import Geom_BSplineSurface, Geom_Plane
from OCP.Geom2d import Geom2d_Line
from OCP.gp import gp_Ax3, gp_Dir, gp_Dir2d, gp_Pnt, gp_Pnt2d
from OCP.TColgp import TColgp_Array2OfPnt
from OCP.TopoDS import TopoDS, TopoDS_Iterator, TopoDS_Shell, TopoDS_Solid
from scipy.interpolate import BSpline, make_interp_spline

from trispline_core import TriSpline
from trispline_core.evaluator.geometry import refined_axis

from ..checks import check_real, check_tolerance
from ._builder import (
    FW,
    RV,
    Brep,
    Curve,
    close_with_walls,
    gc_paused,
    int_array,
    knots_mults,
    pnt,
    real_array,
)
from ._builder import line_edge as _line
from ._builder import plane_coords as _plane_coords
from ._validation import check_base, check_solid, check_spline
from .exact import build_exact as _build_exact
from .exact import check_exact_size

__all__ = [
    "thicken",
    "make_offset_solid",
    "make_offset_shell",
    "offset_heights",
    "DEFAULT_TOLERANCE",
    "CELLS_PER_PATCH",
]

#: Default largest deviation of the offset face from the true offset surface.
DEFAULT_TOLERANCE = 1e-3

_MAX_ITERATIONS = 200  # fixed-point steps for the foot points
_SAMPLES_PER_SPAN = 4  # lattice steps per knot span when measuring the deviation
_SAFETY = 0.9  # accept a sampled deviation up to 0.9 tolerance
_MAX_POLES = 2_000_000

#: Grid cells per side of one B-spline patch of the offset surface (see :func:`_offset_faces`).
CELLS_PER_PATCH = 2


# ---------------------------------------------------------------------------- the offset surface
def offset_heights(spline: TriSpline, distance: float, xq, yq) -> np.ndarray:
    """Height ``g(x, y)`` of the offset surface ``{P − distance·n(P)}`` above the points ``(xq, yq)``.

    ``n`` is the upward unit normal of S, so ``distance > 0`` offsets below the
    surface (into the solid under it) and ``distance < 0`` above.  The foot
    point ``(u, v)`` of each query solves ``(u, v) + distance·∇S/w = (x, y)``,
    ``w = √(1 + |∇S|²)``, by fixed-point iteration (a contraction while
    ``|distance|`` is below the surface's radius of curvature); S is extended
    beyond the grid by its boundary cells' patches where a foot point falls
    outside.  Then ``g = S(u, v) − distance / w``.

    Raises
    ------
    ValueError
        If the iteration does not converge: the offset folds over itself.
    """
    x = np.asarray(xq, dtype=float)
    y = np.asarray(yq, dtype=float)
    u, v = x.copy(), y.copy()
    x0, x1, y0, y1 = spline.bounds
    step = 1e-13 * max(x1 - x0, y1 - y0, abs(distance))
    for _ in range(_MAX_ITERATIONS):
        z, sx, sy = spline.value_and_gradient(u, v, extrapolate=True)
        w = np.sqrt(1.0 + sx * sx + sy * sy)
        un, vn = x - distance * sx / w, y - distance * sy / w
        moved = max(float(np.abs(un - u).max(initial=0.0)), float(np.abs(vn - v).max(initial=0.0)))
        u, v = un, vn
        if not math.isfinite(moved) or moved > 10 * (x1 - x0 + y1 - y0):
            break
        if moved <= step:
            z, sx, sy = spline.value_and_gradient(u, v, extrapolate=True)
            return z - distance / np.sqrt(1.0 + sx * sx + sy * sy)
    raise ValueError(
        f"the offset at distance {distance!r} folds over itself: |distance| exceeds the surface's "
        "smallest radius of curvature somewhere; choose a thinner wall or a smoother surface"
    )


def _tensor_values(tx, ty, coef, xs, ys) -> np.ndarray:
    bx = BSpline.design_matrix(xs, tx, 3)
    by = BSpline.design_matrix(ys, ty, 3)
    return np.asarray((bx @ (by @ coef.T).T))


def _fit_offset(spline: TriSpline, distance: float, tolerance: float):
    """Tensor cubic interpolant of ``g`` on ever finer grids until within ``tolerance``: ``tx, ty, coef, dev``."""
    m, n = spline.cells
    refine = 1
    while True:
        sx, sy = refined_axis(spline.x, refine), refined_axis(spline.y, refine)
        values = offset_heights(spline, distance, sx[:, None], sy[None, :])
        along_x = make_interp_spline(sx, values, k=3, axis=0)
        both = make_interp_spline(sy, along_x.c, k=3, axis=1)
        tx, ty, coef = along_x.t, both.t, both.c.T  # coef: (Nx, Ny)
        lx = refined_axis(sx, _SAMPLES_PER_SPAN)
        ly = refined_axis(sy, _SAMPLES_PER_SPAN)
        truth = offset_heights(spline, distance, lx[:, None], ly[None, :])
        deviation = float(np.abs(_tensor_values(tx, ty, coef, lx, ly) - truth).max())
        if deviation <= _SAFETY * tolerance:
            return tx, ty, coef, deviation
        refine *= 2
        if (m * refine + 3) * (n * refine + 3) > _MAX_POLES:
            raise ValueError(
                f"the offset surface needs more than {_MAX_POLES} poles for `tolerance` = "
                f"{tolerance!r} (reached {deviation:.3g}); choose a larger tolerance"
            )


def _greville(t: np.ndarray, ends: tuple[float, float]) -> np.ndarray:
    g = (t[1:-3] + t[2:-2] + t[3:-1]) / 3.0
    g[0], g[-1] = ends
    return g


def _iso_curve(curve) -> Curve:
    """A ``Geom_BSplineCurve`` of OCC as a :class:`.Curve` (poles and knots), for pcurves on the walls."""
    poles = np.array([[p.X(), p.Y(), p.Z()] for p in (curve.Pole(r) for r in range(1, curve.NbPoles() + 1))])
    knots = np.array([curve.Knot(r) for r in range(1, curve.NbKnots() + 1)])
    mults = np.array([curve.Multiplicity(r) for r in range(1, curve.NbKnots() + 1)])
    return Curve(poles, (knots, mults))


def _breaks(nodes: np.ndarray, cells_per_patch: int) -> list[float]:
    idx = list(range(0, nodes.size - 1, cells_per_patch)) + [nodes.size - 1]
    return nodes[idx].tolist()


def _offset_faces(
    spline: TriSpline,
    distance: float,
    tolerance: float,
    brep: Brep,
    shell: TopoDS_Shell,
    cells_per_patch: int = CELLS_PER_PATCH,
):
    """Add the offset surface to ``shell`` as B-spline patches; return ``(deviation, boundary for the walls)``.

    One bicubic B-spline surface parametrised by ``(u, v) = (x, y)`` (poles at
    the Greville abscissae) is cut at every ``cells_per_patch``-th grid line into
    patches (``Segment``: exact) with shared iso-curve edges; normals point up.
    Small patches keep OCC's booleans fast: a tool near one patch no longer
    meets one face spanning the whole grid.  ``boundary`` is
    ``(corner vertices, corner points, sides)`` as for :func:`.close_with_walls`.
    """
    tx, ty, coef, deviation = _fit_offset(spline, distance, tolerance)
    x0, x1, y0, y1 = spline.bounds
    gx, gy = _greville(tx, (x0, x1)), _greville(ty, (y0, y1))
    arr = TColgp_Array2OfPnt(1, gx.size, 1, gy.size)
    for i, (xi, row) in enumerate(zip(gx.tolist(), coef.tolist()), 1):
        for j, (yj, c) in enumerate(zip(gy.tolist(), row), 1):
            arr.SetValue(i, j, gp_Pnt(xi, yj, c))
    (kx, mx), (ky, my) = knots_mults(tx), knots_mults(ty)
    surface = Geom_BSplineSurface(arr, real_array(kx), real_array(ky), int_array(mx), int_array(my), 3, 3)
    # what OCC evaluates, against the true offset, at scattered points (guards the pole layout)
    rng = np.random.default_rng(0)
    px, py = rng.uniform(x0, x1, 400), rng.uniform(y0, y1, 400)
    occ = np.array([surface.Value(a, b).Z() for a, b in zip(px.tolist(), py.tolist())])
    deviation = max(deviation, float(np.abs(occ - offset_heights(spline, distance, px, py)).max()))

    X, Y = _breaks(spline.x, cells_per_patch), _breaks(spline.y, cells_per_patch)
    P, Q = len(X) - 1, len(Y) - 1
    points = [[surface.Value(xa, yb) for yb in Y] for xa in X]
    V = [[brep.vertex((p.X(), p.Y(), p.Z())) for p in row] for row in points]
    uiso = [surface.UIso(xa) for xa in X]  # curves x = X[a], parameter y
    viso = [surface.VIso(yb) for yb in Y]  # curves y = Y[b], parameter x
    H = [[brep.edge(viso[b], V[a][b], V[a + 1][b], X[a], X[a + 1]) for b in range(Q + 1)] for a in range(P)]
    E = [[brep.edge(uiso[a], V[a][b], V[a][b + 1], Y[b], Y[b + 1]) for b in range(Q)] for a in range(P + 1)]
    for a in range(P):
        for b in range(Q):
            patch = surface.Copy()
            patch.Segment(X[a], X[a + 1], Y[b], Y[b + 1])
            loop = (
                (H[a][b], FW, Geom2d_Line(gp_Pnt2d(0.0, Y[b]), gp_Dir2d(1.0, 0.0))),
                (E[a + 1][b], FW, Geom2d_Line(gp_Pnt2d(X[a + 1], 0.0), gp_Dir2d(0.0, 1.0))),
                (H[a][b + 1], RV, Geom2d_Line(gp_Pnt2d(0.0, Y[b + 1]), gp_Dir2d(1.0, 0.0))),
                (E[a][b], RV, Geom2d_Line(gp_Pnt2d(X[a], 0.0), gp_Dir2d(0.0, 1.0))),
            )
            brep.b.Add(shell, brep.face(patch, loop))
    corners_v = [V[0][0], V[P][0], V[P][Q], V[0][Q]]
    corners_p = np.array([[p.X(), p.Y(), p.Z()] for p in (points[0][0], points[P][0], points[P][Q], points[0][Q])])
    c_bottom, c_top = _iso_curve(viso[0]), _iso_curve(viso[Q])
    c_left, c_right = _iso_curve(uiso[0]), _iso_curve(uiso[P])
    sides = [
        [(H[a][0], True, c_bottom) for a in range(P)],
        [(E[P][b], True, c_right) for b in range(Q)],
        [(H[a][Q], False, c_top) for a in range(P - 1, -1, -1)],
        [(E[0][b], False, c_left) for b in range(Q - 1, -1, -1)],
    ]
    return deviation, (corners_v, corners_p, sides)


def make_offset_shell(
    spline: TriSpline, distance: float, tolerance: float = DEFAULT_TOLERANCE
) -> tuple[TopoDS_Shell, float]:
    """The offset surface of ``spline`` at ``distance`` (> 0: below) as a shell of B-spline patches over the grid.

    Returns ``(shell, deviation)``, the deviation being the measured max vertical
    distance between the patches and the true offset (:func:`offset_heights`), on a
    lattice of 4 steps per knot span (the grid lines included) and at 400
    scattered points evaluated by OCC.  Normals point up.
    """
    check_spline(spline)
    distance = _check_distance(distance, "distance")
    tolerance = check_tolerance(tolerance)
    brep = Brep()
    shell = TopoDS_Shell()
    brep.b.MakeShell(shell)
    with gc_paused():
        deviation, _ = _offset_faces(spline, distance, tolerance, brep, shell)
    shell.Closed(False)
    return shell, deviation


# ---------------------------------------------------------------------------- solids
def _check_distance(value, name: str) -> float:
    value = check_real(value, name)
    if value == 0:
        raise ValueError(f"`{name}` must not be 0")
    return value


def _add_all(brep: Brep, shell: TopoDS_Shell, faces: TopoDS_Shell) -> None:
    it = TopoDS_Iterator(faces)
    while it.More():
        brep.b.Add(shell, it.Value())
        it.Next()


def _add_reversed(brep: Brep, shell: TopoDS_Shell, faces: TopoDS_Shell) -> None:
    it = TopoDS_Iterator(faces)
    while it.More():
        brep.b.Add(shell, TopoDS.Face_s(it.Value()).Reversed())
        it.Next()


def _walls(brep: Brep, shell: TopoDS_Shell, lower, upper) -> None:
    """Four planar walls between the ``lower`` and ``upper`` boundaries ``(corner vertices, points, sides)``."""
    zdir = np.array([0.0, 0.0, 1.0])
    lv, lp, lsides = lower
    uv_, up, usides = upper
    posts = [_line(brep, lp[k], up[k], lv[k], uv_[k]) for k in range(4)]
    for k in range(4):
        k1 = (k + 1) % 4
        origin = lp[k]
        xdir = lp[k1] - lp[k]
        xdir[2] = 0.0
        width = float(np.linalg.norm(xdir))
        xdir /= width
        normal = np.cross(xdir, zdir)  # outward
        plane = Geom_Plane(gp_Ax3(pnt(origin), gp_Dir(*normal.tolist()), gp_Dir(*xdir.tolist())))
        loop = []
        for edge, along, curve in lsides[k]:
            loop.append((edge, FW if along else RV, curve.curve2d(_plane_coords(curve.poles, origin, xdir, zdir))))
        up1 = _plane_coords(lp[k1], origin, xdir, zdir)
        loop.append((posts[k1][0], FW, Geom2d_Line(gp_Pnt2d(*up1.tolist()), gp_Dir2d(0.0, 1.0))))
        for edge, along, curve in reversed(usides[k]):
            loop.append((edge, RV if along else FW, curve.curve2d(_plane_coords(curve.poles, origin, xdir, zdir))))
        loop.append((posts[k][0], RV, Geom2d_Line(gp_Pnt2d(0.0, 0.0), gp_Dir2d(0.0, 1.0))))
        brep.b.Add(shell, brep.face(plane, loop))


def thicken(spline: TriSpline, thickness: float, tolerance: float = DEFAULT_TOLERANCE) -> tuple[TopoDS_Solid, float]:
    """A thin-walled solid: the exact surface of ``spline`` thickened by ``thickness`` along its normal.

    Parameters
    ----------
    spline : TriSpline
        At most ``MAX_EXACT_FACES / 2`` cells.
    thickness : float
        Wall thickness, measured along the surface normal: ``> 0`` below the
        surface (the spline is the top of the wall), ``< 0`` above it.
    tolerance : float, optional
        Largest deviation of the offset face from the true offset surface.

    Returns
    -------
    solid : OCP.TopoDS.TopoDS_Solid
        The exact trimmed Bézier faces of :func:`~.exact.make_shell`, the
        offset surface as B-spline patches of :data:`CELLS_PER_PATCH`² cells
        (both over the grid's rectangle) and four vertical planar walls; checked
        valid by BRepCheck.
    deviation : float
        Measured max vertical distance between the offset patches and the true
        offset surface (:func:`offset_heights`).

    Raises
    ------
    ValueError
        If ``thickness`` is 0 or not finite, the offset folds over itself (the
        thickness exceeds the surface's radius of curvature), or the grid is too
        large.

    Notes
    -----
    The walls are the planes of the grid's sides, so the sheet is the normal
    offset trimmed by them, as OCC's thick solid of the surface trimmed by a box
    would be.  Hollow a trimmed part with :func:`make_offset_solid`: the cavity is
    the core under the offset surface intersected with the tool shrunk by the same
    thickness (erosion distributes over intersection).
    """
    check_spline(spline)
    check_exact_size(spline)
    thickness = _check_distance(thickness, "thickness")
    tolerance = check_tolerance(tolerance)
    brep = Brep()
    shell = TopoDS_Shell()
    brep.b.MakeShell(shell)
    with gc_paused():
        offset = TopoDS_Shell()
        brep.b.MakeShell(offset)
        deviation, offset_boundary = _offset_faces(spline, thickness, tolerance, brep, offset)
        exact_faces = TopoDS_Shell()
        brep.b.MakeShell(exact_faces)
        cv, cp, sides = _build_exact(spline, brep, exact_faces)
        if thickness > 0:  # exact surface on top: its faces as built, the offset face upside down
            _add_all(brep, shell, exact_faces)
            _add_reversed(brep, shell, offset)
            _walls(brep, shell, offset_boundary, (cv, cp, sides))
        else:
            _add_reversed(brep, shell, exact_faces)
            _add_all(brep, shell, offset)
            _walls(brep, shell, (cv, cp, sides), offset_boundary)
        shell.Closed(True)
        solid = TopoDS_Solid()
        brep.b.MakeSolid(solid)
        brep.b.Add(solid, shell)
    return check_solid(solid, f"thicken(thickness={thickness!r})"), deviation


def make_offset_solid(
    spline: TriSpline, distance: float, base: float, tolerance: float = DEFAULT_TOLERANCE
) -> tuple[TopoDS_Solid, float]:
    """The solid under the offset surface of ``spline`` (at ``distance`` below it) down to ``z = base``.

    It is the core a shell operation removes: for a part ``make_solid(spline, b) ∩ T``
    hollowed by ``t`` with its bottom open, the cavity is
    ``make_offset_solid(spline, t, base) ∩ T_t`` with ``base < b`` and ``T_t`` the
    tool shrunk by ``t`` (for a vertical prism, its profile offset by ``-t``).

    Returns ``(solid, deviation)`` as :func:`make_offset_shell`: the offset
    patches, four planar walls and a planar base, checked valid.
    """
    check_spline(spline)
    distance = _check_distance(distance, "distance")
    tolerance = check_tolerance(tolerance)
    brep = Brep()
    with gc_paused():
        shell = TopoDS_Shell()
        brep.b.MakeShell(shell)
        deviation, boundary = _offset_faces(spline, distance, tolerance, brep, shell)
        base = check_real(base, "base")
        try:  # g >= min S - max(distance, 0), and the face is within `deviation` of g
            check_base(spline, base + max(distance, 0.0) + deviation)
        except ValueError:
            raise ValueError(
                f"`base` = {base!r} must lie below the offset surface: below the surface minimum "
                f"minus {max(distance, 0.0) + deviation:.6g}; choose a smaller base"
            ) from None
        solid = close_with_walls(brep, shell, base, *boundary)
    return check_solid(solid, f"make_offset_solid(distance={distance!r})"), deviation
