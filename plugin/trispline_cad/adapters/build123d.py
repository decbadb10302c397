"""build123d integration: the part object :class:`TriSplineSolid`, :func:`build123d_trispline_surface` and
:func:`build123d_trisurface`.

>>> from build123d import Box, BuildPart, Pos                          # doctest: +SKIP
>>> from trispline_cad import TriSplineSolid                             # doctest: +SKIP
>>> with BuildPart() as bp:                                              # doctest: +SKIP
...     Box(20, 20, 5, align=None)
...     TriSplineSolid(x, y, z, base=5)
>>> part = Box(20, 20, 5) + Pos(0, 0, 2.5) * TriSplineSolid(x, y, z, base=0)  # doctest: +SKIP

build123d uses ``mode`` for the boolean :class:`~build123d.Mode`, so the
choice between the exact and the B-spline surface is called ``surface``, here and
everywhere else (CadQuery's ``Workplane.trispline``, :func:`trispline_cad.make_brep`,
the command line's ``--surface``).  The two shape functions are named for their
framework, beside CadQuery's ``Workplane.trispline`` and ``Workplane.trisurface``.
"""

from __future__ import annotations

from typing import Any

from build123d import Align, BasePartObject, BuildPart, Mode, RotationLike, Shell, Solid
from numpy.typing import ArrayLike

from trispline_core import TriSpline

from ..brep import DEFAULT_TOLERANCE, check_surface, choose_surface, make_brep
from ..brep.points import make_point_shell, make_point_solid
from ..checks import check_tolerance
from ..shapes import ShapeLike
from ._shared import check_base, resolve_point_spline, resolve_spline

__all__ = ["TriSplineSolid", "build123d_trispline_surface", "build123d_trisurface", "build123d_trishell"]


class TriSplineSolid(BasePartObject):
    """Part object: the solid under a C¹ triangular-spline surface, down to a flat base.

    The solid is bounded by the spline surface ``z = S(x, y)`` on top, four
    vertical planar walls and the plane ``z = base``.  Use it like any
    build123d part object: inside ``BuildPart`` (placed at each active
    location, combined by ``mode``) or in algebra mode (``Pos(...) * obj``,
    ``+``, ``-``).

    Parameters
    ----------
    x : (m+1,) array_like or TriSpline
        Node abscissae, or a ready :class:`~trispline_core.TriSpline` (then
        ``y``, ``z`` and ``spline_options`` must not be given).
    y : (n+1,) array_like, optional
        Node ordinates (with array ``x``).
    z : (m+1, n+1) array_like, optional
        Data, ``z[i, j] = f(x[i], y[j])`` (with array ``x``).
    base : float
        z level of the flat base, strictly below the surface (else ValueError).
    surface : {'auto', 'exact', 'bspline'}, optional
        ``'exact'``: one trimmed bicubic Bézier face per triangle, the spline
        itself.  ``'bspline'``: B-spline faces within ``tolerance``.  ``'auto'``
        (default): exact up to ``AUTO_EXACT_FACES`` faces, B-spline beyond; the
        attribute ``surface`` says which was built.
    tolerance : float, optional
        Maximum deviation of the B-spline surface (``surface='bspline'``, or ``'auto'`` on big grids).
    faces : {'triangle', 'cell'}, optional
        Exact faces one per triangle (default) or one per cell (half as many, the same surface).
    rotation : RotationLike, optional
        Angles to rotate about the axes, as for ``Box``.
    align : Align or tuple of 3 Align, optional
        Align the MIN, CENTER or MAX of the bounding box to the origin; None
        (default) keeps the grid's own coordinates.
    mode : Mode, optional
        Boolean combination with the builder's part (``Mode.ADD`` …).
    **spline_options
        Passed to :func:`trispline_core.fit` (``method``, ``smoothing`` …).

    Attributes
    ----------
    spline : TriSpline
        The spline the solid was built from.
    base : float
    surface : str
    deviation : float or None
        Measured max deviation of the B-spline surface from the spline
        (None for ``surface='exact'``, where it is zero by construction).
    """

    _applies_to = [BuildPart._tag]

    def __init__(
        self,
        x: ArrayLike | TriSpline,
        y: ArrayLike | None = None,
        z: ArrayLike | None = None,
        *,
        base: float,
        surface: str = "auto",
        tolerance: float = DEFAULT_TOLERANCE,
        faces: str = "triangle",
        rotation: RotationLike = (0, 0, 0),
        align: Align | tuple[Align, Align, Align] | None = None,
        mode: Mode = Mode.ADD,
        **spline_options: Any,
    ):
        surface = check_surface(surface, "surface")
        base = check_base(base, optional=False)
        tolerance = check_tolerance(tolerance)
        if not isinstance(mode, Mode):
            raise TypeError(
                f"`mode` must be a build123d Mode (Mode.ADD, Mode.SUBTRACT, ...), "
                f"got {mode!r}; the exact/B-spline choice is `surface`"
            )
        spline = resolve_spline(x, y, z, spline_options, "TriSplineSolid")
        surface, _ = choose_surface(spline, surface, faces)
        topods = make_brep(spline, base, surface, tolerance, faces=faces)
        self.spline = spline
        self.base = base
        self.surface = surface
        self.deviation = topods.deviation
        super().__init__(part=Solid(topods), rotation=rotation, align=align, mode=mode)


