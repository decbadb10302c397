"""Scattered points (x, y, z) from files: :func:`iter_scattered` (in chunks) and :func:`load_scattered`.

The formats, by extension (the table :data:`SCATTERED_READERS`):

* ``.xyz``, ``.txt``, ``.csv`` — text columns, header or not, delimiter sniffed, columns chosen by
  name or index (``columns=``, ``delimiter=``; see :mod:`.columns`);
* ``.npy`` — one array of shape ``(N, 3)``, a row ``(x, y, z)`` per point;
* ``.npz`` — one array of shape ``(N, 3)`` (any name), or exactly the 1-D arrays ``x``, ``y``, ``z``
  of one length;
* ``.las``, ``.laz`` — LAS point clouds (laspy; LAZ through lazrs) with a class filter
  (``classes=``, default ground when the file has ground points; see :mod:`.las`).

Scattered points or a height grid?
    :func:`holds_scattered` decides from the extension and the first bytes, never the values:
    ``.xyz``, ``.txt``, ``.las`` and ``.laz`` always hold points; an ``.npy`` when its array is
    2-D with three columns, ``(N, 3)``; an ``.npz`` when it holds one ``(N, 3)`` array or 1-D
    ``x``, ``y``, ``z`` of one length (a height grid's ``z`` is 2-D; a grid of 3-D points is a 3-D
    ``points``); a ``.csv`` when its first line is a header (a name above a number) or it has
    exactly three columns.  Everything else of those extensions is a height grid for
    :func:`~.table.load_grid`.  So a height grid with exactly three columns (``(m+1, 3)`` nodes)
    reads as points: save such a grid as an ``.npz`` with ``x``, ``y`` and ``z``.

Reading
    Every file is read in chunks of ``chunk_points`` points (text: lines), with a progress bar
    (tqdm, on a terminal, once a read takes more than a second).  :func:`iter_scattered` holds one
    chunk at a time (``.npz`` archives are loaded whole: they cannot be read in parts);
    :func:`load_scattered` keeps the chunks and joins them, about 1.3 copies of the points kept
    at its peak, and refuses to keep more than :data:`~._base.MAX_READ_BYTES`.  Points outside
    ``bbox = (xmin, ymin, xmax, ymax)`` (bounds included) are dropped, with a note.

Errors
    One ValueError naming the file and the line (text), row (arrays), field or point (LAS):
    a text cell that is not a number (its line and column), NaN or infinite coordinates, a
    truncated file, no points left after the class filter or the bbox (with the classes the file
    has and how to choose them, or the points' extent), fewer than :data:`MIN_POINTS` points.
    Errors about the whole file (no points left, too few) come when the iteration ends.
"""

from __future__ import annotations

import math
import operator
import os
import pathlib
from collections.abc import Callable, Iterable, Iterator, Sequence
from typing import Literal, NamedTuple

import numpy as np

from . import _base
from ._base import ReaderNote, check_file, check_read_bytes, fail, note, number_text, one_line, read_npy_header
from .arrays import load_npz_arrays, npz_header, npz_headers, npz_kind
from .columns import csv_holds_scattered, open_columns
from .las import open_las

__all__ = [
    "ScatteredPoints",
    "iter_scattered",
    "load_scattered",
    "holds_scattered",
    "SCATTERED_READERS",
    "SCATTERED_FORMATS",
    "ScatteredReader",
    "MIN_POINTS",
    "CHUNK_POINTS",
]

#: Points (text: lines) read at a time.
CHUNK_POINTS = 1_000_000
#: The fewest points accepted: six determine a quadratic, the limit of a smoothing fit as λ → ∞.
MIN_POINTS = 6

Classes = Literal["auto"] | int | Iterable[int] | None


class ScatteredPoints(NamedTuple):
    """Scattered points: three float64 arrays of equal length (``x, y, z = points`` unpacks them)."""

    x: np.ndarray
    y: np.ndarray
    z: np.ndarray


class _Options(NamedTuple):
    columns: tuple[str | int, str | int, str | int] | None
    delimiter: str | None
    classes: Literal["auto"] | tuple[int, ...] | None
    chunk_points: int


#: ``chunks(bar)``: yields ``(x, y, z)`` blocks and advances the progress bar ``bar``.
Chunks = Callable[..., Iterator[tuple[np.ndarray, np.ndarray, np.ndarray]]]


