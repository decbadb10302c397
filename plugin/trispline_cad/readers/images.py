"""Heightmap images: PNG files (:func:`read_png`) and the conversion of any picture to heights
(:func:`heightmap`, also used for TIFF files without geo tags).

Full white is ``z_scale`` high (255 in 8-bit, 65 535 in 16-bit, 1.0 in floating-point pictures),
black is 0; colour is read as its luminance and an alpha channel is ignored, each with a
:class:`~._base.RasterNote`.  The picture's top row is the northern edge (largest y).
"""

from __future__ import annotations

import pathlib
import warnings

import numpy as np

from . import _base
from ._base import Grid, Options, fail, note, one_line
from ._raster import from_rows

__all__ = ["heightmap", "grey", "white", "read_png", "LUMA"]

#: ITU-R BT.601 luma weights (what Pillow's ``convert("L")`` uses) for colour heightmaps.
LUMA = (0.299, 0.587, 0.114)

_PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def grey(path: pathlib.Path, pixels: np.ndarray) -> np.ndarray:
    """One height per pixel: grey as is, the alpha channel (the last sample of grey + alpha or
    RGBA) dropped, colour as its luminance."""
    if pixels.ndim == 2:
        return pixels
    samples = pixels.shape[2]
    if samples in (2, 4):
        note(path, "its alpha (transparency) channel is ignored")
        pixels = pixels[..., : samples - 1]
    if pixels.shape[2] == 1:
        return pixels[..., 0]
    if pixels.shape[2] != 3:
        raise fail(path, f"an image with {samples} samples per pixel; heightmaps are grey, grey + alpha, RGB or RGBA")
    if (pixels == pixels[..., :1]).all():  # grey stored as RGB: exact
        return pixels[..., 0]
    note(
        path,
        "a colour image: its heights are the luminance "
        f"{LUMA[0]} R + {LUMA[1]} G + {LUMA[2]} B (save it as grey to choose otherwise)",
    )
    return pixels.astype(float) @ np.array(LUMA)


def white(dtype: np.dtype) -> float:
    """The value of full white in an image of ``dtype``: 1 for floats and bilevel images."""
    if dtype.kind in "iu":
        return float(np.iinfo(dtype).max)
    return 1.0


def heightmap(path: pathlib.Path, pixels: np.ndarray, full_white: float, options: Options) -> Grid:
    """A picture as a grid: full white (``full_white``) ``z_scale`` high, spanning ``size`` (or
    ``dx``/``dy`` per pixel, default 1), row 0 the top (north, largest y), the bottom-left pixel at
    the origin."""
    if pixels.dtype.kind not in "biuf":
        raise fail(path, f"pixels of type {pixels.dtype} are not heights")
    heights = grey(path, pixels)
    rows, cols = heights.shape
    if options.size is not None and (options.dx is not None or options.dy is not None):
        raise fail(path, "give the image's size or its pixel spacing dx/dy, not both")
    if options.size is None:
        step_x = 1.0 if options.dx is None else options.dx
        step_y = 1.0 if options.dy is None else options.dy
    else:
        width, height = options.size
        step_x = width / (cols - 1)
        step_y = step_x if height is None else height / (rows - 1)
    z_scale = 1.0 if options.z_scale is None else options.z_scale
    z = np.asarray(heights, dtype=float) * (z_scale / full_white)
    xs = step_x * np.arange(cols, dtype=float)
    ys = step_y * np.arange(rows - 1, -1, -1, dtype=float)
    return from_rows(z, xs, ys, voids=True)


def read_png(path: pathlib.Path, options: Options) -> Grid:
    """The grid of a PNG heightmap: 8- or 16-bit grey, colour read as luminance."""
    from PIL import Image, UnidentifiedImageError

    with open(path, "rb") as handle:
        head = handle.read(26)
    if not head.startswith(_PNG_SIGNATURE):
        raise fail(path, "not a PNG file (no PNG signature)")
    if len(head) < 26:
        raise fail(path, f"truncated inside its header ({len(head)} bytes; a PNG's signature and image header take 33)")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)
            with Image.open(path) as image:
                cols, rows = image.size
                mode = image.mode
                if rows * cols <= _base.MAX_NODES:
                    image.load()
                    if mode in ("P", "PA", "1"):
                        image = image.convert({"P": "RGB", "PA": "RGBA", "1": "L"}[mode])
                    pixels = np.asarray(image)
    except Image.DecompressionBombError:
        raise fail(path, f"an image of more than the limit of {_base.MAX_NODES:,} nodes") from None
    except (UnidentifiedImageError, OSError, SyntaxError, ValueError, EOFError) as exc:
        why = one_line(exc)
        if "truncated" in why:
            raise fail(path, f"truncated: its pixel data ends early ({why}); copy the file again") from None
        raise fail(path, f"not a readable PNG image ({why})") from None
    _base.check_nodes(path, cols, rows)
    full_white = 65535.0 if mode.startswith("I") else white(pixels.dtype)  # Pillow: "I"/"I;16" for 16-bit grey
    if head[24] == 16 and head[25] in (2, 6) and pixels.dtype == np.uint8:
        note(
            path,
            "a 16-bit colour PNG, which Pillow reads as 8 bits per channel; save it as 16-bit grey "
            "for the full height resolution",
        )
    return heightmap(path, pixels, full_white, options)
