"""Which splines the builders take, refused the same way everywhere.

* :func:`check_height_field` — a scalar spline ``z = S(x, y)``: what ``make_shell``,
  ``make_solid``, ``make_brep``, the B-spline mode, ``cut_solid``, ``thicken``,
  ``to_mesh`` and ``render`` build from;
* :func:`check_point_spline` — a spline of 3 components (a surface through a grid of
  3-D points): what ``make_point_shell`` and ``make_point_solid`` build from.

A spline of the other kind is refused with a ValueError naming the builder that
takes it; nothing is handed over silently.
"""

from __future__ import annotations

from typing import Any

from trispline_core import TriSpline

__all__ = ["check_height_field", "check_point_spline", "POINT_BUILDERS"]

#: The builders of vector splines, as the refusals name them.
POINT_BUILDERS = (
    "make_point_shell (make_point_solid when it is closed in both directions; in CadQuery "
    "Workplane.trisurface, in build123d build123d_trisurface)"
)


def _check_type(spline: Any) -> TriSpline:
    if not isinstance(spline, TriSpline):
        raise TypeError(f"`spline` must be a trispline_core.TriSpline, got {type(spline).__name__}")
    return spline


def check_height_field(spline: Any, builder: str) -> TriSpline:
    """``spline`` if it is a scalar :class:`TriSpline` (a height field); TypeError or ValueError naming ``builder``."""
    _check_type(spline)
    if spline.value_shape:
        raise ValueError(
            f"`spline` has vector values (value shape {spline.value_shape}): it is a surface "
            f"through 3-D points, which {POINT_BUILDERS} builds; {builder} takes a height "
            "field z = S(x, y)"
        )
    return spline


def check_point_spline(spline: Any, builder: str) -> TriSpline:
    """``spline`` if it is a :class:`TriSpline` of 3 components; TypeError or ValueError naming ``builder``."""
    _check_type(spline)
    if spline.value_shape != (3,):
        raise ValueError(
            f"`spline` must have values of 3 components (a surface through a grid of points of "
            f"shape (m+1, n+1, 3)); this one has value shape {spline.value_shape}: {builder} "
            "takes surfaces through points, build a height field with make_shell / make_solid "
            "(or make_brep) instead"
        )
    return spline