class ScatteredReader(NamedTuple):
    """One format of :func:`iter_scattered`."""

    #: ``open(path, options) -> (total, unit, chunks)``: checks the file's header, returns what the
    #: progress bar counts and the chunks.
    open: Callable[[pathlib.Path, _Options], tuple[int, str, Chunks]]
    #: What the file holds, for documentation and the command line's help.
    description: str
    #: The keyword options the format takes, besides ``bbox``, ``chunk_points`` and ``progress``.
    takes: tuple[str, ...]


# --------------------------------------------------------------------------- arrays


def _check_points_header(path: pathlib.Path, name: str, header: _base.ArrayHeader) -> int:
    """The number of points of an ``(N, 3)`` array, refusing other shapes and dtypes."""
    shape, dtype = header.shape, header.dtype
    if dtype.hasobject:
        raise fail(
            path,
            f"array {name!r} holds Python objects (dtype {dtype}); only numeric arrays are read "
            "(pickles are never loaded)",
        )
    if dtype.kind not in "iuf":
        raise fail(
            path,
            f"array {name!r} must be real numbers, got dtype {dtype}"
            + ("; save np.column_stack([a['x'], a['y'], a['z']])" if dtype.names else ""),
        )
    if len(shape) == 2 and shape[0] == 3 and shape[1] != 3:
        raise fail(
            path,
            f"array {name!r} has shape {shape}: scattered points are (N, 3), one row (x, y, z) per "
            "point; save its transpose (a.T)",
        )
    if len(shape) != 2 or shape[1] != 3:
        raise fail(
            path,
            f"array {name!r} has shape {shape}; scattered points are an (N, 3) array, one row "
            "(x, y, z) per point (a height grid is read by load_grid)",
        )
    return shape[0]


def _finite_rows(path: pathlib.Path, block: np.ndarray, start: int, name: str) -> None:
    finite = np.isfinite(block)
    if not finite.all():
        row, column = np.argwhere(~finite)[0]
        raise fail(
            path,
            f"{name}[{start + row}] = ({', '.join(f'{v:g}' for v in block[row])}): its "
            f"{'xyz'[column]} is not finite; remove or fix that point",
        )


def _open_npy(path: pathlib.Path, options: _Options) -> tuple[int, str, Chunks]:
    with open(path, "rb") as handle:
        header = read_npy_header(handle, path, "points")
        start = handle.tell()
    count = _check_points_header(path, "points", header)
    need = start + count * 3 * header.dtype.itemsize
    if path.stat().st_size < need:
        raise fail(
            path,
            f"truncated: its header declares {count:,} points ({need:,} bytes with the header), "
            f"the file has {path.stat().st_size:,} bytes; copy it again",
        )

    def chunks(bar):
        data = np.load(path, mmap_mode="r", allow_pickle=False)
        step = options.chunk_points
        for first in range(0, count, step):
            block = np.asarray(data[first : first + step], dtype=float)
            _finite_rows(path, block, first, "points")
            bar.update(len(block))
            yield block[:, 0].copy(), block[:, 1].copy(), block[:, 2].copy()

    return count, " points", chunks


