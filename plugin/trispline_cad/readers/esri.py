"""ESRI ASCII grids (:func:`read_asc`): a header of ``name value`` lines, then the rows of heights.

The header holds ``ncols``, ``nrows``, ``xllcorner`` or ``xllcenter``, ``yllcorner`` or
``yllcenter``, ``cellsize`` (or ``dx`` and ``dy``) and optionally ``NODATA_value`` (NODATA cells
are voids).  Every field is checked as it is read, naming the line: counts must be whole numbers
from 2 to :data:`~._base.MAX_NODES`, positions finite, cell sizes positive and finite.  The data
are read in blocks of lines, never more values than the header promises; a token that is not a
number is named with its line.
"""

from __future__ import annotations

import itertools
import math
import pathlib

import numpy as np

from . import _base
from ._base import Grid, Options, fail, is_number, refuse_options
from ._raster import from_rows, voids

__all__ = ["read_asc", "ASC_FIELDS"]

#: The header fields of an ESRI ASCII grid (lower case; the file may use any case).
ASC_FIELDS = (
    "ncols",
    "nrows",
    "xllcorner",
    "xllcenter",
    "yllcorner",
    "yllcenter",
    "cellsize",
    "dx",
    "dy",
    "nodata_value",
)
_ASC_HELP = (
    "an ESRI ASCII grid header holds ncols, nrows, xllcorner or xllcenter, yllcorner or yllcenter, "
    "cellsize (or dx and dy) and optionally NODATA_value, one 'name value' per line"
)
_BLOCK_LINES = 4096


class _Header(dict):
    """Field name (lower case) → (value, the value's text, line number)."""


def _read_header(path: pathlib.Path, handle) -> tuple[_Header, int, str]:
    """Read the header from ``handle``: the fields, the number of lines before the data, and the
    first data line ('' if none)."""
    header = _Header()
    number = 0
    for line in iter(handle.readline, ""):
        tokens = line.split()
        if tokens and is_number(tokens[0]):
            return header, number, line
        number += 1
        if not tokens:
            continue
        name = tokens[0].lower()
        if name not in ASC_FIELDS:
            raise fail(path, f"line {number}: unknown header field {tokens[0][:40]!r}; {_ASC_HELP}")
        if name in header:
            raise fail(path, f"line {number}: header field {tokens[0]!r} given twice")
        if len(tokens) != 2 or not is_number(tokens[1]):
            raise fail(
                path, f"line {number}: header field {tokens[0]!r} needs one number, got {' '.join(tokens[1:])[:40]!r}"
            )
        header[name] = (float(tokens[1]), tokens[1][:40], number)
    return header, number, ""


def _field(path: pathlib.Path, header: _Header, *names: str) -> tuple[str, float, str, int]:
    found = [name for name in names if name in header]
    if len(found) != 1:
        which = " or ".join(names)
        raise fail(
            path, (f"the header lacks {which}" if not found else f"the header gives both {which}") + f"; {_ASC_HELP}"
        )
    return (found[0], *header[found[0]])


def _count(path: pathlib.Path, header: _Header, name: str) -> int:
    """``ncols`` or ``nrows``: a whole number from 2 to MAX_NODES (checked before it becomes an int)."""
    _, value, text, line = _field(path, header, name)
    if not (math.isfinite(value) and value == math.floor(value) and value >= 2):
        raise fail(path, f"line {line}: header field {name} = {text} must be a whole number >= 2")
    if value > _base.MAX_NODES:
        raise fail(
            path,
            f"line {line}: header field {name} = {text} is more than the limit of "
            f"{_base.MAX_NODES:,} nodes; resample it first (e.g. gdal_translate -outsize)",
        )
    return int(value)


