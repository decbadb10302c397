"""What every reader shares: the limits, the one-line errors, the notes and the ``.npy`` header checks.

* limits — :data:`MAX_NODES` (grid size) and :data:`MAX_READ_BYTES` (the memory one file's declared
  data may take, a quarter of this machine's memory), both checked from what a file *declares*,
  before anything is allocated;
* errors — :func:`fail`: a ValueError whose one-line message starts with the file's name;
* notes — :class:`ReaderNote` (and :class:`RasterNote`), warnings about what a reader did;
* ``.npy`` headers — :func:`read_npy_header`, :func:`check_array_header`.
"""

from __future__ import annotations

import math
import os
import pathlib
import sys
import warnings
from typing import NamedTuple

import numpy as np

#: The largest grid accepted, in nodes (``(m+1)(n+1)``): 160 MB of float64.
MAX_NODES = 20_000_000


def _machine_memory() -> int:
    """Bytes of memory this process may use: the physical memory, or a smaller cgroup limit
    (a container's); 8 GiB where neither can be asked (Windows)."""
    try:
        total = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (AttributeError, ValueError, OSError):
        total = 8 << 30
    try:
        limit = pathlib.Path("/sys/fs/cgroup/memory.max").read_text().strip()
    except OSError:
        limit = ""
    if limit.isdigit() and 0 < int(limit) < total:
        total = int(limit)
    return total


#: The most memory one file's declared data may take when it is read: a quarter of this machine's
#: memory (6 GiB on 24 GiB).  Readers compare what a file declares (a raster's samples, an array's
#: shape, the points kept by :func:`~trispline_cad.readers.load_scattered`) with it before
#: allocating, so that a hostile or mistaken header is refused instead of exhausting the machine.
MAX_READ_BYTES = _machine_memory() // 4


class ReaderNote(UserWarning):
    """Something a reader did that its user should know (colour read as luminance, an alpha channel
    ignored, the points a class filter kept); the ``trispline`` command prints it as
    ``trispline: note: …``."""


class RasterNote(ReaderNote):
    """A :class:`ReaderNote` about a raster read by :func:`~trispline_cad.readers.load_grid`
    (colour read as luminance, an alpha channel ignored, coordinates in degrees)."""


_PACKAGE = os.path.dirname(os.path.abspath(__file__))


def note(path: pathlib.Path, text: str, category: type[ReaderNote] = RasterNote) -> None:
    """Warn ``category`` with ``text``, naming the file, attributed to the first caller outside this
    package (the user's line, whichever reader and generator the note comes from)."""
    frame, level = sys._getframe(0), 1
    while frame is not None and os.path.dirname(os.path.abspath(frame.f_code.co_filename)) == _PACKAGE:
        frame, level = frame.f_back, level + 1
    warnings.warn(f"{str(path)!r}: {text}", category, stacklevel=level)


def fail(path: pathlib.Path, problem: str) -> ValueError:
    """The ValueError for ``problem`` in the file ``path``: ``'path': problem``."""
    return ValueError(f"{str(path)!r}: {problem}")


def one_line(exc: BaseException) -> str:
    """``exc``'s message on one line (its type's name when it has none)."""
    return " ".join(str(exc).split()) or type(exc).__name__


def is_number(cell: str) -> bool:
    """True when ``float(cell)`` reads ``cell``."""
    try:
        float(cell)
    except ValueError:
        return False
    return True


def number_text(value: float) -> str:
    """A coordinate for a message: up to 12 significant digits, no exponent below 1e12 (``4000100``)."""
    return f"{value:.12g}"


def size_text(nbytes: float) -> str:
    """``nbytes`` for a message: ``'8.45 TiB'``."""
    for unit in ("B", "KiB", "MiB", "GiB", "TiB", "PiB"):
        if nbytes < 1024 or unit == "PiB":
            return f"{nbytes:.0f} {unit}" if unit == "B" else f"{nbytes:.3g} {unit}"
        nbytes /= 1024
    raise AssertionError("unreachable")


def check_read_bytes(path: pathlib.Path, what: str, nbytes: float, fix: str) -> None:
    """Refuse a file whose declared data (``what``, ``nbytes``) is more than :data:`MAX_READ_BYTES`."""
    if nbytes > MAX_READ_BYTES:
        raise fail(
            path,
            f"{what} = {size_text(nbytes)}, more than the reading limit of "
            f"{size_text(MAX_READ_BYTES)} (MAX_READ_BYTES: a quarter of this machine's memory); {fix}",
        )


