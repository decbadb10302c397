"""Grids stored as arrays: ``.npz`` (x, y, z), ``.npy`` and ``.csv`` z matrices, and ``.npz`` grids
of 3-D points (:func:`load_points`).

Files are never unpickled (``allow_pickle=False``) and every array's declared shape and dtype are
checked (:func:`~._base.check_array_header`) before its data is read.  :func:`npz_kind` is the one
rule that tells the ``.npz`` layouts apart (a height grid, a grid of 3-D points, scattered points).
"""

from __future__ import annotations

import os
import pathlib
import zipfile
from collections.abc import Callable
from typing import Literal

import numpy as np

from . import _base
from ._base import ArrayHeader, Grid, Options, check_array_header, fail, is_number, one_line, read_npy_header

__all__ = [
    "read_npz",
    "read_npy",
    "read_csv",
    "holds_points",
    "load_points",
    "npz_headers",
    "npz_header",
    "npz_kind",
    "load_npz_arrays",
    "no_image_options",
    "MAX_CSV_LINE",
]

_NPZ_KEYS = ("x", "y", "z")

#: Longest line of a ``.csv`` grid, in characters (a row of two million 30-character numbers).
MAX_CSV_LINE = 1 << 26


def npz_headers(path: pathlib.Path) -> dict[str, ArrayHeader | ValueError]:
    """The arrays of an ``.npz`` archive by name (``.npy`` dropped) and their headers, no data read;
    a member that is not an ``.npy`` array maps to the ValueError that says so."""
    try:
        with zipfile.ZipFile(path) as archive:
            headers: dict[str, ArrayHeader | ValueError] = {}
            for member in archive.namelist():
                name = member[:-4] if member.endswith(".npy") else member
                with archive.open(member) as handle:
                    try:
                        headers[name] = read_npy_header(handle, path, name)
                    except ValueError as exc:
                        headers[name] = exc
            return headers
    except (zipfile.BadZipFile, EOFError, NotImplementedError, RuntimeError, ValueError) as exc:
        raise fail(path, f"not a valid .npz archive ({one_line(exc)})") from None


def npz_header(headers: dict[str, ArrayHeader | ValueError], name: str) -> ArrayHeader:
    """The header of the array ``name`` (raising the error if it is not an ``.npy`` array)."""
    header = headers[name]
    if isinstance(header, ValueError):
        raise header
    return header


def npz_kind(headers: dict[str, ArrayHeader]) -> Literal["grid", "points", "scattered"] | None:
    """What an ``.npz`` archive holds, from its arrays' names and shapes (no data read).

    * ``"scattered"`` — exactly ``x``, ``y``, ``z``, all 1-D of one length (scattered points), or
      exactly one array of shape ``(N, 3)`` whatever its name;
    * ``"grid"`` — exactly ``x``, ``y``, ``z`` otherwise (a height grid, :func:`read_npz`, which
      names what is wrong with them);
    * ``"points"`` — otherwise, an array ``points`` (a grid of 3-D points, :func:`load_points`);
    * None — none of these (:func:`read_npz` names what is missing).
    """
    shapes = {name: h.shape for name, h in headers.items() if isinstance(h, ArrayHeader)}
    if set(headers) == set(_NPZ_KEYS):
        flat = all(len(shapes.get(k, ())) == 1 for k in _NPZ_KEYS)
        return "scattered" if flat and len({shapes[k] for k in _NPZ_KEYS}) == 1 else "grid"
    if len(shapes) == len(headers) == 1:
        (shape,) = shapes.values()
        if len(shape) == 2 and shape[1] == 3:
            return "scattered"
    return "points" if "points" in headers else None


