"""The table of grid readers (:data:`GRID_READERS`) and :func:`load_grid`, which dispatches on it.

The formats, the command line's help and the dispatch all come from the one mapping, as
trimesh's exporters do: to add a format, add a row.
"""

from __future__ import annotations

import os
import pathlib
from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from ..checks import check_positive, check_real
from ._base import Grid, Options, check_file, fail, one_line
from .arrays import read_csv, read_npy, read_npz
from .esri import read_asc
from .geotiff import read_tiff
from .images import read_png

__all__ = ["GridReader", "GRID_READERS", "GRID_FORMATS", "load_grid"]


class GridReader(NamedTuple):
    """One input format of :func:`load_grid`."""

    #: ``read(path, options)``: the grid in the file.
    read: Callable[[pathlib.Path, Options], Grid]
    #: What the file holds, for documentation and the command line's help.
    description: str


#: The input formats by lower-case extension: what :func:`load_grid` reads and the
#: ``trispline`` command's help.
GRID_READERS: dict[str, GridReader] = {
    ".npz": GridReader(read_npz, "exactly the arrays x (1-D), y (1-D), z (2-D, z[i, j] = f(x[i], y[j]))"),
    ".npy": GridReader(read_npy, "z only"),
    ".csv": GridReader(read_csv, "the z matrix, one ROW per x node and one column per y node (row r is x index r)"),
    ".tif": GridReader(read_tiff, "a GeoTIFF (x, y from its tags, NODATA as voids), else a heightmap image"),
    ".tiff": GridReader(read_tiff, "as .tif"),
    ".asc": GridReader(read_asc, "an ESRI ASCII grid (NODATA as voids)"),
    ".png": GridReader(read_png, "a heightmap image, 8/16-bit grey (colour read as luminance)"),
}
#: Extensions :func:`load_grid` reads.
GRID_FORMATS = tuple(GRID_READERS)


def _check_size(size) -> tuple[float, float | None] | None:
    if size is None:
        return None
    if isinstance(size, (tuple, list)):
        if len(size) != 2:
            raise ValueError(f"`size` must be a width or a (width, height) pair, got {size!r}")
        return check_positive(size[0], "size[0]"), check_positive(size[1], "size[1]")
    return check_positive(size, "size"), None


def _check_z_scale(z_scale) -> float | None:
    if z_scale is None:
        return None
    value = check_real(z_scale, "z_scale")
    if value == 0:
        raise ValueError("`z_scale` must be nonzero (the height of full white; negative puts white lowest), got 0")
    return value


def _check_grid(path: pathlib.Path, x: np.ndarray, y: np.ndarray, z: np.ndarray, voids: bool) -> None:
    """The core's own checks of a grid (one rule set for the API and the CLI), naming the file."""
    try:
        from trispline_core import check_axis, check_values  # (numba: only once a grid is read)

        x = check_axis(x, "x")
        y = check_axis(y, "y")
        check_values(z, "z", (x.size, y.size), "allow" if voids else None)
    except (ValueError, TypeError) as exc:
        raise fail(path, str(exc)) from None


