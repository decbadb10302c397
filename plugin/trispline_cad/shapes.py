"""The one shape coercion: every entry point that takes a shape turns it into an OCC shape here.

:func:`occ_shape` accepts an OCC ``TopoDS_Shape``; anything wrapping one in
``.wrapped`` (CadQuery ``Shape``, build123d ``Shape``, ``Part``, ``Sketch``,
``Curve`` and part objects such as :class:`~trispline_cad.TriSplineSolid`); a
CadQuery ``Workplane`` (the shapes on its stack); a build123d builder
(``BuildPart``, ``BuildSketch``, ``BuildLine``: what it has built); and a non-empty
list or tuple of those (build123d ``ShapeList``).  Several shapes become one
compound, as CadQuery's own exporters do with a Workplane.  :func:`shape_or_mesh`
also lets a ``trimesh.Trimesh`` through, for the entry points where a mesh makes
sense (the mesh formats of :func:`~trispline_cad.files.export`, the pictures of
:func:`~trispline_cad.preview.render`).

Used by ``export``, ``render``, ``part_triangles``, ``shape_to_mesh``, ``is_valid``,
``cut_solid`` and ``check_solid``.  OCC is imported when a shape is coerced, not
when this module is (the command line parses its arguments without it); CadQuery,
build123d and trimesh are never imported here: an object of theirs can only exist
once its framework is loaded.
"""

from __future__ import annotations

import sys
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import trimesh
    from OCP.TopoDS import TopoDS_Shape

__all__ = ["occ_shape", "shape_or_mesh", "SHAPE_KINDS", "ShapeLike"]

#: Any object :func:`occ_shape` takes (see :data:`SHAPE_KINDS`); an annotation, not a check.
ShapeLike = Any

#: What :func:`occ_shape` accepts, as its errors word it.
SHAPE_KINDS = (
    "an OCC TopoDS_Shape, a CadQuery Workplane or Shape, a build123d shape, part or builder "
    "(BuildPart, BuildSketch, BuildLine), or a list of them"
)

#: The public attribute holding what a build123d builder has built, per builder class name.
_BUILDER_RESULTS = {"BuildPart": "part", "BuildSketch": "sketch", "BuildLine": "line"}


def _refuse(obj: Any, name: str, also: str) -> TypeError:
    kinds = SHAPE_KINDS + (f", or {also}" if also else "")
    return TypeError(f"`{name}` must be {kinds}; got {type(obj).__module__}.{type(obj).__qualname__}")


def _is_mesh(obj: Any) -> bool:
    trimesh = sys.modules.get("trimesh")  # a mesh exists only if trimesh is loaded
    return trimesh is not None and isinstance(obj, trimesh.Trimesh)


def _compound(shapes: list) -> TopoDS_Shape:
    if len(shapes) == 1:
        return shapes[0]
    from OCP.BRep import BRep_Builder
    from OCP.TopoDS import TopoDS_Compound

    compound, builder = TopoDS_Compound(), BRep_Builder()
    builder.MakeCompound(compound)
    for shape in shapes:
        builder.Add(compound, shape)
    return compound


def occ_shape(obj: Any, name: str = "obj", purpose: str = "to use", *, also: str = "") -> TopoDS_Shape:
    """The OCC shape of ``obj``: a finished part in any of the forms the module docstring lists.

    Parameters
    ----------
    obj
        The shape, part, Workplane, builder, or a list of them.
    name : str, optional
        The argument named in errors (``"tool"``, ``"part"`` …).
    purpose : str, optional
        What the shape is for, in errors (``"to draw"``, ``"to export"``).
    also : str, optional
        Further kinds the caller accepts, appended to the TypeError's list
        (``"a TriSpline"`` for :func:`~trispline_cad.preview.render`).

    Returns
    -------
    OCP.TopoDS.TopoDS_Shape
        Never null; a ``TopoDS_Compound`` when ``obj`` holds several shapes.

    Raises
    ------
    TypeError
        ``obj`` is none of those (a mesh included: see :func:`shape_or_mesh`).
    ValueError
        It is a null shape, or a Workplane, builder or list without any shape.
    """
    from OCP.TopoDS import TopoDS_Shape

    build123d = sys.modules.get("build123d")
    if isinstance(obj, TopoDS_Shape):
        shape = obj
    elif build123d is not None and isinstance(obj, build123d.Shape):  # Part, Solid, Sketch, part objects …
        if not obj:  # build123d: no shape held (its .wrapped asserts)
            raise ValueError(f"`{name}` is an empty build123d {type(obj).__name__}: there is no shape {purpose}")
        shape = obj.wrapped
    elif isinstance(getattr(obj, "wrapped", None), TopoDS_Shape):
        shape = obj.wrapped  # CadQuery shapes
    else:
        return _gathered(obj, name, purpose, also)
    if shape.IsNull():
        raise ValueError(f"`{name}` is a null OCC shape: there is nothing {purpose}")
    return shape


def _gathered(obj: Any, name: str, purpose: str, also: str) -> TopoDS_Shape:
    """The shapes a Workplane, a build123d builder or a list holds, as one shape."""
    cadquery, build123d = sys.modules.get("cadquery"), sys.modules.get("build123d")
    if cadquery is not None and isinstance(obj, cadquery.Workplane):
        items = [item for item in obj.vals() if isinstance(item, cadquery.Shape)]  # not points, locations
        if not items:
            raise ValueError(
                f"`{name}`: the Workplane holds no shape {purpose} ({len(obj.vals())} objects on "
                "its stack, none of them a solid, face or other shape)"
            )
        return _compound([occ_shape(item, name, purpose) for item in items])
    if build123d is not None and isinstance(obj, build123d.Builder):
        attribute = next((a for cls, a in _BUILDER_RESULTS.items() if type(obj).__name__ == cls), None)
        if attribute is None:
            raise _refuse(obj, name, also)
        built = getattr(obj, attribute)
        if not built:  # None, or a build123d shape holding nothing
            raise ValueError(
                f"`{name}`: the {type(obj).__name__} holds no shape {purpose} (nothing was "
                f"built in it: its .{attribute} is empty)"
            )
        return occ_shape(built, name, purpose)
    if isinstance(obj, (list, tuple)) and not _is_mesh(obj):
        if not obj:
            raise ValueError(f"`{name}` is an empty {type(obj).__name__}: there is no shape {purpose}")
        return _compound([occ_shape(item, f"{name}[{k}]", purpose) for k, item in enumerate(obj)])
    raise _refuse(obj, name, also)


def shape_or_mesh(
    obj: Any, name: str = "obj", purpose: str = "to use", *, also: str = ""
) -> TopoDS_Shape | trimesh.Trimesh:
    """``obj`` itself if it is a ``trimesh.Trimesh`` with faces, else :func:`occ_shape` of it.

    Raises ValueError for a mesh without faces, and what :func:`occ_shape` raises
    (its TypeError lists a mesh among the accepted kinds).
    """
    if _is_mesh(obj):
        if len(obj.faces) == 0:
            raise ValueError(f"`{name}` is a mesh without faces: there is nothing {purpose}")
        return obj
    return occ_shape(obj, name, purpose, also="a trimesh.Trimesh" + (f", or {also}" if also else ""))