def read_npz(path: pathlib.Path, options: Options) -> Grid:
    """The grid of an ``.npz`` archive holding exactly ``x`` (1-D), ``y`` (1-D) and ``z`` (2-D)."""
    if options.dx is not None or options.dy is not None:
        raise fail(path, "an .npz grid carries its own x and y; do not give dx/dy")
    no_image_options(path, options, "an .npz grid")
    headers = npz_headers(path)
    missing = [k for k in _NPZ_KEYS if k not in headers]
    extra = sorted(set(headers) - set(_NPZ_KEYS))
    if missing or extra:
        parts = []
        if missing:
            parts.append("missing " + ", ".join(map(repr, missing)))
        if extra:
            parts.append("unexpected " + ", ".join(map(repr, extra)))
        hint = ""
        if npz_kind(headers) == "scattered":
            hint = "; it holds scattered points (an (N, 3) array): read them with load_scattered"
        elif npz_kind(headers) == "points":
            hint = "; it holds a grid of 3-D points ('points'): read it with load_points"
        raise fail(path, "an .npz grid must hold exactly the arrays 'x', 'y', 'z'; " + " and ".join(parts) + hint)
    if npz_kind(headers) == "scattered":
        shape = npz_header(headers, "z").shape
        raise fail(
            path,
            f"its 'z' is 1-D (shape {shape}): scattered points x, y, z, not a grid "
            "(z[i, j] = f(x[i], y[j]) is 2-D); read them with load_scattered",
        )
    for key, ndim in zip(_NPZ_KEYS, (1, 1, 2)):
        check_array_header(path, key, npz_header(headers, key), ndim, _base.MAX_NODES)
    arrays = load_npz_arrays(path, _NPZ_KEYS)
    return Grid(*(np.asarray(arrays[k], dtype=float) for k in _NPZ_KEYS))


def load_npz_arrays(path: pathlib.Path, names: tuple[str, ...]) -> dict[str, np.ndarray]:
    """The arrays ``names`` of an ``.npz`` archive whose headers were checked."""
    try:
        with np.load(path, allow_pickle=False) as archive:
            return {key: archive[key] for key in names}
    except (ValueError, OSError, EOFError, zipfile.BadZipFile, KeyError) as exc:
        raise fail(path, f"corrupt or truncated .npz data ({one_line(exc)})") from None


def load_npy(path: pathlib.Path) -> np.ndarray:
    """The 2-D array of an ``.npy`` file whose header passes :func:`check_array_header`."""
    with open(path, "rb") as handle:
        header = read_npy_header(handle, path, "z")
    check_array_header(path, "z", header, 2, _base.MAX_NODES)
    try:
        return np.load(path, allow_pickle=False)
    except (ValueError, OSError, EOFError) as exc:
        raise fail(path, f"corrupt or truncated .npy data ({one_line(exc)})") from None


def load_csv(path: pathlib.Path) -> np.ndarray:
    """The z matrix of a comma-separated ``.csv`` grid, one row per line."""
    rows: list[np.ndarray] = []
    width = None
    total = 0
    try:
        with open(path, encoding="utf-8-sig", newline="") as handle:
            for number, line in enumerate(iter(lambda: handle.readline(MAX_CSV_LINE + 1), ""), start=1):
                if len(line) > MAX_CSV_LINE:
                    raise fail(
                        path,
                        f"line {number} is longer than {MAX_CSV_LINE:,} characters; a .csv grid "
                        "holds one row of numbers per line",
                    )
                text = line.strip()
                if not text:
                    continue
                cells = [cell.strip() for cell in text.split(",")]
                try:
                    row = np.array(cells, dtype=float)
                except ValueError:
                    column = next(c for c, cell in enumerate(cells, start=1) if not is_number(cell))
                    hint = ""
                    if not rows:
                        from .scattered import holds_scattered

                        if holds_scattered(path):
                            hint = (
                                "; a header line: scattered points (x, y, z columns) are read by "
                                "load_scattered, a .csv grid holds numbers only"
                            )
                    raise fail(
                        path, f"line {number}, column {column}: {cells[column - 1][:40]!r} is not a number{hint}"
                    ) from None
                if width is None:
                    width = row.size
                elif row.size != width:
                    raise fail(
                        path,
                        f"line {number} has {row.size} values but the first row has "
                        f"{width}; every row must be equally long",
                    )
                total += row.size
                if total > _base.MAX_NODES:
                    raise fail(path, f"more than the limit of {_base.MAX_NODES:,} nodes")
                rows.append(row)
    except UnicodeDecodeError:
        raise fail(path, "not a UTF-8 text file") from None
    if not rows:
        raise fail(path, "the file holds no numbers")
    return np.vstack(rows)