def check_nodes(path: pathlib.Path, cols: int, rows: int) -> None:
    """Refuse rasters of more than :data:`MAX_NODES` nodes or fewer than 2 × 2."""
    if rows * cols > MAX_NODES:
        raise fail(
            path,
            f"a raster of {cols:,} × {rows:,} pixels = {rows * cols:,} nodes, more than the "
            f"limit of {MAX_NODES:,}; resample it first (e.g. gdal_translate -outsize)",
        )
    if rows < 2 or cols < 2:
        raise fail(path, f"a raster of {cols} × {rows} pixels; at least 2 × 2 are needed (one cell)")


def check_file(path) -> pathlib.Path:
    """``path`` as a Path to an existing regular file, else a ValueError naming it."""
    path = pathlib.Path(os.fspath(path))
    if not path.exists():
        raise fail(path, "no such file")
    if path.is_dir():
        raise fail(path, "is a directory, not a file")
    if not path.is_file():
        raise fail(path, "is not a regular file (a pipe or a device?); save the data to a file first")
    return path


class Grid(NamedTuple):
    """What a grid reader found: the nodes, ``z[i, j] = f(x[i], y[j])``, and whether NaN marks voids."""

    x: np.ndarray
    y: np.ndarray
    z: np.ndarray
    voids: bool = False


class Options(NamedTuple):
    """The caller's options of :func:`~trispline_cad.readers.load_grid`, validated but not
    defaulted (None: not given)."""

    dx: float | None
    dy: float | None
    z_scale: float | None
    size: tuple[float, float | None] | None


def refuse_options(path: pathlib.Path, options: Options, names: tuple[str, ...], why: str) -> None:
    """Refuse the options ``names`` that were given, saying ``why``."""
    given = [name for name in names if getattr(options, name) is not None]
    if given:
        raise fail(path, f"{why}; do not give {'/'.join(given)}")


# --------------------------------------------------------------------------- .npy headers


class ArrayHeader(NamedTuple):
    """An ``.npy`` array as its header declares it."""

    shape: tuple[int, ...]
    dtype: np.dtype
    fortran: bool


def read_npy_header(handle, path: pathlib.Path, name: str) -> ArrayHeader:
    """The header of the ``.npy`` array at ``handle``'s position (the file ``path``, array ``name``)."""
    try:
        version = np.lib.format.read_magic(handle)
        if version == (1, 0):
            shape, fortran, dtype = np.lib.format.read_array_header_1_0(handle)
        elif version in ((2, 0), (3, 0)):
            shape, fortran, dtype = np.lib.format.read_array_header_2_0(handle)
        else:
            raise ValueError(f"unsupported .npy version {version}")
    except (ValueError, OSError, EOFError, SyntaxError, TypeError, OverflowError) as exc:
        raise fail(path, f"array {name!r} is not a valid .npy array ({one_line(exc)})") from None
    return ArrayHeader(tuple(int(n) for n in shape), dtype, bool(fortran))


def check_array_header(
    path: pathlib.Path, name: str, header: ArrayHeader, ndim: int, limit: int | None, kinds: str = "biuf"
) -> None:
    """Refuse object and non-numeric dtypes, the wrong number of dimensions and shapes of more than
    ``limit`` values (None: only :data:`MAX_READ_BYTES`)."""
    shape, dtype = header.shape, header.dtype
    if dtype.hasobject:
        raise fail(
            path,
            f"array {name!r} holds Python objects (dtype {dtype}); only numeric "
            "arrays are read (pickles are never loaded)",
        )
    if dtype.kind not in kinds:
        raise fail(path, f"array {name!r} must be real numbers, got dtype {dtype}")
    if len(shape) != ndim:
        raise fail(path, f"array {name!r} must be {ndim}-D, got shape {tuple(shape)}")
    size = math.prod(shape)
    if limit is not None and size > limit:
        raise fail(
            path,
            f"array {name!r} declares shape {tuple(shape)} = {size:,} values, more than the limit of {limit:,} nodes",
        )
    check_read_bytes(
        path,
        f"array {name!r} declares shape {tuple(shape)} of {dtype}, {size:,} values",
        8.0 * size,
        "read a part of it",
    )
