"""B-spline mode: one bicubic ``Geom_BSplineSurface`` approximating the spline within a tolerance.

:func:`make_bspline_face` interpolates S on a refined grid with parameters
``(u, v) = (x, y)``; its deviation from S is measured on a dense lattice and the
grid is refined until it is within ``tolerance``.  :func:`make_bspline_solid`
cuts the same B-spline into faces of at most ``SPANS_PER_FACE`` knot spans each
way (:mod:`._bspline_patches`), so that OCC's default mass properties integrate
it correctly, and closes them with the walls and base of :mod:`._builder`.  Fewer
faces than the exact mode, so faster booleans; for the spline itself see
:mod:`.exact`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from OCP.Geom import Geom_BSplineSurface
from OCP.Geom2d import Geom2d_Line
from OCP.gp import gp_Dir2d, gp_Pnt, gp_Pnt2d
from OCP.TColgp import TColgp_Array2OfPnt
from OCP.TopoDS import TopoDS_Shell, TopoDS_Solid
from scipy.interpolate import BSpline, make_interp_spline

from trispline_core import TriSpline
from trispline_core.evaluator.geometry import refined_axis
from trispline_core.fitting.report import round_up

from ..checks import check_tolerance
from ..splines import check_height_field
from ._bspline_patches import SPANS_PER_FACE, Patches
from ._builder import FW, RV, Brep, Curve, close_with_walls, gc_paused, int_array, knots_mults, real_array
from ._validation import check_base, check_spline
from .measured import MeasuredFace, MeasuredShell, MeasuredSolid, measured

__all__ = [
    "DataCheck",
    "make_bspline_face",
    "make_bspline_shell",
    "make_bspline_solid",
    "bspline_solid_volume",
    "MAX_BSPLINE_POLES",
    "DEFAULT_TOLERANCE",
    "SPANS_PER_FACE",
]

#: Largest number of poles of the B-spline surface of :func:`make_bspline_face` (a smoothed
#: 344×403 DEM needs 1.25 M for a deviation of 1 m; about 100 MB in OCC).
MAX_BSPLINE_POLES = 2_000_000

#: Default largest deviation of the B-spline surface from the spline.
DEFAULT_TOLERANCE = 1e-3

_SAMPLES_PER_SPAN = 8  # lattice steps per knot span when measuring the deviation
_SAFETY = 0.9  # accept a sampled deviation up to 0.9 tolerance (the sample may miss ~1 %)
_BLOCK = 250_000  # lattice points evaluated at once


def _fit(spline: TriSpline, rx: int, ry: int):
    """Tensor not-a-knot cubic interpolant of S on the grid refined ``rx × ry`` times."""
    sx, sy = refined_axis(spline.x, rx), refined_axis(spline.y, ry)
    values = spline.grid(sx, sy)
    along_x = make_interp_spline(sx, values, k=3, axis=0)
    both = make_interp_spline(sy, along_x.c, k=3, axis=1)
    return along_x.t, both.t, both.c.T  # knots in x, knots in y, coefficients (Nx, Ny)


def _greville(t: np.ndarray, exact_ends: tuple[float, float]) -> np.ndarray:
    g = (t[1:-3] + t[2:-2] + t[3:-1]) / 3.0
    g[0], g[-1] = exact_ends
    return g


def _measure(spline: TriSpline, tx, ty, coef, per_cell: int) -> float:
    """max |B - S| on the lattice of ``per_cell`` steps per cell side.

    The lattice holds the nodes and points on every cell edge and diagonal
    (``u = v`` lattice points); it is evaluated in blocks of rows to bound memory.
    """
    qx, qy = refined_axis(spline.x, per_cell), refined_axis(spline.y, per_cell)
    # (Nx, len(qy)), C-contiguous: a transposed operand makes every block's sparse product copy it whole
    by_c = np.ascontiguousarray((BSpline.design_matrix(qy, ty, 3) @ coef.T).T)
    rows = max(1, _BLOCK // qy.size)
    worst = 0.0
    for start in range(0, qx.size, rows):
        block = qx[start : start + rows]
        fitted = BSpline.design_matrix(block, tx, 3) @ by_c
        worst = max(worst, float(np.abs(fitted - spline.grid(block, qy)).max()))
    return worst


def _bspline_surface(tx, ty, coef, spline: TriSpline) -> Geom_BSplineSurface:
    gx = _greville(tx, (spline.x[0], spline.x[-1]))
    gy = _greville(ty, (spline.y[0], spline.y[-1]))
    arr = TColgp_Array2OfPnt(1, gx.size, 1, gy.size)
    cl = coef.tolist()
    gyl = gy.tolist()
    for a, xa in enumerate(gx.tolist()):
        row = cl[a]
        for c, yc in enumerate(gyl):
            arr.SetValue(a + 1, c + 1, gp_Pnt(xa, yc, row[c]))
    kx, mx = knots_mults(tx)
    ky, my = knots_mults(ty)
    return Geom_BSplineSurface(arr, real_array(kx), real_array(ky), int_array(mx), int_array(my), 3, 3)


def _occ_deviation(values, spline: TriSpline, samples: int = 2000) -> float:
    """max |B - S| on up to ``samples`` points (cell centres and diagonal points); ``values(x, y)`` is B by OCC."""
    m, n = spline.cells
    rng = np.random.default_rng(0)
    i = rng.integers(0, m, samples)
    j = rng.integers(0, n, samples)
    u = rng.random(samples)
    v = np.where(rng.random(samples) < 0.5, u, rng.random(samples))  # half of them on diagonals
    x = spline.x[i] + np.diff(spline.x)[i] * u
    y = spline.y[j] + np.diff(spline.y)[j] * v
    return float(np.abs(values(x, y) - spline(x, y)).max())


def _surface_values(surface: Geom_BSplineSurface):
    return lambda x, y: np.array([surface.Value(a, b).Z() for a, b in zip(x.tolist(), y.tolist())])


def _exact_advice(m: int, n: int) -> str:
    """ ", the exact mode" where the exact mode takes this grid, else nothing."""
    from .exact import MAX_EXACT_FACES

    return ", the exact mode" if 2 * m * n <= MAX_EXACT_FACES else ""


@dataclass(frozen=True)
class DataCheck:
    """A B-spline part accepted by its deviation from the *data* rather than from the spline: the
    ``norm`` (``'rms'`` or ``'max'``) of ``B − z`` over the data points is at most ``tolerance``.

    ``x, y`` are the points' coordinates and ``z`` their values (NaN: no data), or with
    ``grid=True`` the axes of a data grid and its ``(len(x), len(y))`` values.  What
    :mod:`trispline_cad.parts` asks of the faces: the part within the tolerance at the data,
    measured there, so that the faces need no more refinement than the data call for.
    """

    x: np.ndarray
    y: np.ndarray
    z: np.ndarray
    norm: str
    tolerance: float
    grid: bool = False

    def deviation(self, tx, ty, coef) -> float:
        """The norm of ``B − z`` at the data for the B-spline ``(tx, ty, coef)`` (bicubic)."""
        rms, largest = self.deviations(tx, ty, coef)
        return rms if self.norm == "rms" else largest

    def deviations(self, tx, ty, coef) -> tuple[float, float]:
        """``(rms, max)`` of ``|B − z|`` at the data for the B-spline ``(tx, ty, coef)``."""
        if self.grid:
            values = (BSpline.design_matrix(self.x, tx, 3) @ coef) @ BSpline.design_matrix(self.y, ty, 3).T.toarray()
            r = (np.asarray(values) - self.z).ravel()
        else:
            from scipy.interpolate import NdBSpline

            r = NdBSpline((tx, ty), coef, 3)(np.c_[self.x, self.y]) - self.z
        r = r[np.isfinite(r)]
        if not r.size:
            return 0.0, 0.0
        return float(np.sqrt(np.mean(r**2))), float(np.abs(r).max())


def _approximate_for_data(spline: TriSpline, tolerance: float, check: DataCheck):
    """The B-spline of the coarsest refinement ``r = 1, 2, …`` whose part meets ``check`` at the
    data (and stays within ``tolerance`` of the spline); refused with the deviation measured at the
    finest refinement that fits, which a tolerance of at least that meets."""
    m, n = spline.cells
    bx, by = max(1, -(-3 // m)), max(1, -(-3 // n))
    r = 1
    while (m * bx * (r + 1) + 3) * (n * by * (r + 1) + 3) <= MAX_BSPLINE_POLES:
        r += 1
    r_max = r if (m * bx + 3) * (n * by + 3) <= MAX_BSPLINE_POLES else 0
    if r_max == 0:
        raise ValueError(
            f"`spline` has {m}×{n} cells, too many for one B-spline face of at most "
            f"MAX_BSPLINE_POLES = {MAX_BSPLINE_POLES} poles; use a mesh instead"
        )
    for r in range(1, r_max + 1):
        rx, ry = bx * r, by * r
        tx, ty, coef = _fit(spline, rx, ry)
        at_data = check.deviation(tx, ty, coef)
        if at_data <= check.tolerance:
            deviation = _measure(spline, tx, ty, coef, _SAMPLES_PER_SPAN * max(rx, ry))
            if deviation <= _SAFETY * tolerance:
                return tx, ty, coef, deviation
    raise ValueError(
        f"the B-spline faces cannot keep the part within {check.norm.upper()} {check.tolerance:.4g} of "
        f"the data with at most MAX_BSPLINE_POLES = {MAX_BSPLINE_POLES} poles: the finest refinement "
        f"that fits ({bx * r_max}×{by * r_max} per cell) deviates by {at_data:.4g} there; choose a "
        f"tolerance of at least {round_up(at_data)}{_exact_advice(m, n)}, or a mesh (.stl)"
    )


def _approximate(spline: TriSpline, tolerance: float, check: DataCheck | None = None):
    if check is not None:
        return _approximate_for_data(spline, tolerance, check)
    return _approximate_spline(spline, tolerance)


def _approximate_spline(spline: TriSpline, tolerance: float):
    """The bicubic interpolant of S on the coarsest refinement of its cells (``bx r × by r`` per cell,
    ``r = 1, 2, 3, …``) within ``tolerance``; every refinement that fits :data:`MAX_BSPLINE_POLES`
    may be tried, and a tolerance out of reach is refused with the deviation *measured* at the
    finest of them, so that the advice (a tolerance of at least that) is met there."""
    m, n = spline.cells
    bx, by = max(1, -(-3 // m)), max(1, -(-3 // n))  # at least 4 poles per direction

    def fits(r):
        return (m * bx * r + 3) * (n * by * r + 3) <= MAX_BSPLINE_POLES

    if not fits(1):
        raise ValueError(
            f"`spline` has {m}×{n} cells, too many for one B-spline face of at most "
            f"MAX_BSPLINE_POLES = {MAX_BSPLINE_POLES} poles; use a mesh instead"
        )
    low, high = 1, math.isqrt(MAX_BSPLINE_POLES) + 1  # fits(low), not fits(high)
    while high - low > 1:
        mid = (low + high) // 2
        low, high = (mid, high) if fits(mid) else (low, mid)
    r_max = low
    r, previous = 1, None
    while True:
        rx, ry = bx * r, by * r
        tx, ty, coef = _fit(spline, rx, ry)
        deviation = _measure(spline, tx, ty, coef, _SAMPLES_PER_SPAN * max(rx, ry))
        if not math.isfinite(deviation):
            raise ValueError(
                f"the B-spline approximation is not finite (deviation {deviation}): the surface's "
                f"values (|z| up to {float(np.abs(spline.z).max()):.3g}) are too large for floating "
                "point; rescale z"
            )
        if deviation <= _SAFETY * tolerance:
            return tx, ty, coef, deviation
        if r >= r_max:
            reach = deviation / _SAFETY
            raise ValueError(
                f"`tolerance` = {tolerance!r} cannot be reached with at most MAX_BSPLINE_POLES = "
                f"{MAX_BSPLINE_POLES} poles: the finest refinement that fits ({rx}×{ry} per cell) "
                f"deviates by {deviation:.4g}; choose a tolerance of at least {round_up(reach)}"
                f"{_exact_advice(m, n)}, or a mesh (.stl)"
            )
        # The interpolant's error falls like r^-p, p between 2 (S is C¹ only: the jumps of its second
        # derivatives) and 4 (a cubic); the next r from the decay seen so far, p = 2 before any.  When
        # even the fastest decay (p = 4, from 16 times below) cannot reach the tolerance at r_max, go
        # there at once: its measured deviation is what the refusal names (no passes in between).
        p = 2.0
        if previous is not None and previous[1] > deviation > 0:
            seen = math.log(previous[1] / deviation) / math.log(r / previous[0])
            p = min(4.0, max(2.0, seen))
        rounding = 64 * np.finfo(float).eps * float(np.abs(coef).max())
        hopeless = max(deviation / 16.0 * (r / r_max) ** 4, rounding) > _SAFETY * tolerance
        wanted = r_max if hopeless else math.ceil(r * (deviation / (_SAFETY * tolerance)) ** (1.0 / p))
        previous = (r, deviation)
        r = min(r_max, max(r + 1, wanted))


def _with_data(shape, check: DataCheck | None, tx, ty, coef):
    """``shape`` with ``data_deviation``: ``(rms, max)`` of its part's deviation at the data of ``check``
    (None without)."""
    shape.data_deviation = None if check is None else check.deviations(tx, ty, coef)
    return shape


def _build_bspline_face(spline: TriSpline, tolerance: float, brep: Brep, check: DataCheck | None = None):
    """The single face: ``(face, deviation, boundary for the walls, lowest pole)``."""
    tx, ty, coef, deviation = _approximate(spline, tolerance, check)
    surface = _bspline_surface(tx, ty, coef, spline)
    deviation = max(deviation, _occ_deviation(_surface_values(surface), spline))
    x0, x1, y0, y1 = spline.bounds
    gx = _greville(tx, (x0, x1))
    gy = _greville(ty, (y0, y1))
    kx, ky = knots_mults(tx), knots_mults(ty)
    # boundary curves: pole rows of the clamped surface, parametrised by x (or y)
    bottom = Curve(np.stack([gx, np.full_like(gx, y0), coef[:, 0]], axis=-1), kx)
    top = Curve(np.stack([gx, np.full_like(gx, y1), coef[:, -1]], axis=-1), kx)
    left = Curve(np.stack([np.full_like(gy, x0), gy, coef[0, :]], axis=-1), ky)
    right = Curve(np.stack([np.full_like(gy, x1), gy, coef[-1, :]], axis=-1), ky)
    corners_p = np.array([[x0, y0, coef[0, 0]], [x1, y0, coef[-1, 0]], [x1, y1, coef[-1, -1]], [x0, y1, coef[0, -1]]])
    cv = [brep.vertex(p) for p in corners_p]
    e_bottom = brep.edge(bottom.curve3d(), cv[0], cv[1], x0, x1)
    e_right = brep.edge(right.curve3d(), cv[1], cv[2], y0, y1)
    e_top = brep.edge(top.curve3d(), cv[3], cv[2], x0, x1)
    e_left = brep.edge(left.curve3d(), cv[0], cv[3], y0, y1)
    loop = (
        (e_bottom, FW, Geom2d_Line(gp_Pnt2d(0.0, y0), gp_Dir2d(1.0, 0.0))),
        (e_right, FW, Geom2d_Line(gp_Pnt2d(x1, 0.0), gp_Dir2d(0.0, 1.0))),
        (e_top, RV, Geom2d_Line(gp_Pnt2d(0.0, y1), gp_Dir2d(1.0, 0.0))),
        (e_left, RV, Geom2d_Line(gp_Pnt2d(x0, 0.0), gp_Dir2d(0.0, 1.0))),
    )
    face = brep.face(surface, loop)
    sides = [[(e_bottom, True, bottom)], [(e_right, True, right)], [(e_top, False, top)], [(e_left, False, left)]]
    return face, deviation, (cv, corners_p, sides), float(coef.min()), (tx, ty, coef)


def _build_patches(
    spline: TriSpline, tolerance: float, brep: Brep, per_face: int, check: DataCheck | None = None
) -> tuple[Patches, float]:
    """The same B-spline as :func:`_build_bspline_face`, cut into faces of ``<= per_face`` spans each way."""
    tx, ty, coef, deviation = _approximate(spline, tolerance, check)
    patches = Patches(tx, ty, coef, brep, per_face)
    return patches, max(deviation, _occ_deviation(patches.values, spline)), (tx, ty, coef)


def make_bspline_face(
    spline: TriSpline, tolerance: float = DEFAULT_TOLERANCE, *, check: DataCheck | None = None
) -> MeasuredFace:
    """One bicubic B-spline face approximating ``spline`` within ``tolerance``.

    Parameters
    ----------
    spline : TriSpline
    tolerance : float, optional
        Largest allowed ``|B(x, y) - S(x, y)|`` (vertical distance, an upper
        bound of the normal distance).

    Returns
    -------
    MeasuredFace
        A ``TopoDS_Face`` (:mod:`.measured`) on a ``Geom_BSplineSurface`` with
        parameters ``(u, v) = (x, y)`` exactly (its x and y poles are the Greville
        abscissae of the knots).  Its ``deviation`` is
        the measured ``max |B - S|``: on the lattice of ``8 r`` steps per cell
        side (8 per knot span; nodes, cell edges and diagonals included; ``r``
        the refinement), and on 2000 random points (half on diagonals)
        evaluated by OCC itself.  It is a sampled maximum; refinement stops
        only once it is below ``0.9 tolerance``, which covers what the sample
        may miss (about 1 % in tests).

    Notes
    -----
    B is the tensor not-a-knot cubic interpolant (C²) of S on the grid whose
    every cell is split ``r`` times in each direction.  S is only C¹ (its second
    derivatives jump across grid lines and diagonals), so the error decays like
    ``r⁻²``; ``r`` grows until the deviation is within ``0.9 tolerance``, or the
    pole count would exceed ``MAX_BSPLINE_POLES`` (ValueError).

    OCC's default mass properties (CadQuery's ``Area()``, ``Center()``) give one
    face at most 61 Gauss points per direction, too few for a face of more than
    ``SPANS_PER_FACE`` knot spans on rough data; :func:`make_bspline_solid` cuts
    this same surface into faces of at most that many spans.
    """
    check_height_field(spline, "make_bspline_face")
    check_spline(spline)
    tolerance = check_tolerance(tolerance)
    face, deviation, _, _, tck = _build_bspline_face(spline, tolerance, Brep(), check)
    return _with_data(measured(face, deviation), check, *tck)


def make_bspline_solid(
    spline: TriSpline,
    base: float,
    tolerance: float = DEFAULT_TOLERANCE,
    *,
    check: DataCheck | None = None,
    _spans_per_face: int | None = SPANS_PER_FACE,
) -> MeasuredSolid:
    """Solid under the B-spline of :func:`make_bspline_face`, cut into faces of a few knot spans, down to ``z = base``.

    Parameters
    ----------
    spline : TriSpline
    base : float
        z of the flat base: below the minimum of S and below every pole of the
        B-spline (whose convex hull bounds it).
    tolerance : float, optional
        Largest allowed ``|B(x, y) - S(x, y)|``, as in :func:`make_bspline_face`.
    check : DataCheck, optional
        Accept the coarsest refinement whose part meets this check at the data (its RMS or
        largest deviation from the data points) instead of the smallest one within ``tolerance``
        of the spline (which then only caps the deviation); what :mod:`trispline_cad.parts` uses.

    Returns
    -------
    MeasuredSolid
        A ``TopoDS_Solid`` of one closed shell: the top faces, four planar walls
        bounded above by the very edges of the top boundary, and the base.  Its
        ``deviation`` is the measured ``max |B - S|``, as in
        :func:`make_bspline_face` (the 2000 points evaluated by OCC are evaluated
        on the faces' own surfaces).

    Notes
    -----
    The top is the B-spline B of :func:`make_bspline_face`, cut at knots into
    faces of at most ``SPANS_PER_FACE`` (15) knot spans in each direction by
    knot insertion (the same function; see :mod:`._bspline_patches`).
    Neighbouring faces share their vertices and edges: one 3-D B-spline curve (a
    row of poles both surfaces hold exactly) and a line pcurve on each face; the
    edges are marked C² (B is C² there).  A B-spline of at most 15 spans each way
    stays one face.  OCC's default mass properties (CadQuery's ``Volume()``,
    ``Center()``, its ``<Z`` selectors) integrate a face with at most 61 Gauss
    points per direction, too few for the hundreds of spans of a rough terrain's
    single face; ``benchmarks/bench_bspline.py`` measures both.
    """
    check_height_field(spline, "make_bspline_solid")
    check_spline(spline)
    tolerance = check_tolerance(tolerance)
    base = check_base(spline, base)
    brep = Brep()
    if _spans_per_face is None:  # one face of every knot span (benchmarks compare with it)
        face, deviation, boundary, low, tck = _build_bspline_face(spline, tolerance, brep, check)
        faces = [face]
    else:
        with gc_paused():
            patches, deviation, tck = _build_patches(spline, tolerance, brep, _spans_per_face, check)
        faces = [f for row in patches.faces for f in row]
        boundary, low = patches.boundary, patches.lowest_pole
    if base >= low:  # the B-spline may dip below S by up to `deviation`
        raise ValueError(
            f"`base` = {base!r} must lie below the surface minimum: below S, and below the "
            f"lowest pole {low!r} of its B-spline approximation; choose a smaller base"
        )
    shell = TopoDS_Shell()
    brep.b.MakeShell(shell)
    for face in faces:
        brep.b.Add(shell, face)
    return _with_data(measured(close_with_walls(brep, shell, base, *boundary), deviation), check, *tck)


def make_bspline_shell(
    spline: TriSpline, tolerance: float = DEFAULT_TOLERANCE, *, check: DataCheck | None = None
) -> MeasuredShell:
    """The open surface of :func:`make_bspline_solid`: the B-spline cut into faces of at most
    ``SPANS_PER_FACE`` knot spans, sharing their edges, as one shell.

    What ``make_brep(spline, surface='bspline')`` (no base) returns, so that OCC's default
    ``Area()`` and ``Center()`` stay right on rough data (one face of hundreds of spans
    gets too few Gauss points, see :func:`make_bspline_face`).  Returns a
    ``TopoDS_Shell`` (one face when the B-spline has at most ``SPANS_PER_FACE`` spans each
    way) whose ``deviation`` is that of :func:`make_bspline_face`.
    """
    check_height_field(spline, "make_bspline_shell")
    check_spline(spline)
    tolerance = check_tolerance(tolerance)
    brep = Brep()
    with gc_paused():
        patches, deviation, tck = _build_patches(spline, tolerance, brep, SPANS_PER_FACE, check)
    shell = TopoDS_Shell()
    brep.b.MakeShell(shell)
    for row in patches.faces:
        for face in row:
            brep.b.Add(shell, face)
    shell.Closed(False)
    return _with_data(measured(shell, deviation), check, *tck)


def _real_sequence(seq) -> np.ndarray:
    return np.array([seq.Value(i) for i in range(seq.Lower(), seq.Upper() + 1)])


def bspline_solid_volume(solid: TopoDS_Solid, base: float) -> float:
    """Exact volume of a solid of :func:`make_bspline_solid`, from its B-spline coefficients.

    Every top face is a non-rational bicubic ``z = B(x, y)`` with x, y linear in the
    parameters (poles at the Greville abscissae), so ``∫∫ B dx dy = Σ c_ij w_i w_j`` with
    ``w_i = (t_{i+4} − t_i) / 4``; the walls and the base are planes.  Exact to rounding, and
    instant (OCC's adaptive integration to 1e-7 takes minutes on the 5594 faces of a DEM).
    """
    from OCP.BRep import BRep_Tool
    from OCP.TopAbs import TopAbs_FACE
    from OCP.TopExp import TopExp_Explorer
    from OCP.TopoDS import TopoDS

    total, umin, umax, vmin, vmax = 0.0, np.inf, -np.inf, np.inf, -np.inf
    faces = TopExp_Explorer(solid, TopAbs_FACE)
    while faces.More():
        surface = BRep_Tool.Surface_s(TopoDS.Face_s(faces.Current()))
        faces.Next()
        if not isinstance(surface, Geom_BSplineSurface):
            continue  # a wall or the base: a plane
        if surface.IsURational() or surface.IsVRational():
            raise ValueError("bspline_solid_volume takes the solids of make_bspline_solid (non-rational tops)")
        p, q = surface.UDegree(), surface.VDegree()
        nu, nv = surface.NbUPoles(), surface.NbVPoles()
        ku, kv = _real_sequence(surface.UKnotSequence()), _real_sequence(surface.VKnotSequence())
        z = np.array([[surface.Pole(i, j).Z() for j in range(1, nv + 1)] for i in range(1, nu + 1)])
        total += float(
            (ku[p + 1 : p + 1 + nu] - ku[:nu]) / (p + 1) @ z @ ((kv[q + 1 : q + 1 + nv] - kv[:nv]) / (q + 1))
        )
        u0, u1, v0, v1 = surface.Bounds()
        umin, umax, vmin, vmax = min(umin, u0), max(umax, u1), min(vmin, v0), max(vmax, v1)
    return total - base * (umax - umin) * (vmax - vmin)
