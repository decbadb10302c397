"""Reading input files: height grids (:func:`load_grid`), grids of 3-D points (:func:`load_points`)
and scattered points (:func:`load_scattered`, :func:`iter_scattered`).

One module per format family, each behind the tables that dispatch to them:

* :mod:`.table`     — :data:`GRID_READERS` (formats, help text, dispatch) and :func:`load_grid`
* :mod:`.arrays`    — ``.npz`` (x, y, z), ``.npy`` and ``.csv`` z matrices; ``.npz`` grids of 3-D
  points (:func:`load_points`, :func:`holds_points`)
* :mod:`.geotiff`   — GeoTIFF heights, TIFF heightmaps (tifffile)
* :mod:`.esri`      — ESRI ASCII grids
* :mod:`.images`    — PNG heightmaps and the picture-to-heights rule shared with TIFF
* :mod:`.scattered` — :data:`SCATTERED_READERS`, :func:`iter_scattered`, :func:`load_scattered`,
  :func:`holds_scattered` (and the rule telling points from grids), ``.npy``/``.npz`` points
* :mod:`.columns`   — scattered points in text columns (``.xyz``, ``.txt``, ``.csv``)
* :mod:`.las`       — LAS/LAZ point clouds (laspy, lazrs) and the class filter
* :mod:`._raster`, :mod:`._base` — row order and voids of rasters; limits, errors and notes

Rules every reader keeps
    Errors are one-line ValueErrors naming the file and the field, line, row or strip, and the fix.
    What a file *declares* is checked before anything is allocated: grids beyond
    :data:`MAX_NODES` nodes, and declared data beyond :data:`MAX_READ_BYTES` (a quarter of this
    machine's memory), are refused from their headers.  Files are never unpickled.

Row order of rasters (GeoTIFF, ESRI ASCII, images)
    A raster stores its rows from the top of the picture down: row 0 is the northern edge.
    trispline's grids are ``z[i, j] = f(x[i], y[j])`` with x and y increasing, so a raster's column
    ``c`` becomes x index ``c`` and its row ``r`` becomes y index ``rows − 1 − r``: north is +y, and
    the surface seen from +z looks like the picture.  A GeoTIFF whose tags say that rows run
    south→north (a negative y pixel scale) is read the way its tags say.  ``flip_y=True`` mirrors
    any grid north–south (``y ↦ y_0 + y_n − y``) for files whose rows run the other way.  Nodes sit
    at pixel centres (GeoTIFF "pixel is area", the default, and ``xllcorner``) or at the tie/corner
    points themselves ("pixel is point", ``xllcenter``).

Voids
    NODATA cells (and NaN pixels) of GeoTIFF and ESRI ASCII grids come back as NaN; a fit with
    ``method="global", smoothing="auto"`` fills them (the recursion needs every node).  NaN in
    ``.npz``/``.npy``/``.csv`` grids is refused, as are infinities everywhere.
"""

from ._base import MAX_NODES, MAX_READ_BYTES, RasterNote, ReaderNote
from .arrays import holds_points, load_points
from .scattered import (
    CHUNK_POINTS,
    MIN_POINTS,
    SCATTERED_FORMATS,
    SCATTERED_READERS,
    ScatteredPoints,
    holds_scattered,
    iter_scattered,
    load_scattered,
)
from .table import GRID_FORMATS, GRID_READERS, GridReader, load_grid

__all__ = [
    # height grids
    "load_grid",
    "GRID_READERS",
    "GRID_FORMATS",
    "GridReader",
    "MAX_NODES",
    "MAX_READ_BYTES",
    # grids of 3-D points
    "load_points",
    "holds_points",
    # scattered points
    "load_scattered",
    "iter_scattered",
    "holds_scattered",
    "ScatteredPoints",
    "SCATTERED_READERS",
    "SCATTERED_FORMATS",
    "MIN_POINTS",
    "CHUNK_POINTS",
    # notes
    "ReaderNote",
    "RasterNote",
]
