"""CadQuery integration: ``cq.Workplane.trispline``, registered when imported.

``import trispline_cad`` imports this module, which attaches
:func:`trispline` to :class:`cadquery.Workplane` the way CadQuery plugins do
(see the CadQuery documentation, "Extending CadQuery: plugins"):

>>> import cadquery as cq, numpy as np                       # doctest: +SKIP
>>> import trispline_cad                                     # doctest: +SKIP
>>> x = y = np.linspace(-10, 10, 9)                          # doctest: +SKIP
>>> z = 3 - 0.02 * (x[:, None] ** 2 + y[None, :] ** 2)       # doctest: +SKIP
>>> part = (cq.Workplane().box(20, 20, 5).faces(">Z").workplane()
...         .trispline(x, y, z, base=0))                     # doctest: +SKIP

The OCC shape is built once (:mod:`trispline_cad.occ`) and placed at every
point on the stack as a located copy that shares the same geometry.

This module also holds the small argument-resolution helpers that the
build123d adapter (:mod:`trispline_cad.build123d`) shares.
"""

from __future__ import annotations

from typing import Any

import cadquery as cq
from numpy.typing import ArrayLike
from OCP.TopoDS import TopoDS_Shape

from trispline_core import TriSpline

from . import occ
from ._checks import check_real, check_tolerance

__all__ = ["trispline", "SURFACE_MODES", "COMBINE_MODES"]

SURFACE_MODES = ("exact", "bspline")
"""How the surface becomes OCC geometry.

* ``"exact"`` — one trimmed bicubic Bézier face per triangle: the spline itself
  (:func:`trispline_cad.occ.make_shell` / :func:`~trispline_cad.occ.make_solid`);
* ``"bspline"`` — one B-spline face approximating the spline within
  ``tolerance`` (:func:`~trispline_cad.occ.make_bspline_face` /
  :func:`~trispline_cad.occ.make_bspline_solid`): fewer faces, faster booleans.
"""

COMBINE_MODES = (True, False, "a", "s", "cut")
"""Values of ``combine`` accepted by CadQuery's own solids (``box`` …)."""


# ---------------------------------------------------------------- shared helpers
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


def check_surface_mode(value, name: str) -> str:
    """``value`` if it is one of :data:`SURFACE_MODES`, else ValueError naming ``name``."""
    if not isinstance(value, str) or value not in SURFACE_MODES:
        raise ValueError(f"unknown `{name}` {value!r}; choose one of "
                         + ", ".join(repr(m) for m in SURFACE_MODES))
    return value


def check_base(base, name: str = "base", *, optional: bool = True) -> float | None:
    """``base`` as a finite float (or None when ``optional``)."""
    if base is None:
        if optional:
            return None
        raise TypeError(f"`{name}` is required: the z level of the flat base of the solid")
    return check_real(base, name)


def build_topods(spline: TriSpline, base: float | None, mode: str,
                 tolerance: float) -> tuple[TopoDS_Shape, float | None]:
    """The OCC shape of ``spline``: solid with ``base``, else surface.

    Returns ``(shape, deviation)``; ``deviation`` is None in exact mode and the
    measured max |B-spline − spline| in B-spline mode.
    """
    if mode == "exact":
        shape = occ.make_shell(spline) if base is None else occ.make_solid(spline, base)
        return shape, None
    if base is None:
        return occ.make_bspline_face(spline, tolerance)
    return occ.make_bspline_solid(spline, base, tolerance)


# ---------------------------------------------------------------- the Workplane method
def trispline(self: cq.Workplane, x: ArrayLike | TriSpline, y: ArrayLike | None = None,
              z: ArrayLike | None = None, *, base: float | None = None,
              mode: str = "exact", tolerance: float = 1e-3, combine=True,
              clean: bool = True, **spline_options) -> cq.Workplane:
    """A C¹ triangular-spline surface or solid at each point on the stack.

    Registered as ``cq.Workplane.trispline`` by ``import trispline_cad``.

    Parameters
    ----------
    x : (m+1,) array_like or TriSpline
        Node abscissae, or a ready :class:`~trispline_core.TriSpline` (then
        ``y``, ``z`` and ``spline_options`` must not be given).
    y : (n+1,) array_like, optional
        Node ordinates (with array ``x``).
    z : (m+1, n+1) array_like, optional
        Data, ``z[i, j] = f(x[i], y[j])`` (with array ``x``).
    base : float, optional
        If given, the result is a solid: the surface, vertical side walls and a
        flat base at ``z = base`` (strictly below the surface, else ValueError).
        Without it, the result is the open surface: a ``cq.Shell`` (exact) or
        a ``cq.Face`` (B-spline).
    mode : {'exact', 'bspline'}, optional
        ``'exact'``: one trimmed bicubic Bézier face per triangle, the spline
        itself.  ``'bspline'``: one B-spline face within ``tolerance``.
    tolerance : float, optional
        Maximum deviation of the B-spline face (``mode='bspline'`` only).
    combine : bool or {'a', 's', 'cut'}, optional
        For solids, as in ``Workplane.box``: True/``'a'`` fuses the results with
        the context solid (and each other), ``'s'``/``'cut'`` cuts them from it
        (a pocket), False keeps them separate.  Surfaces are never combined.
    clean : bool, optional
        Call ``clean()`` on the result of a combination, as ``box`` does.  A
        solid that is not combined with anything (``combine=False``, or a
        single point and no context solid) is returned as built: it is already
        clean, and cleaning or self-fusing it would cost a pass over all its
        2·m·n faces.
    **spline_options
        Passed to ``TriSpline(x, y, z, **spline_options)`` (``boundary``,
        ``method``, ``order`` …).

    Returns
    -------
    cadquery.Workplane
        One shape per point on the stack (or one combined solid).

    Notes
    -----
    The grid's own coordinates are taken relative to the workplane's local
    origin, shifted to each point on the stack (``eachpoint`` with
    ``useLocalCoordinates=True``); z is along the workplane normal.  The OCC
    shape is built once; the placed results are located copies of it.
    """
    mode = check_surface_mode(mode, "mode")
    base = check_base(base)
    tolerance = check_tolerance(tolerance)
    if not any(combine is c or (isinstance(combine, str) and combine == c) for c in COMBINE_MODES):
        raise ValueError(f"unknown `combine` {combine!r}; choose one of "
                         + ", ".join(repr(c) for c in COMBINE_MODES))
    spline = resolve_spline(x, y, z, spline_options)
    topods, _ = build_topods(spline, base, mode, tolerance)

    if base is None:
        shape: cq.Shape = cq.Shell(topods) if mode == "exact" else cq.Face(topods)
    else:
        shape = cq.Solid(topods)
    placed = self.eachpoint(lambda loc: shape.moved(loc), True, False, False)
    if base is None or combine is False:
        return placed
    # As box() does (Workplane._combineWithBase), except that a lone solid with
    # no context solid is returned as is: fusing a compound of one solid with
    # itself and cleaning it would cost a boolean over all its 2·m·n faces.
    context = self._findType((cq.Solid,), searchStack=True, searchParents=True)
    if context is None and len(placed.objects) == 1:
        return placed
    return self._combineWithBase(placed.vals(), combine, clean)


cq.Workplane.trispline = trispline