def build123d_trispline_surface(
    x: TriSpline | ArrayLike,
    y: ArrayLike | None = None,
    z: ArrayLike | None = None,
    *,
    surface: str = "auto",
    tolerance: float = DEFAULT_TOLERANCE,
    faces: str = "triangle",
    **spline_options: Any,
) -> Shell:
    """The C¹ triangular-spline surface as a build123d ``Shell`` (exact faces, or B-spline faces of a few
    knot spans each).

    Parameters
    ----------
    x : (m+1,) array_like or TriSpline
        Node abscissae (then ``y`` and ``z`` are required), or a ready spline.
    y : (n+1,) array_like, optional
    z : (m+1, n+1) array_like, optional
    surface : {'auto', 'exact', 'bspline'}, optional
        ``'exact'``: a shell of 2·m·n trimmed bicubic Bézier faces, the spline
        itself.  ``'bspline'``: B-spline faces within ``tolerance``.  ``'auto'``
        (default): exact up to ``AUTO_EXACT_FACES`` faces, B-spline beyond.  (The
        same word as :class:`TriSplineSolid`'s, since build123d's ``mode`` is
        the boolean mode.)
    tolerance : float, optional
        Maximum deviation of the B-spline surface (``surface='bspline'``, or ``'auto'`` on big grids).
    faces : {'triangle', 'cell'}, optional
        Exact faces one per triangle (default) or one per cell (half as many).
    **spline_options
        Passed to :func:`trispline_core.fit` (``method``, ``smoothing`` …).

    Returns
    -------
    build123d.Shell
        In the grid's own coordinates, with ``deviation`` as :class:`TriSplineSolid`'s
        (None for exact faces).  This is a plain shape, not a builder object: add it
        to a builder with ``add(...)`` if needed.
    """
    surface = check_surface(surface, "surface")
    tolerance = check_tolerance(tolerance)
    spline: TriSpline = resolve_spline(x, y, z, spline_options, "build123d_trispline_surface")
    topods = make_brep(spline, None, surface, tolerance, faces=faces)
    shell = Shell(topods)
    shell.deviation = topods.deviation
    return shell


