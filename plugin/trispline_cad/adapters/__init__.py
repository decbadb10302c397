"""The CAD frameworks: :mod:`.cadquery` (``cq.Workplane.trispline``) and :mod:`.build123d` (``TriSplineSolid``).

Both build their OCC shape with :func:`trispline_cad.brep.make_brep` and resolve
their arguments with the helpers of :mod:`._shared`; neither imports the other.
Only :mod:`.cadquery` is imported by ``import trispline_cad`` (to register the
Workplane method); :mod:`.build123d` is imported on first use.
"""
