"""Argument handling both framework adapters share (:mod:`.cadquery`, :mod:`.build123d`).

Both accept either a ready :class:`~trispline_core.TriSpline` or the arrays
``x, y, z`` with spline options, and a ``base`` that makes the result a solid;
these helpers give both the same rules and the same messages.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from trispline_core import TriSpline

from ..checks import check_real

__all__ = ["resolve_spline", "resolve_point_spline", "check_base"]


def resolve_spline(
    x: ArrayLike | TriSpline,
    y: ArrayLike | None,
    z: ArrayLike | None,
    spline_options: dict[str, Any],
    builder: str = "the adapter",
) -> TriSpline:
    """A height-field :class:`TriSpline` from either a ready spline or the arrays ``x, y, z``.

    Raises TypeError if a spline is given together with ``y``, ``z`` or spline
    options, if arrays are given without ``y`` and ``z``, or if ``mode`` is among the
    spline options (the exact/B-spline choice is ``surface``); ValueError (naming
    ``builder``) for a ready vector spline.
    """
    if "mode" in spline_options:
        raise TypeError(
            f"{builder} has no option `mode` (got mode={spline_options['mode']!r}): the choice "
            "between exact and B-spline faces is `surface` ('auto', 'exact' or 'bspline')"
        )
    if isinstance(x, TriSpline):
        given = [name for name, value in (("y", y), ("z", z)) if value is not None]
        given += sorted(spline_options)
        if given:
            raise TypeError(
                "a ready TriSpline was passed as the first argument, so "
                f"{', '.join(f'`{g}`' for g in given)} must not be given "
                "(they are only used to build a new TriSpline)"
            )
        from ..splines import check_height_field

        return check_height_field(x, builder)
    missing = [name for name, value in (("y", y), ("z", z)) if value is None]
    if missing:
        raise TypeError(
            f"{' and '.join(f'`{m}`' for m in missing)} missing: pass either a TriSpline or the three arrays x, y, z"
        )
    from trispline_core import fit

    return fit(x, y, z, **spline_options)[0]


def check_base(base, name: str = "base", *, optional: bool = True) -> float | None:
    """``base`` as a finite float (or None when ``optional``)."""
    if base is None:
        if optional:
            return None
        raise TypeError(f"`{name}` is required: the z level of the flat base of the solid")
    return check_real(base, name)


def resolve_point_spline(points, kind: str | None, periodic, spline_options: dict[str, Any]) -> TriSpline:
    """A vector :class:`TriSpline` through a grid of 3-D points (or a ready one, checked).

    ``points`` of shape ``(m+1, n+1, 3)``; the parameters are
    :func:`trispline_core.grid_parameters` of ``kind`` (None: ``'chord'``, or ``'uniform'``
    for a grid closed in both directions, the only one it interpolates); ``spline_options`` go to
    ``TriSpline`` (``method`` defaults to ``'global'``: the recursion's boundary
    estimate is not meant for curved sheets).
    """
    if isinstance(points, TriSpline):
        if spline_options or periodic != (False, False):
            given = sorted(spline_options) + (["periodic"] if periodic != (False, False) else [])
            raise TypeError(
                "a ready TriSpline was passed, so "
                + ", ".join(f"`{g}`" for g in given)
                + " must not be given (they are only used to build a new spline)"
            )
        if points.value_shape != (3,):
            raise ValueError(
                "`points` is a TriSpline of value shape "
                f"{points.value_shape}; a surface through points needs 3 components"
            )
        return points
    from trispline_core import fit, grid_parameters

    if kind is None:  # a doubly closed grid interpolates on evenly spaced parameters only
        kind = "uniform" if periodic == (True, True) else "chord"
    u, v = grid_parameters(points, kind)  # checks the points: numeric, finite, (m+1, n+1, d)
    if np.shape(points)[2] != 3:
        raise ValueError(f"`points` must have shape (m+1, n+1, 3) (a grid of points in space), got {np.shape(points)}")
    options = dict(method="global")
    options.update(spline_options)
    return fit(u, v, points, periodic=periodic, **options)[0]
