"""OpenCascade B-rep of a :class:`~trispline_core.TriSpline`: the exact faces, or B-spline faces.

* :mod:`.exact`       — the spline itself: one trimmed bicubic Bézier face per
  triangle (``make_shell``, ``make_solid``, ``cut_solid``, ``MAX_EXACT_FACES``);
* :mod:`.points`      — surfaces through 3-D point grids (vector splines), open or
  closed: ``make_point_shell``, ``make_point_solid``;
* :mod:`.bspline`     — a bicubic B-spline within a tolerance (one face for a surface; a
  solid's top cut into faces of at most 15 knot spans, so that OCC's default
  integration stays exact)
  (``make_bspline_face``, ``make_bspline_shell``, ``make_bspline_solid``, ``MAX_BSPLINE_POLES``);
* :mod:`.thicken`     — thin walls: the exact surface and its certified offset;
* :mod:`.sheets`      — its builders ``thicken`` and ``make_offset_solid`` under the one
  return convention (:mod:`.measured`);
* :mod:`.measured`    — what every builder returns: the OCC shape with its ``deviation``;
* :mod:`._builder`    — the topology all share: ``BRep_Builder`` wrapper, curves,
  side walls and base;
* :mod:`._bspline_patches` — the B-spline cut into faces by knot insertion;
* :mod:`._validation` — the checks all share: the spline, and the base below
  the surface (decided exactly).

:func:`make_brep` picks the surface by name; the CadQuery and build123d adapters and
the command line all build their shapes through it.  Every builder returns one OCC
shape of the type the request names (a shell for a surface, a solid with a ``base``)
carrying ``deviation`` (:mod:`.measured`); the splines each takes are checked by
:mod:`trispline_cad.splines` (height fields here, vector splines in :mod:`.points`).
"""

from __future__ import annotations

from trispline_core import TriSpline

from ..splines import check_height_field
from ._builder import TOLERANCE
from ._validation import check_solid
from .bspline import (
    DEFAULT_TOLERANCE,
    MAX_BSPLINE_POLES,
    DataCheck,
    make_bspline_face,
    make_bspline_shell,
    make_bspline_solid,
)
from .exact import MAX_EXACT_FACES, cut_solid, make_shell, make_solid
from .measured import Measured, MeasuredCompound, MeasuredFace, MeasuredShell, MeasuredSolid
from .points import make_point_shell, make_point_solid

__all__ = [
    "make_brep",
    "choose_surface",
    "check_surface",
    "SURFACES",
    "AUTO_EXACT_FACES",
    "make_shell",
    "make_solid",
    "make_bspline_face",
    "make_bspline_shell",
    "make_bspline_solid",
    "make_point_shell",
    "make_point_solid",
    "cut_solid",
    "check_solid",
    "Measured",
    "MeasuredShell",
    "MeasuredSolid",
    "MeasuredFace",
    "MeasuredCompound",
    "MAX_EXACT_FACES",
    "MAX_BSPLINE_POLES",
    "TOLERANCE",
    "DEFAULT_TOLERANCE",
]

SURFACES = ("auto", "exact", "bspline")
"""How the surface becomes OCC geometry: the values of ``surface=`` (``--surface`` on the command line).

* ``"exact"`` — the spline itself: one trimmed bicubic Bézier face per triangle, or with
  ``faces="cell"`` one trimmed B-spline face per cell (:func:`make_shell` / :func:`make_solid`);
* ``"bspline"`` — B-spline faces approximating the spline within ``tolerance``,
  the deviation measured (the shape's ``deviation``; :func:`make_bspline_shell` /
  :func:`make_bspline_solid`): fewer faces, faster booleans;
* ``"auto"`` (the default of the adapters and the command line) — exact up to
  :data:`AUTO_EXACT_FACES` faces, B-spline beyond (:func:`choose_surface` says which
  and why).
"""

