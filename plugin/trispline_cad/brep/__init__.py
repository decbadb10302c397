"""OpenCascade B-rep of a :class:`~trispline_core.TriSpline`: the exact faces, or B-spline faces.

* :mod:`.exact`       — the spline itself: one trimmed bicubic Bézier face per
  triangle (``make_shell``, ``make_solid``, ``MAX_EXACT_FACES``);
* :mod:`.points`      — surfaces through 3-D point grids (vector splines), open or
  closed: ``make_point_shell``, ``make_point_solid``;
* :mod:`.bspline`     — a bicubic B-spline within a tolerance (one face for a surface; a
  solid's top cut into faces of at most 15 knot spans, so that OCC's default
  integration stays exact)
  (``make_bspline_face``, ``make_bspline_solid``, ``MAX_BSPLINE_POLES``);
* :mod:`._builder`    — the topology both share: ``BRep_Builder`` wrapper, curves,
  side walls and base;
* :mod:`._validation` — the checks both share: the spline, and the base below
  the surface (decided exactly).

:func:`make_brep` picks the mode by name; the CadQuery and build123d adapters and
the command line all build their shapes through it.
"""

from __future__ import annotations

from OCP.TopoDS import TopoDS_Shape

from trispline_core import TriSpline

from ._builder import TOLERANCE
from .bspline import DEFAULT_TOLERANCE, MAX_BSPLINE_POLES, make_bspline_face, make_bspline_shell, make_bspline_solid
from .exact import MAX_EXACT_FACES, make_shell, make_solid

__all__ = ["make_brep", "choose_mode", "AUTO_EXACT_FACES", "make_shell", "make_solid", "make_bspline_face",
           "make_bspline_shell",
           "make_bspline_solid",
           "check_surface_mode", "SURFACE_MODES", "MAX_EXACT_FACES", "MAX_BSPLINE_POLES", "TOLERANCE",
           "DEFAULT_TOLERANCE"]

SURFACE_MODES = ("auto", "exact", "bspline")
"""How the surface becomes OCC geometry.

* ``"exact"`` — one trimmed bicubic Bézier face per triangle: the spline itself
  (:func:`make_shell` / :func:`make_solid`);
* ``"bspline"`` — B-spline faces approximating the spline within ``tolerance``,
  the deviation measured and returned (:func:`make_bspline_face` /
  :func:`make_bspline_solid`): fewer faces, faster booleans;
* ``"auto"`` (the default of the adapters and the command line) — exact up to
  :data:`AUTO_EXACT_FACES` faces, B-spline beyond (:func:`choose_mode` says which
  and why).
"""

#: ``mode="auto"`` builds the exact B-rep up to this many faces (2 m n) and the B-spline
#: one beyond.  Measured (``python benchmarks/bench_occ.py``, see the README): from
#: about this size on, a hole through the exact solid and its STEP file take seconds
#: and megabytes, while the B-spline solid within 1e-3 takes a fraction of that.
AUTO_EXACT_FACES = 5_000


def choose_mode(spline: TriSpline, mode: str = "auto") -> tuple[str, str]:
    """``(mode, reason)``: the surface mode ``mode`` stands for on ``spline``, and why.

    ``'exact'`` and ``'bspline'`` stand for themselves; ``'auto'`` is ``'exact'`` up to
    :data:`AUTO_EXACT_FACES` faces and ``'bspline'`` beyond.
    """
    mode = check_surface_mode(mode)
    if mode != "auto":
        return mode, "as asked"
    from . import exact
    m, n = spline.cells
    faces = 2 * m * n
    limit = min(AUTO_EXACT_FACES, exact.MAX_EXACT_FACES)     # never a mode that would be refused
    if faces <= limit:
        return "exact", f"{faces} faces <= {limit}"
    return "bspline", (f"{faces} exact faces would be more than {limit} (slow booleans, large STEP): "
                       "B-spline faces within the tolerance instead")


def check_surface_mode(value, name: str = "mode") -> str:
    """``value`` if it is one of :data:`SURFACE_MODES`, else ValueError naming ``name``."""
    if not isinstance(value, str) or value not in SURFACE_MODES:
        raise ValueError(f"unknown `{name}` {value!r}; choose one of "
                         + ", ".join(repr(m) for m in SURFACE_MODES))
    return value


def make_brep(spline: TriSpline, base: float | None = None, mode: str = "auto",
              tolerance: float = DEFAULT_TOLERANCE) -> tuple[TopoDS_Shape, float | None]:
    """The OCC shape of ``spline``: a solid down to ``z = base`` if given, else the surface.

    Parameters
    ----------
    spline : TriSpline
    base : float, optional
        z level of the flat base (strictly below the surface); without it the
        open surface (a shell: exact faces, or B-spline faces of at most 15 knot spans).
    mode : {'auto', 'exact', 'bspline'}, optional
        See :data:`SURFACE_MODES` (``'auto'``: :func:`choose_mode`).
    tolerance : float, optional
        Largest deviation of the B-spline surface (B-spline mode).

    Returns
    -------
    shape : OCP.TopoDS.TopoDS_Shape
    deviation : float or None
        None in exact mode; the measured max |B-spline − spline| in B-spline mode.
    """
    mode = check_surface_mode(mode)
    if getattr(spline, "value_shape", ()) == (3,):   # a surface through 3-D points (:mod:`.points`)
        from .points import make_point_shell, make_point_solid
        if base is not None or mode == "bspline":
            raise ValueError("a surface through 3-D points is built exactly and has no base: give "
                             "mode='exact' and no `base` (a surface closed in both directions is a solid)")
        return (make_point_solid(spline) if all(spline.periodic) else make_point_shell(spline)), None
    mode, _ = choose_mode(spline, mode)
    if mode == "exact":
        return (make_shell(spline) if base is None else make_solid(spline, base)), None
    if base is None:
        shell, deviation = make_bspline_shell(spline, tolerance)
        from OCP.TopoDS import TopoDS_Iterator
        faces = TopoDS_Iterator(shell)
        only = faces.Value()
        faces.Next()
        return (shell if faces.More() else only), deviation      # few knot spans: the one face itself
    return make_bspline_solid(spline, base, tolerance)
