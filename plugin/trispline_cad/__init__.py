"""trispline_cad — C¹ triangular splines as exact OpenCascade shapes, meshes and files.

The CAD side of trispline: it turns a :class:`trispline_core.TriSpline` into
OCC B-rep shapes, triangle meshes, STEP/BREP/STL files and CAD-framework
objects.  Importing the package registers ``cadquery.Workplane.trispline`` and
``cadquery.Workplane.trisurface`` (at once if CadQuery is loaded, else as soon as it
is); every name is imported on first use.

>>> import numpy as np
>>> import trispline_cad                                       # doctest: +SKIP
>>> s = trispline_cad.TriSpline(x, y, z)                        # doctest: +SKIP
>>> solid = trispline_cad.make_brep(s, base=0.0)                # doctest: +SKIP
>>> trispline_cad.export(solid, "part.step")                    # doctest: +SKIP

One convention throughout:

* every builder (``make_*``, ``cut_solid``, ``thicken``) returns one OCC shape of the
  type the request names, carrying ``deviation`` (:mod:`.brep.measured`);
* every function that takes a shape takes it in any form :func:`.shapes.occ_shape`
  knows (OCC, CadQuery, build123d, lists; a trimesh mesh where a mesh makes sense);
* ``surface=`` (``--surface``) is the exact/B-spline choice, ``tolerance`` the
  B-spline's largest deviation, ``deflection`` a meshing shape's;
* height-field builders refuse vector splines, which ``make_point_shell`` /
  ``make_point_solid`` build.

Where to find what:

* :mod:`.brep`        — the B-rep builders: ``make_brep`` / ``choose_surface``, exact
  (``make_shell``, ``make_solid``, ``cut_solid``), B-spline (``make_bspline_face``,
  ``make_bspline_shell``, ``make_bspline_solid``), surfaces through 3-D points
  (``make_point_shell``, ``make_point_solid``), thin walls (``thicken``,
  ``make_offset_solid``), hollow parts (``hollow``: ``shell`` done right), ``check_solid``
* :mod:`.parts`       — ``make_part``: from data to a part within a tolerance, the spline
  grid, the fit and the surface chosen together (``plan_grid_part``, ``plan_scattered_part``)
* :mod:`.mesh`        — ``to_mesh`` (trimesh, sampled from the exact patches)
* :mod:`.files`       — ``export`` (the table of writers: STEP, BREP, STL, PLY, GLB, 3MF, OBJ),
  ``read_step``, ``read_brep``, ``shape_to_mesh``
* :mod:`.readers`     — ``load_grid``: grids from .npz/.npy/.csv, GeoTIFF, ESRI ASCII and
  PNG/TIFF heightmaps (the table ``GRID_READERS``); ``load_points`` for point grids;
  ``load_scattered``/``iter_scattered`` for scattered points (.xyz/.csv/.txt, .npy/.npz, LAS/LAZ)
* :mod:`.adapters`    — ``adapters.cadquery``: ``cq.Workplane.trispline``,
  ``cq.Workplane.trisurface`` and ``cq.Workplane.trishell`` (registered on import); ``adapters.build123d``:
  ``TriSplineSolid``, ``build123d_trispline_surface``, ``build123d_trisurface``, ``build123d_trishell``
  (imported on first use)
* :mod:`.preview`     — ``render``, ``part_triangles``, ``c0_twin`` (matplotlib; imported on first use)
* :mod:`.cli`         — ``main``, the ``trispline`` command (imported on first use)
* :mod:`.shapes`      — the one shape coercion: ``occ_shape``, ``shape_or_mesh``
* :mod:`.splines`     — which splines each builder takes, refused the same way everywhere
* :mod:`.checks`      — number checks with one wording
* :mod:`.outputs`     — output paths checked first, atomic writes, staged outputs
* :mod:`.termination` — SIGTERM/SIGHUP unwind like Ctrl-C; long native writes in a child process
* :mod:`.stepfiles`   — smaller STEP files: OCC's repeated geometry written once
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.util
import sys

__version__ = "0.1.0"

# Every public name is imported on first attribute access: the command line
# (``trispline --help``, argument and input errors) must not wait seconds for
# OpenCascade, CadQuery and numba.  ``cq.Workplane.trispline`` is registered as
# soon as both this package and CadQuery are imported, in either order
# (:func:`_register_cadquery`).
_LAZY = {
    "TriSpline": "trispline_core",
    "make_brep": ".brep",
    "choose_surface": ".brep",
    "make_shell": ".brep",
    "make_solid": ".brep",
    "make_bspline_face": ".brep",
    "make_bspline_shell": ".brep",
    "make_bspline_solid": ".brep",
    "MAX_EXACT_FACES": ".brep",
    "cut_solid": ".brep",
    "check_solid": ".brep",
    "thicken": ".brep.sheets",
    "make_offset_solid": ".brep.sheets",
    "make_point_shell": ".brep",
    "make_point_solid": ".brep",
    "make_part": ".parts",
    "plan_grid_part": ".parts",
    "plan_scattered_part": ".parts",
    "to_mesh": ".mesh",
    "export": ".files",
    "read_step": ".files",
    "read_brep": ".files",
    "shape_to_mesh": ".files",
    "render": ".preview",
    "main": ".cli",
    "TriSplineSolid": ".adapters.build123d",
    "build123d_trispline_surface": ".adapters.build123d",
    "build123d_trisurface": ".adapters.build123d",
    "build123d_trishell": ".adapters.build123d",
    "hollow": ".brep.hollow",
    "grid_parameters": "trispline_core",
    "load_grid": ".readers",
    "load_points": ".readers",
    "RasterNote": ".readers",
    "ReaderNote": ".readers",
    "load_scattered": ".readers",
    "iter_scattered": ".readers",
    "holds_scattered": ".readers",
}

__all__ = [
    "TriSpline",
    # brep
    "make_brep",
    "choose_surface",
    "make_shell",
    "make_solid",
    "make_bspline_face",
    "make_bspline_shell",
    "make_bspline_solid",
    "MAX_EXACT_FACES",
    # from data to a part within a tolerance (what `trispline build` does)
    "make_part",
    "plan_grid_part",
    "plan_scattered_part",
    # mesh
    "to_mesh",
    # files
    "export",
    "read_step",
    "read_brep",
    "shape_to_mesh",
    # lazy
    "render",
    "main",
    # build123d (CadQuery: cq.Workplane.trispline and cq.Workplane.trisurface, registered on import)
    "TriSplineSolid",
    "build123d_trispline_surface",
    "build123d_trisurface",
    "build123d_trishell",
    # surfaces through 3-D points
    "make_point_shell",
    "make_point_solid",
    "grid_parameters",
    # readers: height grids, grids of 3-D points, scattered points
    "load_grid",
    "load_points",
    "RasterNote",
    "ReaderNote",
    "load_scattered",
    "iter_scattered",
    "holds_scattered",
    # after user operations: thin walls, fast booleans on exact solids, checks
    "thicken",
    "make_offset_solid",
    "cut_solid",
    "check_solid",
    "hollow",
]


def __getattr__(name: str):
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(module, __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))


class _CadQueryHook(importlib.abc.MetaPathFinder):
    """Registers ``cq.Workplane.trispline`` right after ``cadquery`` is imported."""

    def find_spec(self, fullname, path, target=None):
        if fullname != "cadquery":
            return None
        sys.meta_path.remove(self)  # find the real spec, once
        spec = importlib.util.find_spec("cadquery")
        if spec is None or spec.loader is None:
            return spec
        exec_module = spec.loader.exec_module

        def exec_and_register(module):
            exec_module(module)
            importlib.import_module(".adapters.cadquery", __name__)

        spec.loader.exec_module = exec_and_register
        return spec


def _register_cadquery() -> None:
    """Import the CadQuery adapter now if CadQuery is loaded, else when it is."""
    if "cadquery" in sys.modules:
        importlib.import_module(".adapters.cadquery", __name__)
    elif not any(isinstance(f, _CadQueryHook) for f in sys.meta_path):
        sys.meta_path.insert(0, _CadQueryHook())


_register_cadquery()
