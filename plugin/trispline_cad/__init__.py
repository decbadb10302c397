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

* :mod:`.brep`      — exact B-rep (``brep.exact``: ``make_shell``, ``make_solid``) and
  the B-spline approximation (``brep.bspline``: ``make_bspline_face``, ``make_bspline_solid``)
* :mod:`.mesh`      — ``to_mesh`` (trimesh, sampled from the exact patches)
* :mod:`.files`     — ``export`` (the table of writers: STEP, BREP, STL, PLY, GLB, 3MF),
  ``read_step``, ``read_brep``
* :mod:`.grids`     — ``load_grid``: grids from .npz/.npy/.csv files
* :mod:`.adapters`  — ``adapters.cadquery``: ``cq.Workplane.trispline`` (registered on
  import); ``adapters.build123d``: ``TriSplineSolid``, ``trispline_surface`` (imported on
  first use)
* :mod:`.preview`   — ``render``, ``c0_twin`` (matplotlib; imported on first use)
* :mod:`.cli`       — ``main``, the ``trispline`` command (imported on first use)
* :mod:`._common`   — small helpers shared by all of them: number checks, axis
  refinement, output paths and atomic writes
"""

from __future__ import annotations

import importlib

from trispline_core import TriSpline

from .adapters import cadquery as _cadquery  # noqa: F401  (importing it registers cq.Workplane.trispline)
from .brep import MAX_EXACT_FACES, make_bspline_face, make_bspline_solid, make_shell, make_solid
from .files import export, read_brep, read_step
from .mesh import to_mesh

__version__ = "0.1.0"

# Names whose modules are heavy (matplotlib, build123d) or only needed by the
# command line: imported on first attribute access, so that ``import
# trispline_cad`` stays light.
_LAZY = {
    "render": "preview",
    "main": "cli",
    "TriSplineSolid": "adapters.build123d",
    "trispline_surface": "adapters.build123d",
}

__all__ = [
    "TriSpline",
    # brep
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
