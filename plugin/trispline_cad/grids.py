"""Reading input grids from files: :func:`load_grid`.

The formats, chosen by extension (the table :data:`GRID_READERS`):

* ``.npz`` — exactly three arrays ``x`` (1-D), ``y`` (1-D) and ``z`` (2-D,
  ``z[i, j] = f(x[i], y[j])``);
* ``.npy`` — ``z`` only; the nodes are ``x = dx · (0, 1, …)``, ``y = dy · (0, 1, …)``
  (unit spacing unless ``dx``/``dy`` are given);
* ``.csv`` — a comma-separated z matrix: row ``r`` holds ``z[r, :]``, that is,
  ROWS RUN ALONG x and columns along y; spacing as for ``.npy``;
* ``.tif``/``.tiff`` — a GeoTIFF (heights in model units, nodes from its
  ModelPixelScale and ModelTiepoint tags or an axis-aligned
  ModelTransformation, GDAL_NODATA pixels as voids), or, without those tags, a
  heightmap image;
* ``.asc`` — an ESRI ASCII grid (header ``ncols``, ``nrows``,
  ``xllcorner``/``xllcenter``, ``yllcorner``/``yllcenter``, ``cellsize`` or
  ``dx`` and ``dy``, optional ``NODATA_value``; NODATA cells are voids);
* ``.png`` — a heightmap image: 8- or 16-bit grey (colour is read as its
  luminance, with a :class:`RasterNote`); full white is ``z_scale`` high, and the
  picture spans ``size`` (default one unit per pixel).

Row order of rasters (GeoTIFF, ESRI ASCII, images)
    A raster stores its rows from the top of the picture down: row 0 is the
    northern edge.  trispline's grids are ``z[i, j] = f(x[i], y[j])`` with x and
    y increasing, so a raster's column ``c`` becomes x index ``c`` and its row
    ``r`` becomes y index ``rows − 1 − r``: north is +y, and the surface seen from
    +z looks like the picture.  A GeoTIFF whose tags say that rows run
    south→north (a negative y pixel scale) is read the way its tags say.
    ``flip_y=True`` mirrors any grid north–south (``y ↦ y_0 + y_n − y``) for
    files whose rows run the other way (an array saved with row 0 at the
    smallest y).  Nodes sit at pixel centres (GeoTIFF "pixel is area", the
    default, and ``xllcorner``) or at the tie/corner points themselves
    ("pixel is point", ``xllcenter``).

Voids
    NODATA cells (and NaN pixels) of GeoTIFF and ESRI ASCII grids come back as
    NaN; a fit with ``method="global", smoothing="auto"`` fills them (the
    recursion needs every node).  NaN in ``.npz``/``.npy``/``.csv`` data is refused,
    as are infinities everywhere.

Files are never unpickled (``allow_pickle=False``), and the declared shapes of
``.npy``/``.npz`` arrays and of rasters are checked before any data is read:
grids of more than :data:`MAX_NODES` nodes are refused.  Every problem is a
ValueError whose one-line message names the file and what is wrong with it.
"""

from __future__ import annotations

import math
import os
import pathlib
import warnings
import zipfile
from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from ._common import check_positive, check_real

__all__ = ["load_grid", "load_points", "holds_points", "MAX_NODES", "GRID_FORMATS", "GRID_READERS", "RasterNote"]

#: The largest grid accepted, in nodes (``(m+1)(n+1)``): 160 MB of float64.
MAX_NODES = 20_000_000

_NPZ_KEYS = ("x", "y", "z")

#: ITU-R BT.601 luma weights (what Pillow's ``convert("L")`` uses) for colour heightmaps.
_LUMA = (0.299, 0.587, 0.114)


class RasterNote(UserWarning):
    """Something :func:`load_grid` did to a raster that its user should know (colour read as
    luminance, an alpha channel ignored, coordinates in degrees); the ``trispline`` command
    prints it as ``trispline: note: …``."""


def _note(path: pathlib.Path, text: str) -> None:
    warnings.warn(f"{str(path)!r}: {text}", RasterNote, stacklevel=4)


class _Grid(NamedTuple):
    """What a reader found: the nodes, ``z[i, j] = f(x[i], y[j])``, and whether NaN marks voids."""

    x: np.ndarray
    y: np.ndarray
    z: np.ndarray
    voids: bool = False

def _fail(path: pathlib.Path, problem: str) -> ValueError:
    return ValueError(f"{str(path)!r}: {problem}")


