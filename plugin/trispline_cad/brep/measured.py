"""What every builder returns: an OCC shape that also says how far its faces are from the spline.

Every builder of :mod:`trispline_cad.brep` returns one shape whose OCC type the
request decides (a surface is a ``TopoDS_Shell``, a solid a ``TopoDS_Solid``,
:func:`~.bspline.make_bspline_face` a ``TopoDS_Face``), never a tuple.  The shape is
an instance of the subclass of that type defined here (:class:`MeasuredShell`,
:class:`MeasuredSolid`, :class:`MeasuredFace`, :class:`MeasuredCompound`): it *is*
the OCC shape, which OCC, CadQuery (``cq.Solid(shape)``) and build123d
(``Solid(shape)``) take as it is, with one attribute more,

* ``deviation`` — the measured largest ``|B(x, y) − S(x, y)|`` of approximating
  faces (B-spline mode, the offset side of a thickened sheet), or ``None`` where
  every face is exact (the spline itself).

Why an attribute of the shape: the number describes these very faces, travels
with them into the frameworks (CadQuery's ``Solid(shape).wrapped`` is the same
object) and is gone exactly when an OCC operation (a boolean, a fillet) makes a
new shape whose faces were not measured; there is no registry to outlive the
shape.  The framework objects say the same: :class:`~trispline_cad.TriSplineSolid`
has ``deviation`` too.
"""

from __future__ import annotations

from OCP.TopAbs import TopAbs_COMPOUND, TopAbs_FACE, TopAbs_SHELL, TopAbs_SOLID
from OCP.TopoDS import TopoDS_Compound, TopoDS_Face, TopoDS_Shape, TopoDS_Shell, TopoDS_Solid

__all__ = ["measured", "Measured", "MeasuredShell", "MeasuredSolid", "MeasuredFace", "MeasuredCompound"]


class Measured:
    """The attribute the builders' shapes add to their OCC type (see the module docstring)."""

    #: Measured largest ``|B − S|`` of approximating faces; None where every face is exact.
    deviation: float | None = None

    def __repr__(self) -> str:
        return f"<{type(self).__name__} deviation={self.deviation!r}>"

    def __reduce__(self):
        """Pickled as the plain OCC shape (OCP pickles those) and the deviation."""
        plain = type(self).__mro__[2]()
        _share(plain, self)
        return measured, (plain, self.deviation)


class MeasuredShell(Measured, TopoDS_Shell):
    """A ``TopoDS_Shell`` with ``deviation``."""


class MeasuredSolid(Measured, TopoDS_Solid):
    """A ``TopoDS_Solid`` with ``deviation``."""


class MeasuredFace(Measured, TopoDS_Face):
    """A ``TopoDS_Face`` with ``deviation``."""


class MeasuredCompound(Measured, TopoDS_Compound):
    """A ``TopoDS_Compound`` with ``deviation``."""


_BY_TYPE = {
    TopAbs_SHELL: MeasuredShell,
    TopAbs_SOLID: MeasuredSolid,
    TopAbs_FACE: MeasuredFace,
    TopAbs_COMPOUND: MeasuredCompound,
}


def _share(out: TopoDS_Shape, shape: TopoDS_Shape) -> None:
    """Make ``out`` the same shape as ``shape``: its topology, location and orientation."""
    out.TShape(shape.TShape())
    out.Location(shape.Location())
    out.Orientation(shape.Orientation())


def measured(shape: TopoDS_Shape, deviation: float | None) -> Measured:
    """``shape`` as the :class:`Measured` subclass of its type, carrying ``deviation``.

    The result shares ``shape``'s topology (its ``TShape``), location and orientation:
    it is the same shape (``IsSame`` and ``IsEqual``), not a copy of its faces.
    """
    cls = _BY_TYPE.get(shape.ShapeType())
    if cls is None:
        raise TypeError(f"a builder returned a {shape.ShapeType()}; expected a shell, solid, face or compound")
    out = cls()
    _share(out, shape)
    out.deviation = None if deviation is None else float(deviation)
    return out