def no_image_options(path: pathlib.Path, options: Options, what: str) -> None:
    """Refuse ``z_scale`` and ``size`` for a file that holds heights rather than an image."""
    _base.refuse_options(
        path,
        options,
        ("z_scale", "size"),
        f"{what} holds heights, not an image; z_scale and size are for heightmap images "
        "(.png, or a .tif without geo tags)",
    )


def _matrix_reader(load: Callable[[pathlib.Path], np.ndarray], what: str) -> Callable[..., Grid]:
    """A reader of a bare z matrix (``.npy``, ``.csv``) on nodes spaced by ``dx``/``dy``."""

    def read(path: pathlib.Path, options: Options) -> Grid:
        no_image_options(path, options, what)
        z = np.asarray(load(path), dtype=float)
        if z.ndim != 2:
            raise fail(path, f"`z` must be 2-D, got shape {z.shape}")
        step_x = 1.0 if options.dx is None else options.dx
        step_y = 1.0 if options.dy is None else options.dy
        return Grid(step_x * np.arange(z.shape[0], dtype=float), step_y * np.arange(z.shape[1], dtype=float), z)

    read.__doc__ = f"The grid of {what}: the z matrix on nodes spaced by dx/dy (default 1)."
    return read


read_npy = _matrix_reader(load_npy, "an .npy grid")
read_csv = _matrix_reader(load_csv, "a .csv grid")


# --------------------------------------------------------------------------- grids of 3-D points


def holds_points(path: str | os.PathLike) -> bool:
    """True when ``path`` is an ``.npz`` archive holding a grid of 3-D points: an array ``points``,
    unless the archive is scattered points (one ``(N, 3)`` array, see :func:`npz_kind`)."""
    path = pathlib.Path(path)
    if path.suffix.lower() != ".npz" or not path.is_file():
        return False
    try:
        return npz_kind(npz_headers(path)) == "points"
    except (ValueError, OSError):
        return False


def load_points(path: str | os.PathLike) -> np.ndarray:
    """The grid of 3-D points of an ``.npz`` archive holding exactly ``points``, shape ``(m+1, n+1, 3)``.

    ``points[i, j]`` is node ``(i, j)``; a closed direction repeats its first row (column)
    as the last.  Errors name the file and what is wrong with it.
    """
    path = _base.check_file(path)
    try:
        headers = npz_headers(path)
    except OSError as exc:
        raise fail(path, f"cannot be read ({exc.strerror or one_line(exc)})") from None
    if set(headers) != {"points"}:
        extra = sorted(set(headers) - {"points"})
        raise fail(
            path,
            "a point-grid .npz must hold exactly one array 'points' of shape (m+1, n+1, 3)"
            + (f"; unexpected {', '.join(map(repr, extra))}" if extra else ""),
        )
    header = npz_header(headers, "points")
    if npz_kind(headers) == "scattered":
        raise fail(
            path,
            f"`points` has shape {header.shape}: scattered points, not a grid of shape "
            "(m+1, n+1, 3); read them with load_scattered",
        )
    check_array_header(path, "points", header, 3, _base.MAX_NODES)
    shape = header.shape
    if shape[2] != 3 or shape[0] < 2 or shape[1] < 2:
        raise fail(path, f"`points` must have shape (m+1, n+1, 3) with m, n >= 1, got {shape}")
    points = np.asarray(load_npz_arrays(path, ("points",))["points"], dtype=float)
    if not np.all(np.isfinite(points)):
        i, j, c = np.argwhere(~np.isfinite(points))[0]
        raise fail(path, f"`points` must be finite; points[{i}, {j}, {c}] = {points[i, j, c]}")
    return points
