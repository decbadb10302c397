"""Argument handling both framework adapters share (:mod:`.cadquery`, :mod:`.build123d`).

Both accept either a ready :class:`~trispline_core.TriSpline` or the arrays
``x, y, z`` with spline options, and a ``base`` that makes the result a solid;
these helpers give both the same rules and the same messages.
"""

from __future__ import annotations

from typing import Any

from numpy.typing import ArrayLike

from trispline_core import TriSpline

from .._common import check_real

__all__ = ["resolve_spline", "check_base"]


def resolve_spline(x: ArrayLike | TriSpline, y: ArrayLike | None, z: ArrayLike | None,
                   spline_options: dict[str, Any]) -> TriSpline:
    """A :class:`TriSpline` from either a ready spline or the arrays ``x, y, z``.

    Raises TypeError if a spline is given together with ``y``, ``z`` or spline
    options, or if arrays are given without ``y`` and ``z``.
    """
    if isinstance(x, TriSpline):
        given = [name for name, value in (("y", y), ("z", z)) if value is not None]
        given += sorted(spline_options)
        if given:
            raise TypeError("a ready TriSpline was passed as the first argument, so "
                            f"{', '.join(f'`{g}`' for g in given)} must not be given "
                            "(they are only used to build a new TriSpline)")
        return x
    missing = [name for name, value in (("y", y), ("z", z)) if value is None]
    if missing:
        raise TypeError(f"{' and '.join(f'`{m}`' for m in missing)} missing: pass either "
                        "a TriSpline or the three arrays x, y, z")
    return TriSpline(x, y, z, **spline_options)


def check_base(base, name: str = "base", *, optional: bool = True) -> float | None:
    """``base`` as a finite float (or None when ``optional``)."""
    if base is None:
        if optional:
            return None
        raise TypeError(f"`{name}` is required: the z level of the flat base of the solid")
    return check_real(base, name)