def _check_header(path: pathlib.Path, name: str, shape: tuple, dtype: np.dtype, ndim: int) -> None:
    """Refuse object/non-numeric dtypes, wrong dimensions and oversized shapes."""
    if dtype.hasobject:
        raise _fail(path, f"array {name!r} holds Python objects (dtype {dtype}); only numeric "
                          "arrays are read (pickles are never loaded)")
    if dtype.kind not in "biuf":
        raise _fail(path, f"array {name!r} must be real numbers, got dtype {dtype}")
    if len(shape) != ndim:
        raise _fail(path, f"array {name!r} must be {ndim}-D, got shape {tuple(shape)}")
    size = math.prod(shape)
    if size > MAX_NODES:
        raise _fail(path, f"array {name!r} declares shape {tuple(shape)} = {size:,} values, more than "
                          f"the limit of {MAX_NODES:,} nodes")


def _read_npy_header(handle, path: pathlib.Path, name: str):
    try:
        version = np.lib.format.read_magic(handle)
        if version == (1, 0):
            shape, fortran, dtype = np.lib.format.read_array_header_1_0(handle)
        elif version in ((2, 0), (3, 0)):
            shape, fortran, dtype = np.lib.format.read_array_header_2_0(handle)
        else:
            raise ValueError(f"unsupported .npy version {version}")
    except (ValueError, OSError, EOFError, SyntaxError) as exc:
        raise _fail(path, f"array {name!r} is not a valid .npy array ({_one_line(exc)})") from None
    return tuple(shape), dtype


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__


def _load_npz(path: pathlib.Path) -> dict[str, np.ndarray]:
    try:
        with zipfile.ZipFile(path) as archive:
            members = {n[:-4] if n.endswith(".npy") else n: n for n in archive.namelist()}
            missing = [k for k in _NPZ_KEYS if k not in members]
            extra = sorted(set(members) - set(_NPZ_KEYS))
            if missing or extra:
                parts = []
                if missing:
                    parts.append("missing " + ", ".join(map(repr, missing)))
                if extra:
                    parts.append("unexpected " + ", ".join(map(repr, extra)))
                raise _fail(path, "an .npz grid must hold exactly the arrays 'x', 'y', 'z'; "
                                  + " and ".join(parts))
            for key, ndim in zip(_NPZ_KEYS, (1, 1, 2)):
                with archive.open(members[key]) as handle:
                    shape, dtype = _read_npy_header(handle, path, key)
                _check_header(path, key, shape, dtype, ndim)
    except zipfile.BadZipFile as exc:
        raise _fail(path, f"not a valid .npz archive ({_one_line(exc)})") from None
    try:
        with np.load(path, allow_pickle=False) as archive:
            return {key: archive[key] for key in _NPZ_KEYS}
    except (ValueError, OSError, EOFError, zipfile.BadZipFile, KeyError) as exc:
        raise _fail(path, f"corrupt or truncated .npz data ({_one_line(exc)})") from None


def _load_npy(path: pathlib.Path) -> np.ndarray:
    with open(path, "rb") as handle:
        shape, dtype = _read_npy_header(handle, path, "z")
    _check_header(path, "z", shape, dtype, 2)
    try:
        return np.load(path, allow_pickle=False)
    except (ValueError, OSError, EOFError) as exc:
        raise _fail(path, f"corrupt or truncated .npy data ({_one_line(exc)})") from None


def _load_csv(path: pathlib.Path) -> np.ndarray:
    rows: list[np.ndarray] = []
    width = None
    total = 0
    try:
        with open(path, encoding="utf-8-sig", newline="") as handle:
            for number, line in enumerate(handle, start=1):
                text = line.strip()
                if not text:
                    continue
                cells = [cell.strip() for cell in text.split(",")]
                try:
                    row = np.array(cells, dtype=float)
                except ValueError:
                    column = next(c for c, cell in enumerate(cells, start=1) if not _is_number(cell))
                    raise _fail(path, f"line {number}, column {column}: {cells[column - 1][:40]!r} "
                                      "is not a number") from None
                if width is None:
                    width = row.size
                elif row.size != width:
                    raise _fail(path, f"line {number} has {row.size} values but the first row has "
                                      f"{width}; every row must be equally long")
                total += row.size
                if total > MAX_NODES:
                    raise _fail(path, f"more than the limit of {MAX_NODES:,} nodes")
                rows.append(row)
    except UnicodeDecodeError:
        raise _fail(path, "not a UTF-8 text file") from None
    if not rows:
        raise _fail(path, "the file holds no numbers")
    return np.vstack(rows)


def _is_number(cell: str) -> bool:
    try:
        float(cell)
    except ValueError:
        return False
    return True