def _open_npz(path: pathlib.Path, options: _Options) -> tuple[int, str, Chunks]:
    headers = npz_headers(path)
    flat = all(isinstance(h, _base.ArrayHeader) and len(h.shape) == 1 for h in headers.values())
    kind = "scattered" if set(headers) == {"x", "y", "z"} and flat else npz_kind(headers)
    if kind == "grid":
        raise fail(path, "holds a height grid (x, y 1-D, z 2-D), not scattered points: read it with load_grid")
    if kind == "points":
        raise fail(path, "holds a grid of 3-D points ('points' of shape (m+1, n+1, 3)): read it with load_points")
    if kind is None:
        raise fail(
            path,
            "an .npz of scattered points holds one (N, 3) array, or exactly the 1-D arrays x, y, z "
            f"of equal length; it holds {', '.join(map(repr, sorted(headers))) or 'no arrays'}",
        )
    if set(headers) == {"x", "y", "z"}:
        lengths = {}
        for key in "xyz":
            header = npz_header(headers, key)
            if header.dtype.hasobject or header.dtype.kind not in "iuf":
                raise fail(path, f"array {key!r} must be real numbers, got dtype {header.dtype}")
            lengths[key] = header.shape[0]
        if len(set(lengths.values())) != 1:
            raise fail(
                path,
                "the arrays x, y, z must have equal lengths, got "
                + ", ".join(f"{k}: {n:,}" for k, n in lengths.items()),
            )
        count = lengths["x"]
        check_read_bytes(
            path,
            f"its arrays declare {count:,} points",
            48.0 * count,
            "an .npz is loaded whole: save the points as an (N, 3) .npy, which is read in chunks",
        )
        names = ("x", "y", "z")
    else:
        (name,) = headers
        count = _check_points_header(path, name, npz_header(headers, name))
        check_read_bytes(
            path,
            f"array {name!r} declares {count:,} points",
            48.0 * count,
            "an .npz is loaded whole: save the points as an (N, 3) .npy, which is read in chunks",
        )
        names = (name,)

    def chunks(bar):
        arrays = load_npz_arrays(path, names)
        if len(names) == 1:
            data = arrays[names[0]]
            columns = data[:, 0], data[:, 1], data[:, 2]
            label = names[0]
        else:
            columns = tuple(arrays[k] for k in names)
            label = None
        step = options.chunk_points
        for first in range(0, count, step):
            x, y, z = (np.asarray(c[first : first + step], dtype=float).copy() for c in columns)
            for key, values in zip("xyz", (x, y, z)):
                bad = np.flatnonzero(~np.isfinite(values))
                if bad.size:
                    where = f"{label}[{first + bad[0]}, {'xyz'.index(key)}]" if label else f"{key}[{first + bad[0]}]"
                    raise fail(path, f"{where} = {values[bad[0]]}: its {key} is not finite; remove or fix that point")
            bar.update(len(x))
            yield x, y, z

    return count, " points", chunks


def _open_text(path: pathlib.Path, options: _Options) -> tuple[int, str, Chunks]:
    size, chunks = open_columns(
        path, columns=options.columns, delimiter=options.delimiter, chunk_points=options.chunk_points
    )
    return size, "B", chunks


def _open_las(path: pathlib.Path, options: _Options) -> tuple[int, str, Chunks]:
    count, chunks = open_las(path, classes=options.classes, chunk_points=options.chunk_points)
    return count, " points", chunks


_TEXT = "text columns x y z: header or not, delimiter sniffed, columns= by name or index"
#: The formats of scattered points by lower-case extension: what :func:`iter_scattered` and
#: :func:`load_scattered` read.
SCATTERED_READERS: dict[str, ScatteredReader] = {
    ".xyz": ScatteredReader(_open_text, _TEXT, ("columns", "delimiter")),
    ".txt": ScatteredReader(_open_text, _TEXT, ("columns", "delimiter")),
    ".csv": ScatteredReader(_open_text, _TEXT + " (a .csv with a header or three columns)", ("columns", "delimiter")),
    ".npy": ScatteredReader(_open_npy, "an (N, 3) array, a row x, y, z per point", ()),
    ".npz": ScatteredReader(_open_npz, "one (N, 3) array, or 1-D arrays x, y, z of equal length", ()),
    ".las": ScatteredReader(
        _open_las, "a LAS point cloud: ground (class 2) when it has any, classes= chooses", ("classes",)
    ),
    ".laz": ScatteredReader(_open_las, "a compressed LAS point cloud (lazrs), as .las", ("classes",)),
}
#: Extensions :func:`iter_scattered` reads.
SCATTERED_FORMATS = tuple(SCATTERED_READERS)


# --------------------------------------------------------------------------- options


def _check_columns(columns) -> tuple[str | int, str | int, str | int] | None:
    if columns is None:
        return None
    if isinstance(columns, (str, bytes)) or not isinstance(columns, Sequence) or len(columns) != 3:
        raise ValueError(
            f"`columns` must be three column names or 0-based indices (x, y, z), e.g. "
            f"columns=('x', 'y', 'z') or columns=(0, 1, 2), got {columns!r}"
        )
    chosen = []
    for role, column in zip("xyz", columns):
        if isinstance(column, str):
            chosen.append(column.strip())
        elif isinstance(column, (bool, np.bool_)) or not isinstance(column, (int, np.integer)):
            raise TypeError(
                f"`columns` for {role} must be a name (str) or a 0-based index (int), got "
                f"{type(column).__name__} {column!r}"
            )
        elif column < 0:
            raise ValueError(f"`columns` for {role} must be a 0-based index >= 0, got {column}")
        else:
            chosen.append(int(column))
    if len(set(chosen)) != 3:
        raise ValueError(f"`columns` must name three different columns, got {columns!r}")
    return tuple(chosen)


