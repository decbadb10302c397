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

The OCC shape is built once (:func:`trispline_cad.brep.make_brep`) and placed
at every point on the stack as a located copy that shares the same geometry
(``eachpoint``, as CadQuery's own ``box`` does).  The choice between exact and
B-spline faces is ``surface`` (one of :data:`SURFACES`, re-exported from
:mod:`trispline_cad.brep`), the word the build123d adapter, the Python builders and
the command line (``--surface``) use too.  The measured deviation of B-spline faces
is the ``deviation`` of :func:`trispline_cad.make_brep`'s shape.

Only CadQuery's public API is used: ``eachpoint`` places and combines, ``findSolid``
finds the context solid.
"""

from __future__ import annotations

import cadquery as cq
from numpy.typing import ArrayLike

from trispline_core import TriSpline

from ..brep import DEFAULT_TOLERANCE, SURFACES, check_surface, make_brep
from ..brep.points import make_point_shell, make_point_solid
from ..checks import check_tolerance
from ._shared import check_base, resolve_point_spline, resolve_spline

__all__ = ["trispline", "trisurface", "trishell", "SURFACES", "COMBINE_MODES", "context_solid"]

COMBINE_MODES = (True, False, "a", "s", "cut")
"""Values of ``combine`` accepted by CadQuery's own solids (``box`` …)."""


# ---------------------------------------------------------------- the Workplane method
def trispline(
    self: cq.Workplane,
    x: ArrayLike | TriSpline,
    y: ArrayLike | None = None,
    z: ArrayLike | None = None,
    *,
    base: float | None = None,
    surface: str = "auto",
    tolerance: float = DEFAULT_TOLERANCE,
    faces: str = "triangle",
    combine=True,
    clean: bool = True,
    **spline_options,
) -> cq.Workplane:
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
        Without it, the result is the open surface: a ``cq.Shell`` of exact faces,
        or of B-spline faces.
    surface : {'auto', 'exact', 'bspline'}, optional
        ``'exact'``: one trimmed bicubic Bézier face per triangle, the spline
        itself.  ``'bspline'``: B-spline faces within ``tolerance``.  ``'auto'``
        (default): exact up to :data:`~trispline_cad.brep.AUTO_EXACT_FACES` faces,
        B-spline beyond (:func:`~trispline_cad.brep.choose_surface`).
    tolerance : float, optional
        Maximum deviation of the B-spline surface (``surface='bspline'``, or ``'auto'`` on big grids).
    faces : {'triangle', 'cell'}, optional
        Exact faces one per triangle (default) or one per cell: half as many, the same
        surface (:func:`~trispline_cad.brep.exact.make_solid`).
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
        Passed to :func:`trispline_core.fit` (``method``, ``smoothing``, ``boundary``,
        ``order`` …).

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
    surface = check_surface(surface, "surface")
    base = check_base(base)
    tolerance = check_tolerance(tolerance)
    if not any(combine is c or (isinstance(combine, str) and combine == c) for c in COMBINE_MODES):
        raise ValueError(f"unknown `combine` {combine!r}; choose one of " + ", ".join(repr(c) for c in COMBINE_MODES))
    spline = resolve_spline(x, y, z, spline_options, "Workplane.trispline")
    topods = make_brep(spline, base, surface, tolerance, faces=faces)

    shape: cq.Shape = cq.Shell(topods) if base is None else cq.Solid(topods)
    points = len(self.objects) or 1  # eachpoint places one copy per object, or one at the origin
    # As box() does, except that a lone solid with no context solid is returned as built:
    # fusing a compound of one solid with itself and cleaning it would cost a boolean over
    # all its 2·m·n faces.  Surfaces are never combined.
    locations: list[cq.Location] = []

    def place(loc: cq.Location) -> cq.Shape:  # loc is local: eachpoint then moves by the plane's
        locations.append(self.plane.location * loc)
        return shape.moved(loc)

    if base is None or combine is False or (points == 1 and context_solid(self) is None):
        result = self.eachpoint(place, True, False, False)
    else:
        result = self.eachpoint(place, True, combine, clean)
    # what Workplane.trishell needs later in the chain (found through the parents): spline, base,
    # placements, combined with other solids
    result.trispline_source = (
        spline,
        base,
        tuple(locations),
        combine is not False and (points > 1 or context_solid(self) is not None),
    )
    return result


def context_solid(workplane: cq.Workplane) -> cq.Shape | None:
    """The solid ``combine`` would fuse with or cut from (on the stack or a parent), or None.

    ``Workplane.findSolid`` (public, for plugins) raises ValueError when there is none.
    """
    try:
        return workplane.findSolid(searchStack=True, searchParents=True)
    except ValueError:
        return None


def trisurface(
    self: cq.Workplane,
    points,
    *,
    kind: str | None = None,
    periodic=(False, False),
    faces: str = "triangle",
    **spline_options,
) -> cq.Workplane:
    """The exact C¹ surface through a grid of 3-D points, at each point on the stack.

    Registered as ``cq.Workplane.trisurface`` (like ``Workplane.parametricSurface``,
    but through the points exactly and made of exact cubic triangles).

    Parameters
    ----------
    points : (m+1, n+1, 3) array_like or TriSpline
        The grid of points (in the workplane's local coordinates), or a ready vector
        spline.  A closed direction repeats its first row (column) as the last.
    kind : {'chord', 'centripetal', 'uniform'}, optional
        Parameters of the points (:func:`trispline_core.grid_parameters`); default
        ``'chord'``, and ``'uniform'`` for a grid closed in both directions (on uneven
        parameters such a grid has no C¹ interpolant in general; ``smoothing=1e-6``
        fits it in the least-squares sense instead).
    periodic : (bool, bool), optional
        Close the surface along the first / second index (C¹ across the seam, the seam
        edges shared).  Closed in both directions, the result is a solid.
    faces : {'triangle', 'cell'}, optional
        One exact face per triangle (default), or one per cell (half the faces, no
        diagonal edges, the same surface), as in ``Workplane.trispline``.
    **spline_options
        Passed to :func:`trispline_core.fit` with ``method="global"`` (``smoothing``,
        ``weights`` …).

    Returns
    -------
    cadquery.Workplane
        A ``cq.Shell`` (one face per triangle, or per cell) per point on the stack, or a
        ``cq.Solid`` for a surface closed in both directions.

    Examples
    --------
    >>> import cadquery as cq, numpy as np                                # doctest: +SKIP
    >>> a, b = np.meshgrid(np.linspace(0, 1, 9), np.linspace(0, 2 * np.pi, 17), indexing="ij")  # doctest: +SKIP
    >>> tube = np.stack([np.cos(b), np.sin(b), 5 * a], axis=-1)           # doctest: +SKIP
    >>> wp = cq.Workplane().trisurface(tube, periodic=(False, True))      # doctest: +SKIP
    """
    spline = resolve_point_spline(
        points, kind, tuple(periodic) if not isinstance(periodic, bool) else (periodic, periodic), spline_options
    )
    if all(spline.periodic):
        shape: cq.Shape = cq.Solid(make_point_solid(spline, faces=faces))
    else:
        shape = cq.Shell(make_point_shell(spline, faces=faces))
    return self.eachpoint(lambda loc: shape.moved(loc), True, False, False)


# ---------------------------------------------------------------- hollowing
def _source(workplane: cq.Workplane):
    while workplane is not None:
        source = getattr(workplane, "trispline_source", None)
        if source is not None:
            return source
        workplane = workplane.parent
    return None


def trishell(self: cq.Workplane, thickness: float, *, tolerance: float = 1e-3) -> cq.Workplane:
    """The trispline solid up the chain hollowed to a wall of ``|thickness|``: ``shell`` done right.

    Registered as ``cq.Workplane.trishell``.  Use it where you would write
    ``shell``: ``part.faces("<Z").trishell(-2)`` opens the bottom, ``part.trishell(-2)``
    leaves a closed cavity.  OCC's own ``shell`` (``BRepOffsetAPI_MakeThickSolid``) can
    return, on these parts, an invalid solid, one whose STEP file re-reads invalid, or
    one with no cavity (``docs/shell_offset.md``); this builds the cavity from the
    spline's exact offset (:func:`trispline_cad.brep.hollow.hollow`) and checks the
    result, a STEP round trip included.

    Parameters
    ----------
    thickness : float
        Wall thickness.  The wall is inside the part: ``-2`` as in ``shell(-2)``
        (a positive value, an outward shell, is refused).
    tolerance : float, optional
        Largest deviation of the cavity's offset face from the true offset surface.

    Returns
    -------
    cadquery.Workplane
        The hollow solid, as ``shell`` returns it.

    Raises
    ------
    ValueError
        If no ``Workplane.trispline(..., base=...)`` solid is up the chain (or it was
        placed at several points or fused with another solid), if the faces on the
        stack are not the part's flat bottom, if the part is not the trispline solid
        trimmed by a vertical prism, or as :func:`~trispline_cad.brep.hollow.hollow`.
    """
    from ..brep.hollow import footprint_faces, hollow
    from ..checks import check_real

    thickness = check_real(thickness, "thickness")
    if thickness > 0:
        raise ValueError(
            f"trishell({thickness!r}): outward shells are not supported; the wall goes inside the "
            f"part: use trishell({-thickness!r}) (as shell(-t)), or build the part larger"
        )
    source = _source(self)
    if source is None:
        raise ValueError(
            "trishell: no solid made by Workplane.trispline(..., base=...) is up this Workplane's "
            "chain; call trishell on the chain that built the part (or use "
            "trispline_cad.brep.hollow.hollow(spline, t, base, part))"
        )
    spline, base, locations, combined = source
    if base is None:
        raise ValueError("trishell: the trispline up the chain is a surface (no `base`), not a solid")
    if len(locations) != 1 or combined:
        raise ValueError(
            "trishell: the trispline solid up the chain was placed at several points or combined "
            "with another solid; build the part from one trispline solid (trimmed as you like by "
            "vertical prisms) and hollow that"
        )
    loc = locations[0]
    solid = self.findSolid()
    local = solid.moved(loc.inverse)
    faces = [f for f in self.objects if isinstance(f, cq.Face)]
    feet = footprint_faces(local.wrapped, base)
    if faces:
        if not all(any(f.wrapped.IsPartner(g) for g in feet) for f in faces):
            raise ValueError(
                'trishell opens only the part\'s flat bottom (the plane z = base, faces("<Z")); '
                "select it, or no face for a closed cavity"
            )
    result = hollow(spline, thickness, base, local.wrapped, open_base=bool(faces), tolerance=tolerance)
    return self.newObject([cq.Solid(result).moved(loc)])


cq.Workplane.trispline = trispline
cq.Workplane.trishell = trishell
cq.Workplane.trisurface = trisurface