# --------------------------------------------------------------------------- options

class _Options(NamedTuple):
    """The caller's options, validated but not defaulted (None: not given)."""

    dx: float | None
    dy: float | None
    z_scale: float | None
    size: tuple[float, float | None] | None


def _refuse(path: pathlib.Path, options: _Options, names: tuple[str, ...], why: str) -> None:
    given = [name for name in names if getattr(options, name) is not None]
    if given:
        raise _fail(path, f"{why}; do not give {'/'.join(given)}")


def _no_image_options(path: pathlib.Path, options: _Options, what: str) -> None:
    _refuse(path, options, ("z_scale", "size"),
            f"{what} holds heights, not an image; z_scale and size are for heightmap images "
            "(.png, or a .tif without geo tags)")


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
        raise ValueError("`z_scale` must be nonzero (the height of full white; negative puts white lowest), "
                         "got 0")
    return value


# --------------------------------------------------------------------------- rasters

def _check_raster_size(path: pathlib.Path, rows: int, cols: int) -> None:
    if rows * cols > MAX_NODES:
        raise _fail(path, f"a raster of {cols:,} × {rows:,} pixels = {rows * cols:,} nodes, more than the "
                          f"limit of {MAX_NODES:,}; resample it first (e.g. gdal_translate -outsize)")
    if rows < 2 or cols < 2:
        raise _fail(path, f"a raster of {cols} × {rows} pixels; at least 2 × 2 are needed (one cell)")


def _from_rows(rows: np.ndarray, xs: np.ndarray, ys: np.ndarray, voids: bool) -> _Grid:
    """The grid of a raster whose ``rows[r, c]`` lies at ``(xs[c], ys[r])``, axes made increasing."""
    z = np.asarray(rows, dtype=float)
    if xs[-1] < xs[0]:
        xs, z = xs[::-1], z[:, ::-1]
    if ys[-1] < ys[0]:                           # north-up: the first row is the northern edge
        ys, z = ys[::-1], z[::-1, :]
    return _Grid(np.array(xs, dtype=float), np.array(ys, dtype=float), np.ascontiguousarray(z.T), voids)


def _voids(path: pathlib.Path, data: np.ndarray, nodata: float | None) -> np.ndarray:
    """``data`` as float64 with NODATA (compared in the data's own type, as GDAL does) and NaN as NaN."""
    z = np.array(data, dtype=float)
    if nodata is not None and not math.isnan(nodata):
        if data.dtype.kind == "f":
            mask = data == data.dtype.type(nodata)
        elif nodata == int(nodata) and np.iinfo(data.dtype).min <= nodata <= np.iinfo(data.dtype).max:
            mask = data == int(nodata)
        else:
            mask = np.zeros(data.shape, dtype=bool)
        z[mask] = np.nan
    if np.isnan(z).all():
        raise _fail(path, "every cell is a void (NODATA"
                          + ("" if nodata is None else f" = {nodata:g}") + "); there are no heights to fit")
    return z


def _grey(path: pathlib.Path, pixels: np.ndarray) -> np.ndarray:
    """One height per pixel: grey as is, the alpha channel dropped, colour as its luminance."""
    if pixels.ndim == 2:
        return pixels
    samples = pixels.shape[2]
    if samples in (2, 4):
        _note(path, "its alpha (transparency) channel is ignored")
        pixels = pixels[..., :samples - 1]
    if pixels.shape[2] == 1:
        return pixels[..., 0]
    if pixels.shape[2] != 3:
        raise _fail(path, f"an image with {samples} samples per pixel; heightmaps are grey, RGB or RGBA")
    if (pixels == pixels[..., :1]).all():       # grey stored as RGB: exact
        return pixels[..., 0]
    _note(path, "a colour image: its heights are the luminance "
                f"{_LUMA[0]} R + {_LUMA[1]} G + {_LUMA[2]} B (save it as grey to choose otherwise)")
    return pixels.astype(float) @ np.array(_LUMA)


def _white(dtype: np.dtype) -> float:
    """The value of full white in an image of ``dtype``: 1 for floats and bilevel images."""
    if dtype.kind in "iu":
        return float(np.iinfo(dtype).max)
    return 1.0