#: ``surface="auto"`` builds the exact B-rep up to this many faces (2 m n) and the B-spline
#: one beyond.  Measured (``python benchmarks/bench_occ.py``, see the README): from
#: about this size on, a hole through the exact solid and its STEP file take seconds
#: and megabytes, while the B-spline solid within 1e-3 takes a fraction of that.
AUTO_EXACT_FACES = 5_000


def choose_surface(spline: TriSpline, surface: str = "auto", faces: str = "triangle") -> tuple[str, str]:
    """``(surface, reason)``: the surface ``surface`` stands for on ``spline``, and why.

    ``'exact'`` and ``'bspline'`` stand for themselves; ``'auto'`` is ``'exact'`` up to
    :data:`AUTO_EXACT_FACES` faces (counted as ``faces`` lays them out) and ``'bspline'`` beyond.
    """
    surface = check_surface(surface)
    if surface != "auto":
        return surface, "as asked"
    from . import exact

    faces = exact.exact_faces(spline.cells, faces)
    limit = min(AUTO_EXACT_FACES, exact.MAX_EXACT_FACES)  # never a surface that would be refused
    if faces <= limit:
        return "exact", f"{faces} faces <= {limit}"
    return "bspline", (
        f"{faces:,} exact faces would be more than {limit} (slow booleans, large STEP): "
        "B-spline faces within the tolerance instead"
    )


def check_surface(value, name: str = "surface") -> str:
    """``value`` if it is one of :data:`SURFACES`, else ValueError naming ``name``."""
    if not isinstance(value, str) or value not in SURFACES:
        raise ValueError(f"unknown `{name}` {value!r}; choose one of " + ", ".join(repr(m) for m in SURFACES))
    return value


def make_brep(
    spline: TriSpline,
    base: float | None = None,
    surface: str = "auto",
    tolerance: float = DEFAULT_TOLERANCE,
    *,
    check: DataCheck | None = None,
    faces: str = "triangle",
) -> MeasuredShell | MeasuredSolid:
    """The OCC shape of the height field ``spline``: a solid down to ``z = base`` if given, else the surface.

    Parameters
    ----------
    spline : TriSpline
        A height field ``z = S(x, y)`` (a surface through 3-D points is
        :func:`make_point_shell`'s, and refused here).
    base : float, optional
        z level of the flat base (strictly below the surface); without it the
        open surface.
    surface : {'auto', 'exact', 'bspline'}, optional
        See :data:`SURFACES` (``'auto'``: :func:`choose_surface`).
    tolerance : float, optional
        Largest deviation of the B-spline surface (``surface='bspline'``, or
        ``'auto'`` on big grids).
    check : DataCheck, optional
        B-spline faces: the coarsest that keep the part within a tolerance of the *data*
        (:class:`~trispline_cad.brep.bspline.DataCheck`; what :func:`trispline_cad.parts.make_part` asks).
    faces : {'triangle', 'cell'}, optional
        Exact faces: one per triangle (default) or one per cell, half as many
        (:func:`~trispline_cad.brep.exact.make_solid`).

    Returns
    -------
    MeasuredShell or MeasuredSolid
        Without ``base`` a ``TopoDS_Shell`` (exact faces, or B-spline faces of at
        most 15 knot spans: :func:`make_shell`, :func:`make_bspline_shell`), with it
        a ``TopoDS_Solid`` (:func:`make_solid`, :func:`make_bspline_solid`).  Its
        ``deviation`` is None for exact faces and the measured max
        ``|B-spline − spline|`` for B-spline faces.
    """
    surface = check_surface(surface)
    check_height_field(spline, "make_brep")
    surface, _ = choose_surface(spline, surface, faces)
    if surface == "exact":
        return make_shell(spline, faces=faces) if base is None else make_solid(spline, base, faces=faces)
    if base is None:
        return make_bspline_shell(spline, tolerance, check=check)
    return make_bspline_solid(spline, base, tolerance, check=check)