def _check_delimiter(delimiter) -> str | None:
    if delimiter is None:
        return None
    if not isinstance(delimiter, str):
        raise TypeError(f"`delimiter` must be one character (or None: sniffed), got {type(delimiter).__name__}")
    if len(delimiter) != 1 or delimiter in '\n\r"#.0123456789+-eE':
        raise ValueError(
            f"`delimiter` must be one character such as ',', ';', '\\t' or '|' (or None: sniffed; "
            f"whitespace is sniffed as any run of spaces and tabs), got {delimiter!r}"
        )
    return None if delimiter == " " else delimiter


def _check_classes(classes) -> Literal["auto"] | tuple[int, ...] | None:
    if classes is None or (isinstance(classes, str) and classes == "auto"):
        return classes
    values = [classes] if isinstance(classes, (int, np.integer)) else classes
    if isinstance(values, str) or not isinstance(values, Iterable):
        raise TypeError(f"`classes` must be 'auto', None, a class number or a sequence of them, got {classes!r}")
    values = list(values)
    for value in values:
        if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
            raise TypeError(
                f"`classes` must hold class numbers (ints 0 to 255, e.g. 2 for ground), got "
                f"{type(value).__name__} {value!r}"
            )
        if not 0 <= value <= 255:
            raise ValueError(f"`classes` must hold class numbers from 0 to 255 (e.g. 2 for ground), got {value}")
    if not values:
        raise ValueError(
            "`classes` is empty; give class numbers (e.g. classes=(2,) for ground), or None for every point"
        )
    return tuple(sorted({int(v) for v in values}))


def _check_bbox(bbox) -> tuple[float, float, float, float] | None:
    if bbox is None:
        return None
    if isinstance(bbox, (str, bytes)) or not isinstance(bbox, Sequence) or len(bbox) != 4:
        raise ValueError(f"`bbox` must be (xmin, ymin, xmax, ymax), got {bbox!r}")
    from ..checks import check_real

    xmin, ymin, xmax, ymax = (check_real(v, f"bbox[{i}]") for i, v in enumerate(bbox))
    if not (xmin < xmax and ymin < ymax):
        raise ValueError(f"`bbox` must be (xmin, ymin, xmax, ymax) with xmin < xmax and ymin < ymax, got {bbox!r}")
    return xmin, ymin, xmax, ymax


def _check_chunk(chunk_points) -> int:
    if isinstance(chunk_points, (bool, np.bool_)) or not isinstance(chunk_points, (int, np.integer)):
        raise TypeError(f"`chunk_points` must be an int >= 1, got {chunk_points!r}")
    value = operator.index(chunk_points)
    if value < 1:
        raise ValueError(f"`chunk_points` must be an int >= 1, got {value}")
    return value


def _check_progress(progress) -> bool | None:
    if progress is not None and not isinstance(progress, (bool, np.bool_)):
        raise TypeError(
            f"`progress` must be True, False or None (a bar on a terminal for reads over a second), got {progress!r}"
        )
    return None if progress is None else bool(progress)


# --------------------------------------------------------------------------- reading


def holds_scattered(path: str | os.PathLike) -> bool:
    """True when ``path`` holds scattered points rather than a height grid (see the module docstring:
    the extension, the array shapes or a ``.csv``'s first lines decide; no data is read)."""
    path = pathlib.Path(path)
    if not path.is_file():
        return False
    suffix = path.suffix.lower()
    try:
        if suffix in (".xyz", ".txt", ".las", ".laz"):
            return True
        if suffix == ".csv":
            return csv_holds_scattered(path)
        if suffix == ".npy":
            with open(path, "rb") as handle:
                shape = read_npy_header(handle, path, "points").shape
            return len(shape) == 2 and shape[1] == 3
        if suffix == ".npz":
            return npz_kind(npz_headers(path)) == "scattered"
    except (ValueError, OSError):
        return False
    return False