def _heightmap(path: pathlib.Path, pixels: np.ndarray, white: float, options: _Options) -> _Grid:
    """A grey image as a grid: full white ``z_scale`` high, spanning ``size`` (or ``dx``/``dy`` per
    pixel, default 1), row 0 the top (north, largest y), the bottom-left pixel at the origin."""
    if pixels.dtype.kind not in "biuf":
        raise _fail(path, f"pixels of type {pixels.dtype} are not heights")
    grey = _grey(path, pixels)
    rows, cols = grey.shape
    if options.size is not None and (options.dx is not None or options.dy is not None):
        raise _fail(path, "give the image's size or its pixel spacing dx/dy, not both")
    if options.size is None:
        step_x = 1.0 if options.dx is None else options.dx
        step_y = 1.0 if options.dy is None else options.dy
    else:
        width, height = options.size
        step_x = width / (cols - 1)
        step_y = step_x if height is None else height / (rows - 1)
    z_scale = 1.0 if options.z_scale is None else options.z_scale
    heights = np.asarray(grey, dtype=float) * (z_scale / white)
    xs = step_x * np.arange(cols, dtype=float)
    ys = step_y * np.arange(rows - 1, -1, -1, dtype=float)
    return _from_rows(heights, xs, ys, voids=True)


# GeoTIFF tags and keys (GeoTIFF 1.1, OGC 19-008r4) and GDAL's no-data tag.
_MODEL_PIXEL_SCALE, _MODEL_TIEPOINT, _MODEL_TRANSFORMATION = 33550, 33922, 34264
_GEO_KEY_DIRECTORY, _GDAL_NODATA = 34735, 42113
_MODEL_TYPE_KEY, _RASTER_TYPE_KEY = 1024, 1025
_MODEL_GEOGRAPHIC, _PIXEL_IS_POINT = 2, 2


def _geokeys(directory) -> dict[int, int]:
    """The short-valued keys (TIFFTagLocation 0) of a GeoKeyDirectoryTag."""
    values = [int(v) for v in np.atleast_1d(np.asarray(directory, dtype=np.int64))]
    if len(values) < 4:
        return {}
    keys = {}
    for k in range(values[3]):
        entry = values[4 + 4 * k:8 + 4 * k]
        if len(entry) == 4 and entry[1] == 0:
            keys[entry[0]] = entry[3]
    return keys


def _geotransform(path: pathlib.Path, tags: dict) -> tuple[float, float, float, float]:
    """``(x0, sx, y0, sy)`` with pixel (column c, row r) at raster point ``(x0 + sx c, y0 + sy r)``."""
    if _MODEL_TRANSFORMATION in tags:
        t = [float(v) for v in tags[_MODEL_TRANSFORMATION]]
        if len(t) < 8:
            raise _fail(path, f"its ModelTransformationTag holds {len(t)} values, not 16")
        if t[1] != 0 or t[4] != 0:
            raise _fail(path, f"a rotated or sheared GeoTIFF (ModelTransformationTag terms {t[1]:g}, {t[4]:g}); "
                              "trispline reads axis-aligned grids: warp it north-up first (gdalwarp)")
        return t[3], t[0], t[7], t[5]
    if _MODEL_PIXEL_SCALE not in tags:
        raise _fail(path, "a GeoTIFF with tie points (ModelTiepointTag) but no ModelPixelScaleTag, i.e. "
                          "control points, not a grid: warp it to a north-up grid first (gdalwarp)")
    if _MODEL_TIEPOINT not in tags:
        raise _fail(path, "a GeoTIFF with a ModelPixelScaleTag but no ModelTiepointTag: where the grid "
                          "lies is unknown")
    scale = [float(v) for v in tags[_MODEL_PIXEL_SCALE]]
    tie = [float(v) for v in tags[_MODEL_TIEPOINT]]
    if len(scale) < 2 or len(tie) < 6:
        raise _fail(path, f"its ModelPixelScaleTag {tuple(scale)} or ModelTiepointTag {tuple(tie)} is too "
                          "short (3 and 6 values expected)")
    i, j, _, x, y, _ = tie[:6]
    return x - i * scale[0], scale[0], y + j * scale[1], -scale[1]


def _nodata_tag(path: pathlib.Path, tags: dict) -> float | None:
    text = tags.get(_GDAL_NODATA)
    if text is None:
        return None
    text = str(text).strip().strip("\x00").strip()
    try:
        return float(text)
    except ValueError:
        raise _fail(path, f"its GDAL_NODATA tag {text[:40]!r} is not a number") from None


