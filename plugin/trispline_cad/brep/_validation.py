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
from ..shapes import ShapeLike, occ_shape

if TYPE_CHECKING:
    from OCP.TopoDS import TopoDS_Shape


def check_spline(spline) -> TriSpline:
    """``spline`` if it is a TriSpline, else TypeError."""
    if not isinstance(spline, TriSpline):
        raise TypeError(f"`spline` must be a trispline_core.TriSpline, got {type(spline).__name__}")
    if spline.value_shape:
        raise ValueError(
            f"`spline` has vector values (value shape {spline.value_shape}); solids, walls and "
            "B-spline faces are built from height fields z = S(x, y): for a surface through 3-D "
            "points use make_shell / make_brep (a shell, or a solid when closed in both directions)"
        )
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
        pts = np.einsum("rk,tkd->trd", lam, tri)  # (T, 10, 2) lattice points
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
    return False, upper  # base is within rounding of the minimum


#: What check_solid tells a user whose framework shell/offset of a trispline part failed.
SHELL_ADVICE = (
    "OCC's thick-solid offset (CadQuery Workplane.shell, build123d offset/Solid.offset_3d) gets "
    "trispline parts wrong; hollow them with the plugin instead: in CadQuery "
    '`part.faces("<Z").trishell(-t)` on the Workplane chain that called .trispline(...), in build123d '
    "`build123d_trishell(part, -t, spline=..., base=...)` (trispline_cad), or "
    "trispline_cad.brep.hollow.hollow(spline, t, base, part); or build the part with one exact face per "
    "cell (faces='cell', e.g. .trispline(..., faces='cell')), on which OCC's own offset was right in "
    "every case measured (docs/shell_offset.md)"
)


def _volume(shape) -> float:
    from OCP.BRepGProp import BRepGProp
    from OCP.GProp import GProp_GProps

    props = GProp_GProps()
    BRepGProp.VolumeProperties_s(shape, props)
    return props.Mass()


def _step_round_trip(shape):
    """``shape`` written to a temporary STEP file and read back (the plugin's writer and reader)."""
    import tempfile
    from pathlib import Path

    from ..files import export, read_step

    with tempfile.TemporaryDirectory(prefix="trispline_check_") as folder:
        path = Path(folder) / "check.step"
        export(shape, path)
        return read_step(path)


def check_solid(
    shape: ShapeLike,
    what: str = "solid",
    volume: float | None = None,
    rel: float = 1e-4,
    *,
    step: bool | None = None,
    shelled_from: ShapeLike | None = None,
    thickness: float | None = None,
) -> TopoDS_Shape:
    """``shape`` if it is a valid solid (BRepCheck) of positive volume (near ``volume`` if given), else ValueError.

    The check the plugin makes on what it builds with OCC's help (``thicken``,
    ``make_offset_solid``, ``hollow``); use it on the results of OCC's own operations
    too: a fillet or shell that OCC returns without error may be invalid, may not
    survive a STEP file, or may not have removed any volume.

    Parameters
    ----------
    shape
        OCC, CadQuery or build123d shape, or a Workplane.
    what : str, optional
        Named in the error.
    volume, rel : float, optional
        The expected volume and the relative tolerance on it.
    step : bool, optional
        Also write ``shape`` to a STEP file and check that it re-reads as a valid
        shape of the same volume (OCC can accept a solid whose STEP file it then
        rejects).  Default: on when ``shelled_from`` is given.
    shelled_from : shape, optional
        The solid a shell/offset (CadQuery ``shell``, build123d ``offset``) was made
        from: then ``shape`` must also have a cavity, a volume smaller than the
        original's and at most ``1.25 · area · |thickness|`` (``thickness`` given),
        and every failure names the plugin's method to call instead
        (:data:`SHELL_ADVICE`).
    thickness : float, optional
        The wall thickness of the shell (with ``shelled_from``).
    """
    from OCP.BRepCheck import BRepCheck_Analyzer

    shape = occ_shape(shape, "shape") or shape  # cadquery / build123d shapes, Workplanes
    advice = "" if shelled_from is None else "; " + SHELL_ADVICE
    if step is None:
        step = shelled_from is not None
    if not BRepCheck_Analyzer(shape).IsValid():
        raise ValueError(f"{what}: OCC built an invalid solid (BRepCheck_Analyzer){advice}")
    got = _volume(shape)
    if not got > 0 or (volume is not None and abs(got - volume) > rel * abs(volume)):
        expected = "" if volume is None else f", expected {volume:.6g}"
        raise ValueError(f"{what}: the solid's volume is {got:.6g}{expected}{advice}")
    if shelled_from is not None:
        from OCP.BRepGProp import BRepGProp
        from OCP.GProp import GProp_GProps

        original = occ_shape(shelled_from, "shelled_from")
        before = _volume(original)
        if not got < (1 - 1e-3) * before:
            raise ValueError(
                f"{what}: not hollow: the shell's volume {got:.6g} is {got / before:.3f} of the "
                f"original's {before:.6g} (no cavity was cut){advice}"
            )
        if thickness is not None:
            props = GProp_GProps()
            BRepGProp.SurfaceProperties_s(original, props)
            bound = 1.25 * props.Mass() * abs(check_real(thickness, "thickness"))
            if got > bound:
                raise ValueError(
                    f"{what}: not hollow: the shell's volume {got:.6g} exceeds 1.25 × area × "
                    f"thickness = {bound:.6g} (a wall of {abs(thickness):g} cannot hold it: the "
                    f"cavity is missing or partial){advice}"
                )
    if step:
        back = _step_round_trip(shape)
        if not BRepCheck_Analyzer(back).IsValid():
            raise ValueError(
                f"{what}: OCC accepts the solid but its STEP file re-reads invalid "
                f"(BRepCheck_Analyzer on the re-read shape){advice}"
            )
        again = _volume(back)
        if abs(again - got) > max(rel, 1e-6) * abs(got):
            raise ValueError(
                f"{what}: the solid's STEP file re-reads with volume {again:.6g} instead of {got:.6g}{advice}"
            )
    return shape


def check_base(spline: TriSpline, base) -> float:
    base = check_real(base, "base")
    if abs(base) > MAX_BASE:
        raise ValueError(
            f"`base` = {base!r} is beyond ±{MAX_BASE:g}: the solid's walls and volume would not be "
            "finite; choose a base nearer the surface"
        )
    below, upper = surface_minimum_exceeds(spline, base)
    if not below:
        raise ValueError(
            f"`base` = {base!r} must lie below the surface minimum (about {upper!r}); choose a smaller base"
        )
    return base
