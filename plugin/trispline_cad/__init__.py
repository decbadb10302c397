"""trispline_cad — C¹ triangular splines as exact OpenCascade shapes, meshes and files.

The CAD side of trispline: it turns a :class:`trispline_core.TriSpline` into
OCC B-rep shapes, triangle meshes, STEP/BREP/STL files and CAD-framework
objects.  Importing the package registers ``cadquery.Workplane.trispline``.

>>> import numpy as np
>>> import trispline_cad                                       # doctest: +SKIP
>>> s = trispline_cad.TriSpline(x, y, z)                        # doctest: +SKIP
>>> solid = trispline_cad.make_solid(s, base=0.0)               # doctest: +SKIP
>>> trispline_cad.export(solid, "part.step")                    # doctest: +SKIP

Where to find what:

* :mod:`.occ`       — exact B-rep: ``make_shell``, ``make_solid``, B-spline variants
* :mod:`.mesh`      — ``to_mesh`` (trimesh, sampled from the exact patches)
* :mod:`.files`     — ``export`` (STEP, BREP, STL, PLY, GLB, 3MF), ``read_step``, ``read_brep``
* :mod:`.cadquery`  — ``cq.Workplane.trispline`` (registered on import)
* :mod:`.build123d` — ``TriSplineSolid``, ``trispline_surface`` (imported on first use)
* :mod:`.preview`   — ``render`` (matplotlib; imported on first use)
* :mod:`.cli`       — ``main``, the ``trispline`` command (imported on first use)
"""

from __future__ import annotations

import importlib

from trispline_core import TriSpline

from . import cadquery  # noqa: F401  (registers cq.Workplane.trispline)
from .files import export, read_brep, read_step
from .mesh import to_mesh
from .occ import MAX_EXACT_FACES, make_bspline_face, make_bspline_solid, make_shell, make_solid

__version__ = "0.1.0"

# Names whose modules are heavy (matplotlib, build123d) or only needed by the
# command line: imported on first attribute access, so that ``import
# trispline_cad`` stays light.
_LAZY = {
    "render": "preview",
    "main": "cli",
    "TriSplineSolid": "build123d",
    "trispline_surface": "build123d",
}

__all__ = [
    "TriSpline",
    # occ
    "make_shell", "make_solid", "make_bspline_face", "make_bspline_solid", "MAX_EXACT_FACES",
    # mesh
    "to_mesh",
    # files
    "export", "read_step", "read_brep",
    # lazy
    "render", "main", "TriSplineSolid", "trispline_surface",
]


def __getattr__(name: str):
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
