"""TIFF files (:func:`read_tiff`): a GeoTIFF of heights, or, without geo tags, a heightmap picture.

A GeoTIFF's nodes come from its ModelPixelScale and ModelTiepoint tags or an axis-aligned
ModelTransformation, its GDAL_NODATA pixels are voids (compared in the pixels' own type, see
:func:`~._raster.nodata_value`) and its rows run north to south unless its tags say otherwise.

Everything that can be known from the tags is checked before any pixel is read: the image size
(:data:`~._base.MAX_NODES`), the declared samples and the decoding buffer of one strip or tile
(:data:`~._base.MAX_READ_BYTES`), the sample format (complex, undefined or unusual bit depths are
named as such), bands and planes, that every strip or tile lies inside the file (a truncated file
is named truncated) and the georeferencing.  Messages of tifffile's own about the file are
collected: the reader's error names the problem, and on a file that reads they become
:class:`~._base.RasterNote` notes.
"""

from __future__ import annotations

import contextlib
import logging
import math
import pathlib
import struct
from collections.abc import Iterator

import numpy as np

from . import _base
from ._base import Grid, Options, fail, note, one_line, refuse_options, size_text
from ._raster import from_rows, nodata_value, voids
from .images import heightmap, white

__all__ = ["read_tiff"]

# GeoTIFF tags and keys (GeoTIFF 1.1, OGC 19-008r4) and GDAL's no-data tag.
_MODEL_PIXEL_SCALE, _MODEL_TIEPOINT, _MODEL_TRANSFORMATION = 33550, 33922, 34264
_GEO_KEY_DIRECTORY, _GDAL_NODATA = 34735, 42113
_MODEL_TYPE_KEY, _RASTER_TYPE_KEY = 1024, 1025
_MODEL_GEOGRAPHIC, _PIXEL_IS_POINT = 2, 2
_GEO_TAGS = (_MODEL_PIXEL_SCALE, _MODEL_TIEPOINT, _MODEL_TRANSFORMATION)

# TIFF 6.0 SampleFormat, Photometric and Compression values used here.
_SAMPLE_FORMAT = 339
_COMPLEX_INT, _COMPLEX_FLOAT = 5, 6
_MINISWHITE, _MINISBLACK, _RGB, _PALETTE, _YCBCR = 0, 1, 2, 3, 6
_JPEG_COMPRESSIONS = (6, 7)
_SIGNATURES = {b"II*\x00": 8, b"MM\x00*": 8, b"II+\x00": 16, b"MM\x00+": 16}  # classic and BigTIFF headers

_UNREADABLE = (
    struct.error,
    EOFError,
    IndexError,
    KeyError,
    ValueError,
    TypeError,
    OverflowError,
    NotImplementedError,
    RuntimeError,
)


@contextlib.contextmanager
def _tifffile_messages() -> Iterator[list[str]]:
    """Collect what tifffile logs while the block runs (instead of letting it print), restoring its logger."""
    logger = logging.getLogger("tifffile")
    messages: list[str] = []

    class Collect(logging.Handler):
        def emit(self, record: logging.LogRecord) -> None:
            messages.append(record.getMessage())

    handler = Collect(logging.WARNING)
    propagate = logger.propagate
    logger.addHandler(handler)
    logger.propagate = False
    try:
        yield messages
    finally:
        logger.removeHandler(handler)
        logger.propagate = propagate


# Bytes per value of the TIFF field types (TIFF 6.0 §2, BigTIFF's 8-byte types 16–18).
_TYPE_SIZES = {1: 1, 2: 1, 3: 2, 4: 4, 5: 8, 6: 1, 7: 1, 8: 2, 9: 4, 10: 8, 11: 4, 12: 8, 13: 4, 16: 8, 17: 8, 18: 8}


def _tag_name(code: int) -> str:
    import tifffile

    name = tifffile.TIFF.TAGS.get(code)
    return f"{code} ({name})" if name else str(code)


