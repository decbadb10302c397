"""Thin walls under the one return convention: :func:`thicken` and :func:`make_offset_solid` return one shape.

The offset surface and the sheets are built by :mod:`.thicken`; this module gives its
two solid builders the return convention of every other builder (:mod:`.measured`):
one ``TopoDS_Solid`` whose ``deviation`` is the measured largest vertical distance
between the offset's B-spline patches and the true offset surface
(:func:`.thicken.offset_heights`).  These are the functions ``trispline_cad.thicken``
and ``trispline_cad.make_offset_solid``.
"""

from __future__ import annotations

from trispline_core import TriSpline

from ..splines import check_height_field
from . import thicken as _sheet
from .measured import MeasuredSolid, measured

__all__ = ["thicken", "make_offset_solid", "DEFAULT_TOLERANCE"]

#: Default largest deviation of the offset face from the true offset surface.
DEFAULT_TOLERANCE = _sheet.DEFAULT_TOLERANCE


def thicken(spline: TriSpline, thickness: float, tolerance: float = DEFAULT_TOLERANCE) -> MeasuredSolid:
    """A thin-walled solid: the exact surface of ``spline`` thickened by ``thickness`` along its normal.

    Parameters
    ----------
    spline : TriSpline
        A height field of at most ``MAX_EXACT_FACES / 2`` cells.
    thickness : float
        Wall thickness, measured along the surface normal: ``> 0`` below the
        surface (the spline is the top of the wall), ``< 0`` above it.
    tolerance : float, optional
        Largest deviation of the offset face from the true offset surface.

    Returns
    -------
    MeasuredSolid
        The ``TopoDS_Solid`` of :func:`.thicken.thicken`: the exact faces of the
        surface, the offset as B-spline patches and four planar walls, checked
        valid; its ``deviation`` is the offset patches' measured largest vertical
        distance from the true offset surface.

    Raises
    ------
    ValueError
        As :func:`.thicken.thicken` (a zero or non-finite thickness, an offset that
        folds over itself, too large a grid), or for a vector spline.
    """
    check_height_field(spline, "thicken")
    solid, deviation = _sheet.thicken(spline, thickness, tolerance)
    return measured(solid, deviation)


def make_offset_solid(
    spline: TriSpline, distance: float, base: float, tolerance: float = DEFAULT_TOLERANCE
) -> MeasuredSolid:
    """The solid under the offset surface of ``spline`` (at ``distance`` below it) down to ``z = base``.

    The core a shell operation removes (see :func:`.thicken.make_offset_solid`): one
    ``TopoDS_Solid`` of the offset patches, four planar walls and a planar base,
    checked valid, whose ``deviation`` is the patches' measured largest vertical
    distance from the true offset surface.
    """
    check_height_field(spline, "make_offset_solid")
    solid, deviation = _sheet.make_offset_solid(spline, distance, base, tolerance)
    return measured(solid, deviation)
