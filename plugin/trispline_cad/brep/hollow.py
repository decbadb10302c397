"""Hollow trispline parts the way CadQuery's ``shell`` and build123d's ``offset`` should: :func:`hollow`.

OCC's ``BRepOffsetAPI_MakeThickSolid`` (CadQuery ``Workplane.shell``, build123d
``offset(..., openings=...)``) offsets every face of the part and intersects the
offsets; on a trispline solid made of exact trimmed Bézier patches and trimmed by a
tool it can return a solid that BRepCheck rejects, or that it accepts but whose STEP
file re-reads invalid, or with no cavity at all (``docs/shell_offset.md`` has the
measured table).  :func:`hollow` asks OCC to offset nothing but a planar footprint:

* the part ``P`` is the trispline solid ``S`` (surface on top, down to ``z = base``)
  trimmed by a vertical prism (or not trimmed): its footprint is its planar bottom
  face(s) at ``z = base``, and ``P = S ∩ prism(footprint)`` is verified;
* erosion by ``t`` distributes over intersection, so the cavity is the solid under the
  offset surface (:func:`~.thicken.make_offset_solid`, built from the spline, not by
  OCC) intersected with the footprint's prism inset by ``t`` (a 2-D offset of its
  wires, arcs at concave corners), open through the base or closed ``t`` above it;
* the result ``P − cavity`` is checked: one valid solid, the volume ``V(P) − V(cavity)``,
  a STEP file written and re-read valid (:func:`~._validation.check_solid`).

The framework methods are ``cq.Workplane.trishell`` (:mod:`..adapters.cadquery`) and
``build123d_trishell`` (:mod:`..adapters.build123d`).
"""

from __future__ import annotations

from OCP.BRep import BRep_Tool
from OCP.BRepAlgoAPI import BRepAlgoAPI_Common, BRepAlgoAPI_Cut, BRepAlgoAPI_Fuse
from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeFace, BRepBuilderAPI_NurbsConvert, BRepBuilderAPI_Transform
from OCP.BRepGProp import BRepGProp
from OCP.BRepLib import BRepLib
from OCP.BRepOffsetAPI import BRepOffsetAPI_MakeOffset
from OCP.BRepPrimAPI import BRepPrimAPI_MakePrism
from OCP.Geom import Geom_OffsetCurve, Geom_TrimmedCurve
from OCP.GeomAbs import GeomAbs_Arc, GeomAbs_Plane
from OCP.GeomAdaptor import GeomAdaptor_Surface
from OCP.gp import gp_Trsf, gp_Vec
from OCP.GProp import GProp_GProps
from OCP.ShapeFix import ShapeFix_Face
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_REVERSED, TopAbs_SOLID, TopAbs_WIRE
from OCP.TopExp import TopExp_Explorer
from OCP.TopoDS import TopoDS, TopoDS_Shape

from trispline_core import TriSpline

from ..checks import check_real, check_tolerance
from ..shapes import ShapeLike, occ_shape
from ..splines import check_height_field
from ._validation import check_solid
from .measured import MeasuredSolid, measured

__all__ = ["hollow", "footprint_faces", "DEFAULT_TOLERANCE"]

#: Default largest deviation of the cavity's offset face from the true offset surface.
DEFAULT_TOLERANCE = 1e-3

#: Volumes that must agree (a trimmed part against S ∩ prism of its footprint): OCC's booleans on exact
#: patches differ by ~1e-4.
_REL = 1e-3


def _volume(shape: TopoDS_Shape) -> float:
    props = GProp_GProps()
    BRepGProp.VolumeProperties_s(shape, props)
    return props.Mass()


def _faces(shape: TopoDS_Shape) -> list:
    out, exp = [], TopExp_Explorer(shape, TopAbs_FACE)
    while exp.More():
        out.append(TopoDS.Face_s(exp.Current()))
        exp.Next()
    return out


def _count(shape: TopoDS_Shape, kind) -> int:
    n, exp = 0, TopExp_Explorer(shape, kind)
    while exp.More():
        n += 1
        exp.Next()
    return n


def footprint_faces(part: TopoDS_Shape, base: float, tol: float = 1e-6) -> list:
    """The planar faces of ``part`` in the plane ``z = base`` whose outward normal points down."""
    out = []
    for face in _faces(part):
        surface = GeomAdaptor_Surface(BRep_Tool.Surface_s(face))
        if surface.GetType() != GeomAbs_Plane:
            continue
        plane = surface.Plane()
        normal = plane.Axis().Direction()
        if abs(abs(normal.Z()) - 1.0) > 1e-9 or abs(plane.Location().Z() - base) > tol * max(1.0, abs(base)):
            continue
        down = (normal.Z() < 0) != (face.Orientation() == TopAbs_REVERSED)
        if down:
            out.append(face)
    return out