def _tiff_pixels(path: pathlib.Path, page) -> np.ndarray:
    """The first image's pixels as (rows, cols) or (rows, cols, samples)."""
    try:
        data = page.asarray()
    except (MemoryError, KeyboardInterrupt):
        raise
    except Exception as exc:                     # e.g. LZW without imagecodecs: let Pillow decode
        data = _pillow_pixels(path)
        if data is None:
            raise _fail(path, f"its pixels cannot be decoded ({_one_line(exc)}); install imagecodecs "
                              "(pip install imagecodecs) or save it uncompressed or deflate-compressed") from None
    axes = page.axes
    if data.ndim == 3 and axes.startswith("S"):
        data = np.moveaxis(data, 0, -1)
    elif data.ndim == 3 and not axes.endswith("S"):
        raise _fail(path, f"a TIFF of {data.shape[0]} planes (axes {axes!r}); trispline reads one image")
    if data.ndim not in (2, 3):
        raise _fail(path, f"a TIFF with pixel array of shape {data.shape}; trispline reads one image")
    return data


def _pillow_pixels(path: pathlib.Path) -> np.ndarray | None:
    from PIL import Image
    try:
        with Image.open(path) as image:
            image.load()
            return np.asarray(image)
    except Exception:
        return None


def _read_tiff(path: pathlib.Path, options: _Options) -> _Grid:
    import tifffile
    try:
        with tifffile.TiffFile(path) as tif:
            page = tif.pages[0]
            tags = {tag.code: tag.value for tag in page.tags.values()}
            _check_raster_size(path, page.imagelength, page.imagewidth)
            if page.imagedepth > 1:
                raise _fail(path, f"a volume TIFF ({page.imagedepth} slices); trispline reads one image")
            data = _tiff_pixels(path, page)
    except (tifffile.TiffFileError, IndexError, EOFError) as exc:
        raise _fail(path, f"not a readable TIFF file ({_one_line(exc)})") from None
    if not any(code in tags for code in (_MODEL_PIXEL_SCALE, _MODEL_TIEPOINT, _MODEL_TRANSFORMATION)):
        return _heightmap(path, data, _white(data.dtype), options)
    what = "a GeoTIFF carries its own x, y and heights"
    _refuse(path, options, ("dx", "dy", "z_scale", "size"), what)
    if data.ndim == 3:
        raise _fail(path, f"a GeoTIFF with {data.shape[2]} bands; trispline reads one band of heights: "
                          "extract it first (e.g. gdal_translate -b 1)")
    if data.dtype.kind not in "biuf":
        raise _fail(path, f"a GeoTIFF of {data.dtype} pixels, not real heights")
    keys = _geokeys(tags.get(_GEO_KEY_DIRECTORY, ()))
    x0, sx, y0, sy = _geotransform(path, tags)
    if not all(math.isfinite(v) for v in (x0, sx, y0, sy)) or sx == 0 or sy == 0:
        raise _fail(path, f"its georeferencing gives pixel size {sx:g} × {-sy:g} at ({x0:g}, {y0:g}); "
                          "the pixel scale must be nonzero and finite")
    centre = 0.0 if keys.get(_RASTER_TYPE_KEY) == _PIXEL_IS_POINT else 0.5   # pixel is area: centres
    rows, cols = data.shape
    xs = x0 + sx * (np.arange(cols) + centre)
    ys = y0 + sy * (np.arange(rows) + centre)
    if keys.get(_MODEL_TYPE_KEY) == _MODEL_GEOGRAPHIC:
        _note(path, "its x and y are degrees of longitude and latitude while heights are usually metres, so "
                    "the surface comes out stretched in z; reproject it first (gdalwarp -t_srs EPSG:…)")
    return _from_rows(_voids(path, data, _nodata_tag(path, tags)), xs, ys, voids=True)


_ASC_FIELDS = ("ncols", "nrows", "xllcorner", "xllcenter", "yllcorner", "yllcenter", "cellsize", "dx", "dy",
               "nodata_value")
_ASC_HELP = ("an ESRI ASCII grid header holds ncols, nrows, xllcorner or xllcenter, yllcorner or yllcenter, "
             "cellsize (or dx and dy) and optionally NODATA_value, one 'name value' per line")


def _asc_header(path: pathlib.Path, handle) -> tuple[dict[str, float], int, str]:
    """Read the header from ``handle``: the fields (lower-case names), the number of lines
    before the data, and the first data line ('' if none)."""
    header: dict[str, float] = {}
    number = 0
    for line in iter(handle.readline, ""):
        tokens = line.split()
        if tokens and _is_number(tokens[0]):
            return header, number, line
        number += 1
        if not tokens:
            continue
        name = tokens[0].lower()
        if name not in _ASC_FIELDS:
            raise _fail(path, f"line {number}: unknown header field {tokens[0][:40]!r}; {_ASC_HELP}")
        if name in header:
            raise _fail(path, f"line {number}: header field {tokens[0]!r} given twice")
        if len(tokens) != 2 or not _is_number(tokens[1]):
            raise _fail(path, f"line {number}: header field {tokens[0]!r} needs one number, got "
                              f"{' '.join(tokens[1:])[:40]!r}")
        header[name] = float(tokens[1])
    return header, number, ""