def _describe(box: tuple[float, float, float, float]) -> str:
    return f"bbox (xmin, ymin, xmax, ymax) = ({', '.join(map(number_text, box))})"


def _iterate(
    path: pathlib.Path, total: int, unit: str, chunks: Chunks, box, progress: bool | None
) -> Iterator[ScatteredPoints]:
    from tqdm import tqdm

    bar = tqdm(
        total=total,
        unit=unit,
        unit_scale=True,
        desc=path.name,
        leave=False,
        disable=None if progress is None else not progress,
        delay=1.0 if progress is None else 0.0,
    )
    blocks = chunks(bar)
    seen = kept = 0
    span = [math.inf, -math.inf, math.inf, -math.inf]
    try:
        for x, y, z in blocks:
            seen += len(x)
            if box is not None and len(x):
                span = [
                    min(span[0], float(x.min())),
                    max(span[1], float(x.max())),
                    min(span[2], float(y.min())),
                    max(span[3], float(y.max())),
                ]
                inside = (x >= box[0]) & (x <= box[2]) & (y >= box[1]) & (y <= box[3])
                if not inside.all():
                    x, y, z = x[inside], y[inside], z[inside]
            kept += len(x)
            if len(x):
                yield ScatteredPoints(x, y, z)
    except OSError as exc:
        raise fail(path, f"cannot be read ({exc.strerror or one_line(exc)})") from None
    finally:
        blocks.close()
        bar.close()
    if box is not None and seen and kept < MIN_POINTS:
        extent = (
            f"x {number_text(span[0])} to {number_text(span[1])}, y {number_text(span[2])} to {number_text(span[3])}"
        )
        raise fail(
            path,
            f"{'none' if not kept else f'only {kept}'} of the {seen:,} points read "
            f"lie{'s' if kept == 1 else ''} inside {_describe(box)}; they span {extent}",
        )
    if kept < MIN_POINTS:
        raise fail(
            path,
            f"holds {'no' if not kept else f'only {kept}'} point{'s' if kept != 1 else ''}; at least "
            f"{MIN_POINTS} are needed (six determine a quadratic, what heavy smoothing tends to)",
        )
    if box is not None and kept < seen:
        note(path, f"kept the {kept:,} of its {seen:,} points inside {_describe(box)}", ReaderNote)


def iter_scattered(
    path: str | os.PathLike,
    *,
    columns: Sequence[str | int] | None = None,
    delimiter: str | None = None,
    classes: Classes = "auto",
    bbox: Sequence[float] | None = None,
    chunk_points: int = CHUNK_POINTS,
    progress: bool | None = None,
) -> Iterator[ScatteredPoints]:
    """Scattered points of a file, chunk by chunk: an iterator of :class:`ScatteredPoints`.

    The arguments and the file's header are checked at once (ValueError now); the points are read
    as the iterator advances, one chunk in memory at a time.  See :mod:`trispline_cad.readers.scattered`.

    Parameters
    ----------
    path : str or os.PathLike
        ``.xyz``, ``.txt``, ``.csv`` (text columns), ``.npy``, ``.npz`` (arrays), ``.las``, ``.laz``.
    columns : (x, y, z) of str or int, optional
        Text files: the columns holding x, y and z, names of the header (any case) or 0-based
        indices.  Default: the header's ``x``, ``y``, ``z``, or the only three columns.
    delimiter : str, optional
        Text files: the field separator; default sniffed (``;``, ``,``, tab, ``|``, else whitespace).
    classes : 'auto', None, int or sequence of int, optional
        LAS/LAZ: the ASPRS classes kept.  ``'auto'`` (default): ground (2) when the file has any
        ground point, else every point; None: every point.
    bbox : (xmin, ymin, xmax, ymax), optional
        Keep the points inside (bounds included).
    chunk_points : int, optional
        Points (text: lines) per chunk, default :data:`CHUNK_POINTS`.
    progress : bool, optional
        True: a progress bar on stderr; False: none; None (default): on a terminal, once the read
        takes more than a second.

    Yields
    ------
    ScatteredPoints
        ``(x, y, z)``, float64 arrays of one chunk (never empty).

    Raises
    ------
    ValueError
        The file, the line (text), row (arrays) or field named: see the module docstring.  Errors
        about the file as a whole (no points left, fewer than :data:`MIN_POINTS`) are raised when
        the iteration ends.
    TypeError
        An option of the wrong type.

    Warns
    -----
    ReaderNote
        What a class filter or ``bbox`` left out.
    """
    opts = _Options(
        _check_columns(columns), _check_delimiter(delimiter), _check_classes(classes), _check_chunk(chunk_points)
    )
    box = _check_bbox(bbox)
    show = _check_progress(progress)
    path = check_file(path)
    suffix = path.suffix.lower()
    if suffix not in SCATTERED_READERS:
        raise fail(
            path,
            f"unknown extension {path.suffix!r} for scattered points; choose one of " + ", ".join(SCATTERED_FORMATS),
        )
    reader = SCATTERED_READERS[suffix]
    given = {"columns": opts.columns is not None, "delimiter": delimiter is not None, "classes": opts.classes != "auto"}
    refused = [name for name, set_ in given.items() if set_ and name not in reader.takes]
    if refused:
        takes = {
            "columns": "text files (.xyz, .txt, .csv)",
            "delimiter": "text files (.xyz, .txt, .csv)",
            "classes": "LAS/LAZ files",
        }
        raise fail(
            path,
            "; ".join(f"{name} applies to {takes[name]}" for name in refused)
            + f", not to {suffix}: do not give {'/'.join(refused)}",
        )
    try:
        total, unit, chunks = reader.open(path, opts)
    except OSError as exc:
        raise fail(path, f"cannot be read ({exc.strerror or one_line(exc)})") from None
    return _iterate(path, total, unit, chunks, box, show)