def _first_directory(path: pathlib.Path) -> dict[int, tuple[int, ...]]:
    """The SHORT-valued tags of the file's first image directory (TIFF 6.0 §2, BigTIFF), read by hand:
    refuses a file that is not a TIFF or is truncated inside its header or that directory, and gives
    SampleFormat even where tifffile cannot open the file."""
    size = path.stat().st_size
    with open(path, "rb") as handle:
        head = handle.read(16)
        need = _SIGNATURES.get(head[:4])
        if need is None:
            if len(head) < 4:
                raise fail(path, f"truncated inside its header ({len(head)} bytes; a TIFF header takes 8)")
            raise fail(path, "not a TIFF file (no TIFF signature II*/MM*)")
        big = need == 16
        if len(head) < need:
            raise fail(
                path,
                f"truncated inside its header ({len(head)} bytes; a "
                f"{'BigTIFF' if big else 'TIFF'} header takes {need}); copy the file again",
            )
        order = "<" if head[:2] == b"II" else ">"
        offset = struct.unpack(order + ("Q" if big else "I"), head[8:16] if big else head[4:8])[0]
        count_size, entry_size = (8, 20) if big else (2, 12)
        if offset + count_size > size:
            raise fail(
                path,
                f"truncated or corrupt: its header puts the first image directory at byte {offset:,}, "
                f"beyond the file's {size:,} bytes; copy the file again",
            )
        handle.seek(offset)
        count = struct.unpack(order + ("Q" if big else "H"), handle.read(count_size))[0]
        if offset + count_size + count * entry_size > size:
            raise fail(
                path,
                f"truncated inside its first image directory ({count:,} entries from byte {offset:,}; "
                f"the file has {size:,} bytes); copy the file again",
            )
        entries = handle.read(count * entry_size)
        tags: dict[int, tuple[int, ...]] = {}
        for k in range(count):
            entry = entries[k * entry_size : (k + 1) * entry_size]
            code, kind = struct.unpack(order + "HH", entry[:4])
            number, field = (
                (struct.unpack(order + "Q", entry[4:12])[0], entry[12:20])
                if big
                else (struct.unpack(order + "I", entry[4:8])[0], entry[8:12])
            )
            length = _TYPE_SIZES.get(kind, 0) * number
            at = None if length <= len(field) else struct.unpack(order + ("Q" if big else "I"), field)[0]
            if at is not None and at + length > size:
                raise fail(
                    path,
                    f"truncated: the values of its tag {_tag_name(code)} lie at bytes {at:,}–"
                    f"{at + length:,}, beyond the file's {size:,} bytes; copy the file again",
                )
            if kind != 3 or number == 0 or number > 1 << 16:  # keep SHORT values only
                continue
            if at is None:
                data = field[: 2 * number]
            else:
                handle.seek(at)
                data = handle.read(2 * number)
            tags[code] = struct.unpack(f"{order}{number}H", data)
    return tags


def _open_failure(path: pathlib.Path, exc: BaseException, directory: dict[int, tuple[int, ...]]) -> ValueError:
    sampleformat = directory.get(_SAMPLE_FORMAT, (1,))[0]
    if sampleformat in (_COMPLEX_INT, _COMPLEX_FLOAT):
        return _complex(path, sampleformat)
    why = one_line(exc)
    if isinstance(exc, (struct.error, EOFError)) or "truncat" in why or "buffer" in why:
        return fail(
            path, f"truncated or corrupt inside its header or first image directory ({why}); copy the file again"
        )
    return fail(path, f"not a readable TIFF file ({why})")


def _complex(path: pathlib.Path, sampleformat: int) -> ValueError:
    kind = "integer" if sampleformat == _COMPLEX_INT else "floating-point"
    return fail(
        path,
        f"unsupported sample format: complex {kind} samples (SampleFormat {sampleformat}) are "
        "not heights; save the heights as real numbers (e.g. gdal_translate -ot Float32)",
    )


def _sample_format(path: pathlib.Path, page) -> np.dtype:
    """The pixels' dtype, refusing sample formats that are not real numbers tifffile reads."""
    sampleformat, bits = int(page.sampleformat), page.bitspersample
    if sampleformat in (_COMPLEX_INT, _COMPLEX_FLOAT):
        raise _complex(path, sampleformat)
    if page.dtype is None:
        kind = {1: "unsigned integer", 2: "signed integer", 3: "floating-point", 4: "undefined"}.get(
            sampleformat, f"SampleFormat {sampleformat}"
        )
        raise fail(
            path,
            f"unsupported sample format: {bits}-bit {kind} samples (SampleFormat {sampleformat}, "
            f"BitsPerSample {bits}); save it as 8/16/32-bit integers or 32/64-bit floats "
            "(e.g. gdal_translate -ot Float32)",
        )
    return np.dtype(page.dtype)