def _asc_field(path: pathlib.Path, header: dict, *names: str) -> tuple[str, float]:
    found = [name for name in names if name in header]
    if len(found) != 1:
        which = " or ".join(names)
        raise _fail(path, (f"the header lacks {which}" if not found else f"the header gives both {which}")
                          + f"; {_ASC_HELP}")
    return found[0], header[found[0]]


def _asc_geometry(path: pathlib.Path, header: dict) -> tuple[int, int, str, float, str, float, float, float]:
    """``rows, cols, x_kind, x_ll, y_kind, y_ll, step_x, step_y`` from a checked header."""
    counts = {}
    for name in ("ncols", "nrows"):
        _, value = _asc_field(path, header, name)
        if value != int(value) or value < 2:
            raise _fail(path, f"header field {name} = {value:g} must be a whole number >= 2")
        counts[name] = int(value)
    cols, rows = counts["ncols"], counts["nrows"]
    _check_raster_size(path, rows, cols)
    x_kind, x_ll = _asc_field(path, header, "xllcorner", "xllcenter")
    y_kind, y_ll = _asc_field(path, header, "yllcorner", "yllcenter")
    if "cellsize" in header:
        if "dx" in header or "dy" in header:
            raise _fail(path, f"the header gives both cellsize and dx/dy; {_ASC_HELP}")
        names, steps = ("cellsize", "cellsize"), (header["cellsize"], header["cellsize"])
    elif "dx" in header and "dy" in header:
        names, steps = ("dx", "dy"), (header["dx"], header["dy"])
    else:
        raise _fail(path, f"the header lacks cellsize (or dx and dy); {_ASC_HELP}")
    for name, value in zip(names, steps):
        if not (math.isfinite(value) and value > 0):
            raise _fail(path, f"header field {name} = {value:g} must be a positive cell size")
    step_x, step_y = steps
    return rows, cols, x_kind, x_ll, y_kind, y_ll, step_x, step_y


def _read_asc(path: pathlib.Path, options: _Options) -> _Grid:
    _refuse(path, options, ("dx", "dy", "z_scale", "size"), "an ESRI ASCII grid carries its own x, y and heights")
    try:
        with open(path, encoding="utf-8-sig") as handle:
            header, first, line = _asc_header(path, handle)
            rows, cols, x_kind, x_ll, y_kind, y_ll, step_x, step_y = _asc_geometry(path, header)
            body = line + handle.read()                # only once the size is known to be acceptable
    except UnicodeDecodeError:
        raise _fail(path, "not a text file (an ESRI ASCII grid is text)") from None
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DeprecationWarning)  # older numpy: stops at a bad token
            values = np.fromstring(body, dtype=float, sep=" ")
    except ValueError:                                          # numpy >= 2.3: a bad token raises
        values = None
    if values is None or values.size != rows * cols:
        _asc_bad_token(path, body, first)
        if values is None:
            raise _fail(path, "its data could not be read as numbers")
        raise _fail(path, f"the header promises nrows × ncols = {rows} × {cols} = {rows * cols:,} values, "
                          f"the file holds {values.size:,}")
    x_centre = 0.5 if x_kind == "xllcorner" else 0.0
    y_centre = 0.5 if y_kind == "yllcorner" else 0.0
    xs = x_ll + step_x * (np.arange(cols) + x_centre)
    ys = y_ll + step_y * (np.arange(rows - 1, -1, -1) + y_centre)   # the first data row is the northernmost
    nodata = header.get("nodata_value")
    return _from_rows(_voids(path, values.reshape(rows, cols), nodata), xs, ys, voids=True)


def _asc_bad_token(path: pathlib.Path, body: str, first: int) -> None:
    """ValueError naming the first data token that is not a number, if there is one
    (``first``: the number of header lines before ``body``)."""
    for index, line in enumerate(body.splitlines(), start=first + 1):
        for token in line.split():
            if not _is_number(token):
                raise _fail(path, f"line {index}: {token[:40]!r} is not a number")


_PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def _read_png(path: pathlib.Path, options: _Options) -> _Grid:
    from PIL import Image, UnidentifiedImageError
    with open(path, "rb") as handle:
        head = handle.read(26)
    if not head.startswith(_PNG_SIGNATURE):
        raise _fail(path, "not a PNG file (no PNG signature)")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)
            with Image.open(path) as image:
                cols, rows = image.size
                mode = image.mode
                if rows * cols <= MAX_NODES:
                    image.load()
                    if mode in ("P", "PA", "1"):
                        image = image.convert({"P": "RGB", "PA": "RGBA", "1": "L"}[mode])
                    pixels = np.asarray(image)
    except Image.DecompressionBombError:
        raise _fail(path, f"an image of more than the limit of {MAX_NODES:,} nodes") from None
    except (UnidentifiedImageError, OSError, SyntaxError, ValueError, EOFError) as exc:
        raise _fail(path, f"not a readable PNG image ({_one_line(exc)})") from None
    _check_raster_size(path, rows, cols)
    white = 65535.0 if mode == "I" else _white(pixels.dtype)   # Pillow's "I" holds 16-bit grey PNGs
    if len(head) == 26 and head[24] == 16 and head[25] in (2, 6) and pixels.dtype == np.uint8:
        _note(path, "a 16-bit colour PNG, which Pillow reads as 8 bits per channel; save it as 16-bit grey "
                    "for the full height resolution")
    return _heightmap(path, pixels, white, options)


# --------------------------------------------------------------------------- arrays

def _read_npz(path: pathlib.Path, options: _Options) -> _Grid:
    if options.dx is not None or options.dy is not None:
        raise _fail(path, "an .npz grid carries its own x and y; do not give dx/dy")
    _no_image_options(path, options, "an .npz grid")
    arrays = _load_npz(path)
    return _Grid(*(np.asarray(arrays[k], dtype=float) for k in _NPZ_KEYS))


def _matrix_reader(load: Callable[[pathlib.Path], np.ndarray], what: str) -> Callable[..., _Grid]:
    """A reader of a bare z matrix (``.npy``, ``.csv``) on nodes spaced by ``dx``/``dy``."""
    def read(path: pathlib.Path, options: _Options) -> _Grid:
        _no_image_options(path, options, what)
        z = np.asarray(load(path), dtype=float)
        if z.ndim != 2:
            raise _fail(path, f"`z` must be 2-D, got shape {z.shape}")
        step_x = 1.0 if options.dx is None else options.dx
        step_y = 1.0 if options.dy is None else options.dy
        return _Grid(step_x * np.arange(z.shape[0], dtype=float), step_y * np.arange(z.shape[1], dtype=float), z)
    return read


class GridReader(NamedTuple):
    """One input format of :func:`load_grid`."""

    #: ``read(path, options)``: the grid in the file.
    read: Callable[..., _Grid]
    #: What the file holds, for documentation and the command line's help.
    description: str


#: The input formats by lower-case extension: what :func:`load_grid` reads and the
#: ``trispline`` command's help.
GRID_READERS: dict[str, GridReader] = {
    ".npz": GridReader(_read_npz, "exactly the arrays x (1-D), y (1-D), z (2-D, z[i, j] = f(x[i], y[j]))"),
    ".npy": GridReader(_matrix_reader(_load_npy, "an .npy grid"), "z only"),
    ".csv": GridReader(_matrix_reader(_load_csv, "a .csv grid"),
                       "the z matrix, one ROW per x node and one column per y node (row r is x index r)"),
    ".tif": GridReader(_read_tiff, "a GeoTIFF (x, y from its tags, NODATA as voids), else a heightmap image"),
    ".tiff": GridReader(_read_tiff, "as .tif"),
    ".asc": GridReader(_read_asc, "an ESRI ASCII grid (NODATA as voids)"),
    ".png": GridReader(_read_png, "a heightmap image, 8/16-bit grey (colour read as luminance)"),
}
#: Extensions :func:`load_grid` reads.
GRID_FORMATS = tuple(GRID_READERS)


def _check_grid(path: pathlib.Path, x: np.ndarray, y: np.ndarray, z: np.ndarray, voids: bool) -> None:
    """The core's own checks of a grid (one rule set for the API and the CLI), naming the file."""
    try:
        from trispline_core import check_axis, check_values  # (numba: only once a grid is read)
        x = check_axis(x, "x")
        y = check_axis(y, "y")
        check_values(z, "z", (x.size, y.size), "allow" if voids else None)
    except (ValueError, TypeError) as exc:
        raise _fail(path, str(exc)) from None