def load_grid(
    path: str | os.PathLike,
    *,
    dx: float | None = None,
    dy: float | None = None,
    flip_y: bool = False,
    z_scale: float | None = None,
    size: float | tuple[float, float] | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Read the nodes and data of a grid from a file; the extension picks the format.

    Parameters
    ----------
    path : str or os.PathLike
        The file: ``.npz``, ``.npy``, ``.csv``, ``.tif``/``.tiff`` (GeoTIFF or
        heightmap), ``.asc`` (ESRI ASCII grid) or ``.png`` (heightmap); see
        :mod:`trispline_cad.readers` and :data:`GRID_READERS`.
    dx, dy : float, optional
        Node spacing along x and y for ``.npy``, ``.csv`` and heightmap images
        (default 1); files that carry their own nodes (``.npz``, GeoTIFF,
        ``.asc``) refuse them.
    flip_y : bool, optional
        Mirror the grid north–south: ``y ↦ y_0 + y_n − y`` with the data
        reversed along y.  For files whose rows run south→north where the
        convention (rasters: the first row is the northern edge) expects the
        opposite.
    z_scale : float, optional
        Heightmap images only: the height of full white (default 1; black is
        0; negative puts white lowest).  Full white is 255 for 8-bit, 65 535 for
        16-bit and 1.0 for floating-point images.
    size : float or (float, float), optional
        Heightmap images only: the extent of the picture in x from the first
        pixel centre to the last (y then follows from the aspect ratio, square
        pixels), or ``(width, height)``.  Default: one unit per pixel.

    Returns
    -------
    x : (m+1,) ndarray
    y : (n+1,) ndarray
    z : (m+1, n+1) ndarray
        float64, ``z[i, j] = f(x[i], y[j])``; the axes strictly increasing and
        everything finite, except that NODATA cells of GeoTIFF and ESRI ASCII
        grids (and NaN pixels) are NaN voids.

    Raises
    ------
    ValueError
        Missing file, a directory, unknown extension, corrupt or truncated
        data (naming the truncated header, strip or tile), object or non-numeric
        arrays, missing or extra ``.npz`` arrays, text cells or ragged rows in a
        CSV, malformed ESRI headers (naming the line and field: non-finite or
        absurd numbers too), rotated or control-point GeoTIFFs, several bands,
        unsupported sample formats (complex, odd bit depths), a NODATA value the
        pixels cannot hold, wrong shapes, NaN in ``.npz``/``.npy``/``.csv`` data,
        infinities, non-increasing axes, more than :data:`MAX_NODES` nodes or
        declared data beyond :data:`MAX_READ_BYTES` (both refused before anything
        is allocated), an option the format does not take, bad
        ``dx``/``dy``/``z_scale``/``size``.  The message is one line naming the file.
    TypeError
        ``dx``, ``dy``, ``z_scale`` or ``size`` not a real number, ``flip_y`` not a bool.

    Warns
    -----
    RasterNote
        A colour image read as luminance, an alpha channel ignored, a 16-bit
        colour PNG read as 8 bits, a GeoTIFF in degrees of longitude and latitude.

    Examples
    --------
    >>> import numpy as np, tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "z.csv"
    >>> _ = p.write_text("0, 1, 2\\n3, 4, 5\\n")
    >>> x, y, z = load_grid(p, dy=0.5)
    >>> x.tolist(), y.tolist(), float(z[1, 0])
    ([0.0, 1.0], [0.0, 0.5, 1.0], 3.0)

    An ESRI ASCII grid: its first data row is the northern edge, so it becomes
    the last y index (and ``flip_y=True`` would make it the first):

    >>> asc = p.with_name("dem.asc")
    >>> _ = asc.write_text("ncols 3\\nnrows 2\\nxllcorner 100\\nyllcorner 200\\ncellsize 10\\n"
    ...                    "NODATA_value -9999\\n1 2 3\\n4 -9999 6\\n")
    >>> x, y, z = load_grid(asc)
    >>> x.tolist(), y.tolist()
    ([105.0, 115.0, 125.0], [205.0, 215.0])
    >>> z.tolist()                        # z[i, j]: column i of the file, row 1 - j
    [[4.0, 1.0], [nan, 2.0], [6.0, 3.0]]
    """
    step_x = None if dx is None else check_positive(dx, "dx")
    step_y = None if dy is None else check_positive(dy, "dy")
    if not isinstance(flip_y, (bool, np.bool_)):
        raise TypeError(f"`flip_y` must be True or False, got {flip_y!r}")
    options = Options(step_x, step_y, _check_z_scale(z_scale), _check_size(size))
    path = check_file(path)
    suffix = path.suffix.lower()
    if suffix not in GRID_READERS:
        raise fail(path, f"unknown grid extension {path.suffix!r}; choose one of " + ", ".join(GRID_FORMATS))
    try:
        x, y, z, voids = GRID_READERS[suffix].read(path, options)
    except OSError as exc:
        raise fail(path, f"cannot be read ({exc.strerror or one_line(exc)})") from None
    if flip_y:
        y, z = y[0] + y[-1] - y[::-1], z[:, ::-1]
    _check_grid(path, x, y, z, voids)
    return x, y, np.ascontiguousarray(z)
