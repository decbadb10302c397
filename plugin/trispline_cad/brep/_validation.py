"""What both B-rep modes check: the spline's type, that the base lies below the surface, and results.

Whether the base is below the surface minimum is decided exactly, by
Bernstein–Bézier subdivision of the patches (:func:`surface_minimum_exceeds`).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from trispline_core import BB_INDICES, MONOMIAL_POWERS, TriSpline

from ..checks import MAX_BASE, check_real
from ..shapes import occ_shape

if TYPE_CHECKING:
    from OCP.TopoDS import TopoDS_Shape


def check_spline(spline) -> TriSpline:
    """``spline`` if it is a TriSpline, else TypeError."""
    if not isinstance(spline, TriSpline):
        raise TypeError(f"`spline` must be a trispline_core.TriSpline, got {type(spline).__name__}")
    if spline.value_shape:
        raise ValueError(f"`spline` has vector values (value shape {spline.value_shape}); solids, walls and "
                         "B-spline faces are built from height fields z = S(x, y): for a surface through 3-D "
                         "points use make_shell / make_brep (a shell, or a solid when closed in both directions)")
    return spline


def _lattice_matrix() -> np.ndarray:
    """``values = L @ ordinates``: a cubic's values at the 10 lattice points (a, b, c)/3."""
    lam = np.array(BB_INDICES, dtype=float) / 3.0
    out = np.empty((10, 10))
    for col, (a, b, c) in enumerate(BB_INDICES):
        coef = math.factorial(3) / (math.factorial(a) * math.factorial(b) * math.factorial(c))
        out[:, col] = coef * lam[:, 0] ** a * lam[:, 1] ** b * lam[:, 2] ** c
    return out


_FROM_LATTICE = np.linalg.inv(_lattice_matrix())
_CORNERS = [BB_INDICES.index(c) for c in ((3, 0, 0), (0, 3, 0), (0, 0, 3))]


def surface_minimum_exceeds(spline: TriSpline, base: float, max_depth: int = 40) -> tuple[bool, float]:
    """Whether ``min S > base``, decided exactly by Bernstein–Bézier subdivision.

    The ordinates of a cubic bound it from below on its triangle (convex hull)
    and its corner values from above.  Triangles whose lower bound is not above
    ``base`` are split into four (midpoint subdivision, ordinates recomputed
    from the 10 lattice values) until every bound clears ``base`` (True) or a
    corner value is ``<= base`` (False).  Returns also the smallest corner value
    seen (an upper bound of the minimum).
    """
    ords = spline.bezier_ordinates().reshape(-1, 10)
    upper = float(spline.z.min())
    if base >= upper:
        return False, upper
    if base < ords.min():
        return True, upper
    coef = spline.monomial_coefficients().reshape(-1, 10)
    keep = np.flatnonzero(ords.min(axis=1) <= base)
    owner = keep
    # reference triangle in (s, t): nodes (0, 0), (0, 1), (1, 1), for both triangle kinds
    tri = np.broadcast_to(np.array([[0.0, 0.0], [0.0, 1.0], [1.0, 1.0]]), (keep.size, 3, 2)).copy()
    lam = np.array(BB_INDICES, dtype=float) / 3.0
    for _ in range(max_depth):
        a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
        ab, bc, ca = (a + b) / 2, (b + c) / 2, (c + a) / 2
        tri = np.concatenate([np.stack(t, axis=1) for t in ((a, ab, ca), (ab, b, bc), (ca, bc, c), (ab, bc, ca))])
        owner = np.tile(owner, 4)
        pts = np.einsum("rk,tkd->trd", lam, tri)                   # (T, 10, 2) lattice points
        vals = np.zeros(pts.shape[:2])
        for r, (p, q) in enumerate(MONOMIAL_POWERS):
            vals += coef[owner, r][:, None] * pts[..., 0] ** p * pts[..., 1] ** q
        sub = vals @ _FROM_LATTICE.T
        upper = min(upper, float(sub[:, _CORNERS].min()))
        if base >= upper:
            return False, upper
        low = sub.min(axis=1) <= base
        if not low.any():
            return True, upper
        if low.sum() > 500_000:
            break
        tri, owner = tri[low], owner[low]
    return False, upper      # base is within rounding of the minimum


def check_solid(shape, what: str, volume: float | None = None, rel: float = 1e-4) -> TopoDS_Shape:
    """``shape`` if it is a valid solid (BRepCheck) of positive volume (near ``volume`` if given), else ValueError.

    The check the plugin makes on what it builds with OCC's help (``thicken``,
    ``make_offset_solid``); use it on the results of OCC's own operations too:
    a fillet or shell that OCC returns without error may be invalid, or may not
    have removed any volume.
    """
    from OCP.BRepCheck import BRepCheck_Analyzer
    from OCP.BRepGProp import BRepGProp
    from OCP.GProp import GProp_GProps
    shape = occ_shape(shape, "shape") or shape              # cadquery / build123d shapes, Workplanes
    if not BRepCheck_Analyzer(shape).IsValid():
        raise ValueError(f"{what}: OCC built an invalid solid (BRepCheck_Analyzer)")
    props = GProp_GProps()
    BRepGProp.VolumeProperties_s(shape, props)
    got = props.Mass()
    if not got > 0 or (volume is not None and abs(got - volume) > rel * abs(volume)):
        expected = "" if volume is None else f", expected {volume:.6g}"
        raise ValueError(f"{what}: the solid's volume is {got:.6g}{expected}")
    return shape


def check_base(spline: TriSpline, base) -> float:
    base = check_real(base, "base")
    if abs(base) > MAX_BASE:
        raise ValueError(f"`base` = {base!r} is beyond ±{MAX_BASE:g}: the solid's walls and volume would not be "
                         "finite; choose a base nearer the surface")
    below, upper = surface_minimum_exceeds(spline, base)
    if not below:
        raise ValueError(f"`base` = {base!r} must lie below the surface minimum (about {upper!r}); "
                         "choose a smaller base")
    return base