def _boolean(op, a: TopoDS_Shape, b: TopoDS_Shape, what: str) -> TopoDS_Shape:
    algo = op(a, b)
    if not algo.IsDone():
        raise ValueError(f"hollow: the boolean {what} failed in OCC")
    return algo.Shape()


def _translated(shape: TopoDS_Shape, dz: float) -> TopoDS_Shape:
    trsf = gp_Trsf()
    trsf.SetTranslation(gp_Vec(0.0, 0.0, dz))
    return BRepBuilderAPI_Transform(shape, trsf, True).Shape()


def _prism(face, z_from: float, height: float, z_face: float) -> TopoDS_Shape:
    return BRepPrimAPI_MakePrism(_translated(face, z_from - z_face), gp_Vec(0.0, 0.0, height)).Shape()


def _inset(face, thickness: float):
    """``face`` (planar, horizontal) shrunk by ``thickness`` in its plane: its 2-D erosion, as B-spline edges."""
    algo = BRepOffsetAPI_MakeOffset(face, GeomAbs_Arc)
    algo.Perform(-thickness)
    if not algo.IsDone():
        raise ValueError(
            f"hollow: the footprint cannot be inset by {thickness:g} (the wall is thicker than "
            "half the part's width somewhere); choose a thinner wall"
        )
    wires = []
    exp = TopExp_Explorer(algo.Shape(), TopAbs_WIRE)
    while exp.More():
        wires.append(TopoDS.Wire_s(exp.Current()))
        exp.Next()
    if not wires:
        raise ValueError(f"hollow: nothing is left of the footprint inset by {thickness:g}; choose a thinner wall")
    surface = BRep_Tool.Surface_s(face)

    # the outer wire is the one enclosing the largest area
    def area(wire):
        f = BRepBuilderAPI_MakeFace(surface, wire, True).Face()
        props = GProp_GProps()
        BRepGProp.SurfaceProperties_s(f, props)
        return abs(props.Mass())

    wires.sort(key=area, reverse=True)
    maker = BRepBuilderAPI_MakeFace(surface, wires[0], True)
    for wire in wires[1:]:
        maker.Add(wire)
    inset = maker.Face()
    fix = ShapeFix_Face(inset)
    fix.Perform()
    inset = fix.Face()
    BRepLib.BuildCurves3d_s(inset)
    if not _has_offset_curves(inset):  # lines and circles (an inset rectangle or circle) stay exact
        return inset
    # OCC's STEP writer drops Geom_OffsetCurve edges: convert them to B-splines first.  Only then:
    # GProp integrates planar faces bounded by rational B-splines poorly (the inset circle of the
    # circle-trimmed DEM plaque as a B-spline: area 1732.16 for π·23.5² = 1734.94), and the
    # volume checks below would refuse a right result
    return BRepBuilderAPI_NurbsConvert(inset, True).Shape()


def _has_offset_curves(face) -> bool:
    """Does an edge of ``face`` lie on a ``Geom_OffsetCurve`` (or a trimmed one)?"""
    exp = TopExp_Explorer(face, TopAbs_EDGE)
    while exp.More():
        curve = BRep_Tool.Curve_s(TopoDS.Edge_s(exp.Current()), 0.0, 1.0)
        while curve is not None and isinstance(curve, Geom_TrimmedCurve):
            curve = curve.BasisCurve()
        if curve is None or isinstance(curve, Geom_OffsetCurve):
            return True
        exp.Next()
    return False


