"""What the raster readers (GeoTIFF, ESRI ASCII, heightmaps) share: row order and voids.

A raster stores its rows from the top of the picture down (row 0 is the northern edge);
:func:`from_rows` turns rows into ``z[i, j] = f(x[i], y[j])`` with both axes increasing.
:func:`nodata_value` reads a NODATA value *as the raster's own type* (GDAL compares pixels with
NODATA in the band's type), refusing values that type cannot hold; :func:`voids` marks those
pixels (and NaN pixels) as NaN.
"""

from __future__ import annotations

import math
import pathlib

import numpy as np

from ._base import Grid, fail

__all__ = ["from_rows", "nodata_value", "voids"]

_NODATA_FIX = (
    "set one the pixels can hold (gdal_edit.py -a_nodata VALUE file) or remove it (gdal_edit.py -unsetnodata file)"
)


def from_rows(rows: np.ndarray, xs: np.ndarray, ys: np.ndarray, voids: bool) -> Grid:
    """The grid of a raster whose ``rows[r, c]`` lies at ``(xs[c], ys[r])``, axes made increasing."""
    z = np.asarray(rows, dtype=float)
    if xs[-1] < xs[0]:
        xs, z = xs[::-1], z[:, ::-1]
    if ys[-1] < ys[0]:  # north-up: the first row is the northern edge
        ys, z = ys[::-1], z[::-1, :]
    return Grid(np.array(xs, dtype=float), np.array(ys, dtype=float), np.ascontiguousarray(z.T), voids)


def nodata_value(path: pathlib.Path, text: str, dtype: np.dtype, field: str) -> np.generic | None:
    """The NODATA value ``text`` (from ``field``) as a scalar of the pixels' ``dtype``, or None for
    NaN (NaN pixels are voids anyway).  Integers are read exactly (not through float64: uint64's
    18446744073709551615 and int64's 2**53 + 1 are distinct values); a value the type cannot hold
    (``inf`` or ``1.5`` for integers, ``1e39`` for float32) is refused, since which cells are voids
    would then be a guess."""
    dtype = np.dtype(dtype)
    try:
        number = float(text)
    except ValueError:
        raise fail(path, f"its {field} {text[:40]!r} is not a number") from None
    what = f"its {field} {text[:40]!r} is not a value its {dtype} pixels can hold"
    if dtype.kind == "f":
        if math.isnan(number):
            return None
        with np.errstate(over="ignore"):
            value = dtype.type(number)  # rounded to the nearest value of the pixels' type
        if math.isfinite(number) and not np.isfinite(value):
            raise fail(
                path,
                f"{what} (beyond ±{float(np.finfo(dtype).max):g}), so which cells are voids is unclear; {_NODATA_FIX}",
            )
        return value
    if dtype.kind == "b":
        low, high = 0, 1
    else:
        info = np.iinfo(dtype)
        low, high = int(info.min), int(info.max)
    try:
        whole = int(text.strip())  # exact, beyond 2**53
    except ValueError:
        whole = int(number) if math.isfinite(number) and number == int(number) else None
    if whole is None or not low <= whole <= high:
        raise fail(path, f"{what} ({low} to {high}), so which cells are voids is unclear; {_NODATA_FIX}")
    return dtype.type(whole)


def voids(path: pathlib.Path, data: np.ndarray, nodata: np.generic | None, label: str | None) -> np.ndarray:
    """``data`` as float64 with its ``nodata`` pixels (compared in ``data``'s own type, see
    :func:`nodata_value`) and its NaN pixels as NaN; every cell a void is refused, naming the
    NODATA as ``label`` (e.g. ``'GDAL_NODATA = -9999'``; None: the file has none)."""
    z = np.array(data, dtype=float)
    if nodata is not None:
        z[data == nodata] = np.nan
    if np.isnan(z).all():
        raise fail(
            path, "every cell is a void (" + ("NaN" if label is None else label) + "); there are no heights to fit"
        )
    return z