def _check_layout(path: pathlib.Path, page, geo: bool) -> np.dtype:
    """Everything about the first image that its tags declare, checked before a pixel is read."""
    _base.check_nodes(path, page.imagewidth, page.imagelength)
    dtype = _sample_format(path, page)
    declared = math.prod(page.shape) * dtype.itemsize
    _base.check_read_bytes(
        path,
        f"its first image declares {' × '.join(map(str, page.shape))} samples of {dtype}",
        declared,
        "it is not a height raster trispline can read",
    )
    chunk = math.prod(page.chunks) * dtype.itemsize
    _base.check_read_bytes(
        path,
        f"one {'tile' if page.is_tiled else 'strip'} declares {' × '.join(map(str, page.chunks))} samples of {dtype}",
        chunk,
        "rewrite it with smaller tiles or strips (e.g. gdal_translate -co TILED=YES)",
    )
    if page.imagedepth > 1:
        raise fail(path, f"a volume TIFF ({page.imagedepth} slices); trispline reads one image")
    samples = page.samplesperpixel
    if geo and samples > 1:
        raise fail(
            path,
            f"a GeoTIFF with {samples} bands; trispline reads one band of heights: "
            "extract it first (e.g. gdal_translate -b 1)",
        )
    if not geo:
        photometric = int(page.photometric)
        if samples > 4:
            raise fail(
                path, f"an image with {samples} samples per pixel; heightmaps are grey, grey + alpha, RGB or RGBA"
            )
        if photometric not in (_MINISWHITE, _MINISBLACK, _RGB, _PALETTE) and not (
            photometric == _YCBCR and int(page.compression) in _JPEG_COMPRESSIONS
        ):
            name = getattr(page.photometric, "name", str(photometric))
            raise fail(
                path,
                f"an image whose photometric interpretation is {name}, not grey or RGB; save it "
                "as a grey picture (e.g. Pillow: Image.open(path).convert('L').save('grey.png'))",
            )
    _check_segments(path, page, dtype)
    return dtype


def _check_segments(path: pathlib.Path, page, dtype: np.dtype) -> None:
    """Every strip or tile lies inside the file, and uncompressed ones hold the bytes their pixels need."""
    size = path.stat().st_size
    offsets, counts = page.dataoffsets, page.databytecounts
    what = "tile" if page.is_tiled else "strip"
    expected = math.prod(page.chunked)
    if len(offsets) != len(counts) or len(offsets) < expected:
        raise fail(
            path,
            f"its image needs {expected} {what}s but lists {len(offsets)} offsets and {len(counts)} "
            "byte counts: a corrupt file; copy it again",
        )
    for index, (offset, count) in enumerate(zip(offsets, counts)):
        if count and offset + count > size:
            raise fail(
                path,
                f"truncated: {what} {index + 1} of {len(offsets)} spans bytes {offset:,}–"
                f"{offset + count:,} but the file ends at {size:,}; copy the file again",
            )
    if int(page.compression) == 1 and page.bitspersample % 8 == 0:
        need = page.imagelength * page.imagewidth * page.samplesperpixel * dtype.itemsize
        if not page.is_tiled and sum(counts) < need:
            raise fail(
                path,
                f"truncated or corrupt: its uncompressed strips hold {size_text(sum(counts))} but "
                f"its pixels need {size_text(need)}; copy the file again",
            )


def _pixels(path: pathlib.Path, page) -> np.ndarray:
    """The first image's pixels as (rows, cols) or (rows, cols, samples)."""
    try:
        data = page.asarray()
    except (MemoryError, KeyboardInterrupt):
        raise
    except Exception as exc:  # e.g. LZW without imagecodecs: let Pillow decode
        data = _pillow_pixels(path)
        if data is None:
            why = one_line(exc)
            if "imagecodecs" in why:
                raise fail(
                    path,
                    f"its pixels ({getattr(page.compression, 'name', page.compression)} "
                    f"compression, {page.bitspersample}-bit samples) need the imagecodecs package "
                    f"to be decoded ({why}): pip install imagecodecs, or save it uncompressed or "
                    "deflate-compressed",
                ) from None
            raise fail(path, f"its pixels cannot be decoded ({why}); the file is corrupt, copy it again") from None
    if data.ndim == 3 and page.axes.startswith("S"):
        data = np.moveaxis(data, 0, -1)
    if data.ndim not in (2, 3) or data.shape[:2] != (page.imagelength, page.imagewidth):
        raise fail(path, f"a TIFF with pixel array of shape {data.shape}; trispline reads one image")
    return data