def hollow(
    spline: TriSpline,
    thickness: float,
    base: float,
    part: ShapeLike | None = None,
    *,
    open_base: bool = True,
    surface: str = "auto",
    tolerance: float = DEFAULT_TOLERANCE,
    step: bool = True,
) -> MeasuredSolid:
    """The trispline part hollowed to a wall of ``|thickness|``: what ``shell(-t)`` should give.

    Parameters
    ----------
    spline : TriSpline
        The height field the part's top was built from.
    thickness : float
        Wall thickness; the wall is always inside the part (CadQuery's ``shell(-t)``,
        build123d's ``offset(part, -t)``), so a negative value means the same as its
        magnitude.
    base : float
        The z level of the part's flat bottom (the ``base`` it was built with).
    part : shape, optional
        The part in the spline's coordinates (OCC, CadQuery or build123d shape): the
        trispline solid down to ``base``, trimmed by a vertical prism or not.  Default:
        ``make_brep(spline, base, surface)``.
    open_base : bool, optional
        True (default): the bottom is open, as ``faces("<Z").shell(-t)``; False: a
        closed cavity (the bottom ``t`` thick too), as ``shell(-t)`` on the solid.
    surface : {'auto', 'exact', 'bspline'}, optional
        The surface of the default part.
    tolerance : float, optional
        Largest deviation of the cavity's offset face from the true offset surface.
    step : bool, optional
        Also check that a STEP file of the result re-reads valid (default True).

    Returns
    -------
    MeasuredSolid
        One valid solid of volume ``V(part) − V(cavity)``; ``deviation`` is the
        offset face's measured largest vertical distance from the true offset.

    Raises
    ------
    ValueError
        If the part has no flat bottom at ``base``, is not the trispline solid
        trimmed by a vertical prism, the offset folds over itself, or the wall is
        too thick for the footprint.
    """
    from . import make_brep
    from .sheets import make_offset_solid

    check_height_field(spline, "hollow")
    t = abs(check_real(thickness, "thickness"))
    if t == 0:
        raise ValueError("`thickness` must not be 0")
    base = check_real(base, "base")
    tolerance = check_tolerance(tolerance)
    full = make_brep(spline, base, surface)
    part = full if part is None else occ_shape(part, "part", "to hollow")
    if _count(part, TopAbs_SOLID) != 1:
        raise ValueError(f"hollow: the part must be one solid, got {_count(part, TopAbs_SOLID)}")
    feet = footprint_faces(part, base)
    if not feet:
        raise ValueError(
            f"hollow: the part has no flat bottom face at z = base = {base!r}: trishell hollows "
            "the solid under a trispline surface (Workplane.trispline / TriSplineSolid with that "
            "base), trimmed by a vertical prism or not"
        )
    x0, x1, y0, y1 = spline.bounds
    top = float(spline.bezier_ordinates().max())
    low = base - t - 1.0
    height = top - low + 2.0
    prisms = [_prism(face, low - 1.0, height + 1.0, base) for face in feet]
    v_part = _volume(part)

    def area(face) -> float:
        props = GProp_GProps()
        BRepGProp.SurfaceProperties_s(face, props)
        return abs(props.Mass())

    untouched = (
        abs(v_part - _volume(full)) <= _REL * v_part
        and len(feet) == 1
        and abs(area(feet[0]) - (x1 - x0) * (y1 - y0)) <= _REL * (x1 - x0) * (y1 - y0)
    )
    if part is not full and not untouched:  # S itself (moved back, or re-read) needs no boolean
        reach = prisms[0]
        for p in prisms[1:]:
            reach = _boolean(BRepAlgoAPI_Fuse, reach, p, "of the footprint prisms")
        v_check = _volume(_boolean(BRepAlgoAPI_Common, full, reach, "S ∩ prism(footprint)"))
        if abs(v_check - v_part) > _REL * max(v_part, 1.0) + 1e-9 * (x1 - x0) * (y1 - y0) * height:
            raise ValueError(
                f"hollow: the part (volume {v_part:.6g}) is not the trispline solid trimmed by the "
                f"vertical prism of its bottom face (that would be {v_check:.6g}); trishell hollows "
                "parts whose sides are vertical (a plaque cut to any outline), with the trispline "
                "surface on top"
            )
    core = make_offset_solid(spline, t, low, tolerance)
    cavity_from = low - 1.0 if open_base else base + t
    result = part
    v_cavity = 0.0
    for face in feet:
        inset = _inset(face, t)
        inner = _prism(inset, cavity_from, top + 1.0 - cavity_from, base)
        cavity = _boolean(BRepAlgoAPI_Common, core, inner, "offset core ∩ inset prism")
        v_cavity += _volume(cavity)
        if open_base:  # the cavity reaches down to the core's bottom at `low`, below the part
            v_cavity -= area(inset) * (base - low)
        result = _boolean(BRepAlgoAPI_Cut, result, cavity, "part − cavity")
    if v_cavity <= 0:
        raise ValueError(f"hollow: no cavity is left with a wall of {t:g}; choose a thinner wall")
    exp = TopExp_Explorer(result, TopAbs_SOLID)
    solid = TopoDS.Solid_s(exp.Current()) if exp.More() and _count(result, TopAbs_SOLID) == 1 else result
    solid = check_solid(solid, f"hollow(thickness={t!r})", v_part - v_cavity, rel=1e-4, step=step)
    return measured(solid, core.deviation)