def load_grid(path: str | os.PathLike, *, dx: float | None = None, dy: float | None = None,
              flip_y: bool = False, z_scale: float | None = None,
              size: float | tuple[float, float] | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Read the nodes and data of a grid from a file; the extension picks the format.

    Parameters
    ----------
    path : str or os.PathLike
        The file: ``.npz``, ``.npy``, ``.csv``, ``.tif``/``.tiff`` (GeoTIFF or
        heightmap), ``.asc`` (ESRI ASCII grid) or ``.png`` (heightmap); see the
        module docstring and :data:`GRID_READERS`.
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
        data, object or non-numeric arrays, missing or extra ``.npz`` arrays,
        text cells or ragged rows in a CSV, malformed ESRI headers (naming the
        line and field), rotated or control-point GeoTIFFs, several bands,
        wrong shapes, NaN in ``.npz``/``.npy``/``.csv`` data, infinities,
        non-increasing axes, more than :data:`MAX_NODES` nodes, an option the
        format does not take, bad ``dx``/``dy``/``z_scale``/``size``.  The
        message is one line naming the file.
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
    path = pathlib.Path(os.fspath(path))
    step_x = None if dx is None else check_positive(dx, "dx")
    step_y = None if dy is None else check_positive(dy, "dy")
    if not isinstance(flip_y, (bool, np.bool_)):
        raise TypeError(f"`flip_y` must be True or False, got {flip_y!r}")
    options = _Options(step_x, step_y, _check_z_scale(z_scale), _check_size(size))
    if not path.exists():
        raise _fail(path, "no such file")
    if path.is_dir():
        raise _fail(path, "is a directory, not a grid file")
    suffix = path.suffix.lower()
    if suffix not in GRID_READERS:
        raise _fail(path, f"unknown grid extension {path.suffix!r}; choose one of "
                          + ", ".join(GRID_FORMATS))
    try:
        x, y, z, voids = GRID_READERS[suffix].read(path, options)
    except OSError as exc:
        raise _fail(path, f"cannot be read ({exc.strerror or _one_line(exc)})") from None
    if flip_y:
        y, z = y[0] + y[-1] - y[::-1], z[:, ::-1]
    _check_grid(path, x, y, z, voids)
    return x, y, np.ascontiguousarray(z)


def holds_points(path: str | os.PathLike) -> bool:
    """True when ``path`` is an ``.npz`` archive holding an array ``points`` (a grid of 3-D points)."""
    path = pathlib.Path(path)
    if path.suffix.lower() != ".npz" or not path.is_file():
        return False
    try:
        with zipfile.ZipFile(path) as archive:
            return "points.npy" in archive.namelist() or "points" in archive.namelist()
    except (zipfile.BadZipFile, OSError):
        return False


def load_points(path: str | os.PathLike) -> np.ndarray:
    """The grid of 3-D points of an ``.npz`` archive holding exactly ``points``, shape ``(m+1, n+1, 3)``.

    ``points[i, j]`` is node ``(i, j)``; a closed direction repeats its first row (column)
    as the last.  Errors name the file and what is wrong with it.
    """
    path = pathlib.Path(path)
    try:
        with zipfile.ZipFile(path) as archive:
            members = {n[:-4] if n.endswith(".npy") else n: n for n in archive.namelist()}
            if set(members) != {"points"}:
                extra = sorted(set(members) - {"points"})
                raise _fail(path, "a point-grid .npz must hold exactly one array 'points' of shape (m+1, n+1, 3)"
                                  + (f"; unexpected {', '.join(map(repr, extra))}" if extra else ""))
            with archive.open(members["points"]) as handle:
                shape, dtype = _read_npy_header(handle, path, "points")
            _check_header(path, "points", shape, dtype, 3)
    except zipfile.BadZipFile as exc:
        raise _fail(path, f"not a valid .npz archive ({_one_line(exc)})") from None
    except FileNotFoundError:
        raise _fail(path, "no such file") from None
    if shape[2] != 3 or shape[0] < 2 or shape[1] < 2:
        raise _fail(path, f"`points` must have shape (m+1, n+1, 3) with m, n >= 1, got {shape}")
    try:
        with np.load(path, allow_pickle=False) as archive:
            points = np.asarray(archive["points"], dtype=float)
    except (ValueError, OSError, EOFError, zipfile.BadZipFile, KeyError) as exc:
        raise _fail(path, f"corrupt or truncated .npz data ({_one_line(exc)})") from None
    if not np.all(np.isfinite(points)):
        i, j, c = np.argwhere(~np.isfinite(points))[0]
        raise _fail(path, f"`points` must be finite; points[{i}, {j}, {c}] = {points[i, j, c]}")
    return points