def _pillow_pixels(path: pathlib.Path) -> np.ndarray | None:
    from PIL import Image

    try:
        with Image.open(path) as image:
            image.load()
            return np.asarray(image)
    except Exception:
        return None


def _geokeys(directory) -> dict[int, int]:
    """The short-valued keys (TIFFTagLocation 0) of a GeoKeyDirectoryTag."""
    values = [int(v) for v in np.atleast_1d(np.asarray(directory, dtype=np.int64))]
    if len(values) < 4:
        return {}
    keys = {}
    for k in range(values[3]):
        entry = values[4 + 4 * k : 8 + 4 * k]
        if len(entry) == 4 and entry[1] == 0:
            keys[entry[0]] = entry[3]
    return keys


def _floats(path: pathlib.Path, tags: dict, code: int, name: str) -> list[float]:
    try:
        return [float(v) for v in np.atleast_1d(tags[code])]
    except (TypeError, ValueError):
        raise fail(path, f"its {name} {str(tags[code])[:40]!r} is not a list of numbers") from None


def _geotransform(path: pathlib.Path, tags: dict) -> tuple[float, float, float, float]:
    """``(x0, sx, y0, sy)`` with pixel (column c, row r) at raster point ``(x0 + sx c, y0 + sy r)``."""
    if _MODEL_TRANSFORMATION in tags:
        t = _floats(path, tags, _MODEL_TRANSFORMATION, "ModelTransformationTag")
        if len(t) < 8:
            raise fail(path, f"its ModelTransformationTag holds {len(t)} values, not 16")
        if t[1] != 0 or t[4] != 0:
            raise fail(
                path,
                f"a rotated or sheared GeoTIFF (ModelTransformationTag terms {t[1]:g}, {t[4]:g}); "
                "trispline reads axis-aligned grids: warp it north-up first (gdalwarp)",
            )
        return t[3], t[0], t[7], t[5]
    if _MODEL_PIXEL_SCALE not in tags:
        raise fail(
            path,
            "a GeoTIFF with tie points (ModelTiepointTag) but no ModelPixelScaleTag, i.e. "
            "control points, not a grid: warp it to a north-up grid first (gdalwarp)",
        )
    if _MODEL_TIEPOINT not in tags:
        raise fail(path, "a GeoTIFF with a ModelPixelScaleTag but no ModelTiepointTag: where the grid lies is unknown")
    scale = _floats(path, tags, _MODEL_PIXEL_SCALE, "ModelPixelScaleTag")
    tie = _floats(path, tags, _MODEL_TIEPOINT, "ModelTiepointTag")
    if len(scale) < 2 or len(tie) < 6:
        raise fail(
            path,
            f"its ModelPixelScaleTag {tuple(scale)} or ModelTiepointTag {tuple(tie)} is too "
            "short (3 and 6 values expected)",
        )
    i, j, _, x, y, _ = tie[:6]
    return x - i * scale[0], scale[0], y + j * scale[1], -scale[1]