def _geometry(path: pathlib.Path, header: _Header) -> tuple[int, int, np.ndarray, np.ndarray]:
    """``rows, cols`` and the node coordinates ``xs`` (west to east), ``ys`` (north to south)."""
    cols, rows = _count(path, header, "ncols"), _count(path, header, "nrows")
    _base.check_nodes(path, cols, rows)
    corners = [_field(path, header, "xllcorner", "xllcenter"), _field(path, header, "yllcorner", "yllcenter")]
    if "cellsize" in header:
        if "dx" in header or "dy" in header:
            raise fail(path, f"the header gives both cellsize and dx/dy; {_ASC_HELP}")
        steps = [("cellsize", *header["cellsize"])] * 2
    elif "dx" in header and "dy" in header:
        steps = [("dx", *header["dx"]), ("dy", *header["dy"])]
    else:
        raise fail(path, f"the header lacks cellsize (or dx and dy); {_ASC_HELP}")
    for name, value, text, line in corners:
        if not math.isfinite(value):
            raise fail(path, f"line {line}: header field {name} = {text} must be a finite position")
    for name, value, text, line in steps:
        if not (math.isfinite(value) and value > 0):
            raise fail(path, f"line {line}: header field {name} = {text} must be a positive cell size")
    (x_kind, x_ll, _, _), (y_kind, y_ll, _, _) = corners
    step_x, step_y = steps[0][1], steps[1][1]
    if not (math.isfinite(x_ll + step_x * cols) and math.isfinite(y_ll + step_y * rows)):
        raise fail(
            path,
            f"its header puts the far corner at ({x_ll + step_x * cols:g}, {y_ll + step_y * rows:g}): "
            "cell size or corner out of range",
        )
    x_centre = 0.5 if x_kind == "xllcorner" else 0.0
    y_centre = 0.5 if y_kind == "yllcorner" else 0.0
    xs = x_ll + step_x * (np.arange(cols) + x_centre)
    ys = y_ll + step_y * (np.arange(rows - 1, -1, -1) + y_centre)  # the first data row is the northernmost
    return rows, cols, xs, ys


def _values(path: pathlib.Path, handle, first_line: str, first: int, rows: int, cols: int) -> np.ndarray:
    """The ``rows × cols`` values after the header, read in blocks of lines (``first``: header lines)."""
    total = rows * cols
    values = np.empty(total)
    filled = 0
    number = first  # lines before the current block
    lines = itertools.chain([first_line] if first_line else [], handle)
    while block := list(itertools.islice(lines, _BLOCK_LINES)):
        tokens = " ".join(block).split()
        try:
            numbers = np.array(tokens, dtype=float)
        except ValueError:
            for index, line in enumerate(block, start=number + 1):
                for token in line.split():
                    if not is_number(token):
                        raise fail(path, f"line {index}: {token[:40]!r} is not a number") from None
            raise
        if filled + numbers.size > total:
            extra = total - filled
            line = next(i for i, n in enumerate(itertools.accumulate(len(b.split()) for b in block)) if n > extra)
            raise fail(
                path,
                f"the header promises nrows × ncols = {rows} × {cols} = {total:,} values, line "
                f"{number + line + 1} holds more",
            )
        values[filled : filled + numbers.size] = numbers
        filled += numbers.size
        number += len(block)
    if filled != total:
        raise fail(
            path, f"the header promises nrows × ncols = {rows} × {cols} = {total:,} values, the file holds {filled:,}"
        )
    return values.reshape(rows, cols)


def read_asc(path: pathlib.Path, options: Options) -> Grid:
    """The grid of an ESRI ASCII grid file; NODATA cells are NaN voids."""
    refuse_options(
        path, options, ("dx", "dy", "z_scale", "size"), "an ESRI ASCII grid carries its own x, y and heights"
    )
    try:
        with open(path, encoding="utf-8-sig") as handle:
            header, first, line = _read_header(path, handle)
            rows, cols, xs, ys = _geometry(path, header)
            values = _values(path, handle, line, first, rows, cols)  # only once the size is known
    except UnicodeDecodeError:
        raise fail(path, "not a text file (an ESRI ASCII grid is text)") from None
    nodata = None
    label = None
    if "nodata_value" in header:
        value, text, _ = header["nodata_value"]
        nodata = None if math.isnan(value) else np.float64(value)
        label = f"NODATA_value = {text}"
    return from_rows(voids(path, values, nodata, label), xs, ys, voids=True)