def build123d_trisurface(
    points: ArrayLike,
    *,
    kind: str | None = None,
    periodic: tuple[bool, bool] = (False, False),
    faces: str = "triangle",
    **spline_options: Any,
) -> Shell | Solid:
    """The exact C¹ surface through a grid of 3-D points as a build123d ``Shell``
    (a ``Solid`` when closed in both directions).

    Parameters are those of ``cq.Workplane.trisurface``: ``points`` of shape
    ``(m+1, n+1, 3)`` (or a ready vector spline), ``kind`` of parameters,
    ``periodic`` closed directions, ``faces`` one exact face per triangle or per cell,
    ``spline_options`` for ``TriSpline``.  The shell
    works in ``BuildPart`` like any surface: ``thicken(shell.faces(), 1)`` or
    ``offset(...)`` make a wall of it, ``add(solid)`` a closed body.

    >>> from build123d import Part                                          # doctest: +SKIP
    >>> shell = build123d_trisurface(points)                                # doctest: +SKIP
    """
    spline = resolve_point_spline(
        points, kind, tuple(periodic) if not isinstance(periodic, bool) else (periodic, periodic), spline_options
    )
    if all(spline.periodic):
        return Solid(make_point_solid(spline, faces=faces))
    return Shell(make_point_shell(spline, faces=faces))


def build123d_trishell(
    part: ShapeLike,
    amount: float,
    openings: ShapeLike | None = None,
    *,
    spline: TriSpline | None = None,
    base: float | None = None,
    tolerance: float = 1e-3,
) -> Solid:
    """A trispline part hollowed to a wall of ``|amount|``: build123d's ``offset(part, -t, openings)`` done right.

    OCC's thick solid (build123d ``offset`` with ``openings``, ``Solid.offset_3d``) can
    return, on these parts, an invalid solid, one whose STEP file re-reads invalid, or
    one with no cavity (``docs/shell_offset.md``); this builds the cavity from the
    spline's exact offset (:func:`trispline_cad.brep.hollow.hollow`) and checks the
    result, a STEP round trip included.

    >>> ts = TriSplineSolid(x, y, z, base=0)                                   # doctest: +SKIP
    >>> part = ts & Cylinder(20, 50)                                           # doctest: +SKIP
    >>> hollow = build123d_trishell(part, -2, part.faces().sort_by(Axis.Z)[0],
    ...                             spline=ts.spline, base=ts.base)            # doctest: +SKIP

    Parameters
    ----------
    part : build123d Part or Solid (or any shape the plugin takes)
        The trispline solid down to ``base`` (a :class:`TriSplineSolid`), trimmed by a
        vertical prism or not, in the spline's own coordinates.
    amount : float
        Wall thickness, inward: ``-2`` as in ``offset(part, -2, openings)`` (positive,
        outward, is refused).
    openings : Face or list of Face, optional
        The part's flat bottom (``part.faces().sort_by(Axis.Z)[0]``) for an open base;
        None for a closed cavity.
    spline, base : optional
        The spline and base the part was built from; default: ``part.spline`` and
        ``part.base`` (a :class:`TriSplineSolid` has them; a part trimmed from one
        does not: pass them).
    tolerance : float, optional
        Largest deviation of the cavity's offset face from the true offset surface.

    Returns
    -------
    build123d.Solid
    """
    from ..brep.hollow import footprint_faces, hollow
    from ..checks import check_real
    from ..shapes import occ_shape

    amount = check_real(amount, "amount")
    if amount > 0:
        raise ValueError(
            f"build123d_trishell(amount={amount!r}): outward shells are not supported; the wall goes "
            f"inside the part: use amount={-amount!r} (as offset(part, -t)), or build the part larger"
        )
    spline = getattr(part, "spline", None) if spline is None else spline
    base = getattr(part, "base", None) if base is None else base
    if spline is None or base is None:
        raise TypeError(
            "build123d_trishell needs the `spline` and `base` the part was built from "
            "(TriSplineSolid(...).spline and .base): a trimmed part does not carry them"
        )
    shape = occ_shape(part, "part", "to hollow")
    base = check_base(base, optional=False)
    if openings is not None:
        faces = list(openings) if isinstance(openings, (list, tuple)) else [openings]
        feet = footprint_faces(shape, base)
        if not all(any(occ_shape(f, "openings").IsPartner(g) for g in feet) for f in faces):
            raise ValueError(
                "build123d_trishell opens only the part's flat bottom (the plane z = base, "
                "part.faces().sort_by(Axis.Z)[0]); pass it, or openings=None for a closed cavity"
            )
    return Solid(hollow(spline, amount, base, shape, open_base=openings is not None, tolerance=tolerance))