def _nodes(path: pathlib.Path, page, tags: dict) -> tuple[np.ndarray, np.ndarray]:
    """The pixel centres (or points) ``xs`` of the columns and ``ys`` of the rows, from the geo tags."""
    x0, sx, y0, sy = _geotransform(path, tags)
    rows, cols = page.imagelength, page.imagewidth
    if not (math.isfinite(sx) and math.isfinite(sy)) or sx == 0 or sy == 0:
        raise fail(
            path, f"its georeferencing gives pixel size {sx:g} × {-sy:g}; the pixel scale must be nonzero and finite"
        )
    if not (math.isfinite(x0) and math.isfinite(y0)):
        raise fail(
            path,
            f"its georeferencing puts the raster's corner at ({x0:g}, {y0:g}); the tie point "
            "(or transformation) must be finite",
        )
    if not (math.isfinite(x0 + sx * cols) and math.isfinite(y0 + sy * rows)):
        raise fail(
            path,
            f"its georeferencing puts the far corner at ({x0 + sx * cols:g}, {y0 + sy * rows:g}): "
            "pixel scale or tie point out of range",
        )
    keys = _geokeys(tags.get(_GEO_KEY_DIRECTORY, ()))
    centre = 0.0 if keys.get(_RASTER_TYPE_KEY) == _PIXEL_IS_POINT else 0.5  # pixel is area: centres
    if keys.get(_MODEL_TYPE_KEY) == _MODEL_GEOGRAPHIC:
        note(
            path,
            "its x and y are degrees of longitude and latitude while heights are usually metres, so "
            "the surface comes out stretched in z; reproject it first (gdalwarp -t_srs EPSG:…)",
        )
    return x0 + sx * (np.arange(cols) + centre), y0 + sy * (np.arange(rows) + centre)


def _nodata_text(tags: dict) -> str | None:
    value = tags.get(_GDAL_NODATA)
    if value is None:
        return None
    if isinstance(value, bytes):
        value = value.decode("latin-1")
    return str(value).strip().strip("\x00").strip()


def _heightmap_pixels(path: pathlib.Path, page, data: np.ndarray) -> tuple[np.ndarray, float]:
    """A TIFF picture's pixels as grey, grey + alpha, RGB or RGBA, and the value of full white."""
    photometric = int(page.photometric)
    if photometric == _PALETTE and data.ndim == 2 and page.colormap is not None:
        colormap = np.asarray(page.colormap)
        if data.max(initial=0) >= colormap.shape[-1]:
            raise fail(
                path,
                f"a palette image with index {int(data.max())} beyond its colour map of {colormap.shape[-1]} entries",
            )
        return np.moveaxis(colormap[:, data], 0, -1), 65535.0  # TIFF colour maps are 16-bit
    full_white = white(data.dtype)
    if photometric == _MINISWHITE and data.dtype.kind in "biu":
        note(path, "a min-is-white image: its pixel value 0 is white, so it is read as full height")
        return (full_white - data.astype(float)) if data.dtype.kind != "b" else ~data, full_white
    return data, full_white


def read_tiff(path: pathlib.Path, options: Options) -> Grid:
    """The grid of a GeoTIFF (heights, voids), or of a TIFF picture without geo tags (a heightmap)."""
    directory = _first_directory(path)
    with _tifffile_messages() as messages:
        try:
            grid = _read(path, options, directory)
        except ValueError as exc:  # what tifffile said about the file, if anything
            complaints = [m for m in messages if "GDAL_NODATA" not in m]
            if not complaints:
                raise
            raise ValueError(f"{exc} (tifffile: {one_line(ValueError(complaints[0]))})") from None
    for message in messages:
        if "GDAL_NODATA" not in message:  # read here in the pixels' own type instead
            note(path, f"tifffile: {message}")
    return grid


def _read(path: pathlib.Path, options: Options, directory: dict[int, tuple[int, ...]]) -> Grid:
    import tifffile

    try:
        tif = tifffile.TiffFile(path)
    except (tifffile.TiffFileError, *_UNREADABLE) as exc:
        raise _open_failure(path, exc, directory) from None
    with tif:
        try:
            page = tif.pages[0]
            tags = {tag.code: tag.value for tag in page.tags.values()}
        except (tifffile.TiffFileError, *_UNREADABLE) as exc:
            raise _open_failure(path, exc, directory) from None
        geo = any(code in tags for code in _GEO_TAGS)
        if not geo:
            _check_layout(path, page, geo=False)
            pixels, full_white = _heightmap_pixels(path, page, _pixels(path, page))
            return heightmap(path, pixels, full_white, options)
        refuse_options(path, options, ("dx", "dy", "z_scale", "size"), "a GeoTIFF carries its own x, y and heights")
        dtype = _check_layout(path, page, geo=True)
        xs, ys = _nodes(path, page, tags)
        text = _nodata_text(tags)
        nodata = None if text is None else nodata_value(path, text, dtype, "GDAL_NODATA tag")
        data = _pixels(path, page)
    label = None if text is None else f"GDAL_NODATA = {text}"
    return from_rows(voids(path, data, nodata, label), xs, ys, voids=True)