def load_scattered(
    path: str | os.PathLike,
    *,
    columns: Sequence[str | int] | None = None,
    delimiter: str | None = None,
    classes: Classes = "auto",
    bbox: Sequence[float] | None = None,
    chunk_points: int = CHUNK_POINTS,
    progress: bool | None = None,
) -> ScatteredPoints:
    """All the scattered points of a file: ``x, y, z = load_scattered(path)``.

    The arguments are those of :func:`iter_scattered`, which reads the chunks; they are joined at
    the end (about 1.3 copies of the points kept at the peak).  Beyond
    :data:`~._base.MAX_READ_BYTES` of points kept, the read is refused: stream the file with
    :func:`iter_scattered` or keep fewer points (``bbox``, ``classes``).

    Returns
    -------
    ScatteredPoints
        ``(x, y, z)``, float64 arrays of equal length, at least :data:`MIN_POINTS`; the points span
        an area (x and y each take more than one value).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "survey.csv"
    >>> _ = p.write_text("id;east;north;height\\n" + "".join(f"{i};{i % 3};{i // 3};{i / 10}\\n" for i in range(9)))
    >>> x, y, z = load_scattered(p, columns=("east", "north", "height"))
    >>> x.tolist()[:4], y.tolist()[:4], z.tolist()[:4]
    ([0.0, 1.0, 2.0, 0.0], [0.0, 0.0, 0.0, 1.0], [0.0, 0.1, 0.2, 0.3])
    """
    parts: tuple[list[np.ndarray], list[np.ndarray], list[np.ndarray]] = ([], [], [])
    count = 0
    file = pathlib.Path(os.fspath(path))
    for chunk in iter_scattered(
        path,
        columns=columns,
        delimiter=delimiter,
        classes=classes,
        bbox=bbox,
        chunk_points=chunk_points,
        progress=progress,
    ):
        count += len(chunk.x)
        check_read_bytes(
            file,
            f"the {count:,} points kept so far take",
            32.0 * count,
            "read it in chunks with iter_scattered, or keep fewer points with bbox= or classes=",
        )
        for part, values in zip(parts, chunk):
            part.append(values)
    joined = []
    for part in parts:
        joined.append(np.concatenate(part))
        part.clear()  # free each coordinate's chunks once joined
    x, y, z = joined
    for name, values in (("x", x), ("y", y)):
        if values.min() == values.max():
            raise fail(
                file,
                f"all its {count:,} points have {name} = {number_text(values[0])}; scattered points must "
                "span an area (x and y each take several values)",
            )
    return ScatteredPoints(x, y, z)
