"""Reading input grids from files: :func:`load_grid`.

Three formats, chosen by extension:

* ``.npz`` — exactly three arrays ``x`` (1-D), ``y`` (1-D) and ``z`` (2-D,
  ``z[i, j] = f(x[i], y[j])``);
* ``.npy`` — ``z`` only; the nodes are ``x = dx · (0, 1, …)``, ``y = dy · (0, 1, …)``
  (unit spacing unless ``dx``/``dy`` are given);
* ``.csv`` — a comma-separated z matrix: row ``r`` holds ``z[r, :]``, that is,
  ROWS RUN ALONG x and columns along y; spacing as for ``.npy``.

Files are never unpickled (``allow_pickle=False``), and the declared shapes of
``.npy``/``.npz`` arrays are checked before any data is read: grids of more
than :data:`MAX_NODES` nodes are refused.  Every problem is a ValueError whose
one-line message names the file and what is wrong with it.
"""

from __future__ import annotations

import math
import os
import pathlib
import zipfile

import numpy as np

from ._common import check_positive

__all__ = ["load_grid", "MAX_NODES", "GRID_FORMATS"]

#: The largest grid accepted, in nodes (``(m+1)(n+1)``): 160 MB of float64.
MAX_NODES = 20_000_000
#: Extensions :func:`load_grid` reads.
GRID_FORMATS = (".npz", ".npy", ".csv")

_NPZ_KEYS = ("x", "y", "z")


def _fail(path: pathlib.Path, problem: str) -> ValueError:
    return ValueError(f"{str(path)!r}: {problem}")


def _check_spacing(value, name: str) -> float:
    return 1.0 if value is None else check_positive(value, name)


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


def _check_grid(path: pathlib.Path, x: np.ndarray, y: np.ndarray, z: np.ndarray) -> None:
    """The core's own checks of a grid (one rule set for the API and the CLI), naming the file."""
    try:
        from trispline_core import check_axis, check_values  # (numba: only once a grid is read)
        x = check_axis(x, "x")
        y = check_axis(y, "y")
        check_values(z, "z", (x.size, y.size))
    except (ValueError, TypeError) as exc:
        raise _fail(path, str(exc)) from None


def load_grid(path: str | os.PathLike, *, dx: float | None = None,
              dy: float | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Read the nodes and data of a grid from an ``.npz``, ``.npy`` or ``.csv`` file.

    Parameters
    ----------
    path : str or os.PathLike
        The file; its extension picks the format (see the module docstring).
    dx, dy : float, optional
        Node spacing along x and y for ``.npy`` and ``.csv`` files (default 1);
        an ``.npz`` file carries its own nodes, and giving them is an error.

    Returns
    -------
    x : (m+1,) ndarray
    y : (n+1,) ndarray
    z : (m+1, n+1) ndarray
        float64, ``z[i, j] = f(x[i], y[j])``; the axes strictly increasing and
        everything finite.

    Raises
    ------
    ValueError
        Missing file, a directory, unknown extension, corrupt or truncated
        data, object or non-numeric arrays, missing or extra ``.npz`` arrays,
        text cells or ragged rows in a CSV, wrong shapes, NaN/inf, non-increasing
        axes, more than :data:`MAX_NODES` nodes, bad ``dx``/``dy``.  The message
        is one line naming the file.

    Examples
    --------
    >>> import numpy as np, tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "z.csv"
    >>> _ = p.write_text("0, 1, 2\\n3, 4, 5\\n")
    >>> x, y, z = load_grid(p, dy=0.5)
    >>> x.tolist(), y.tolist(), float(z[1, 0])
    ([0.0, 1.0], [0.0, 0.5, 1.0], 3.0)
    """
    path = pathlib.Path(os.fspath(path))
    step_x = _check_spacing(dx, "dx")
    step_y = _check_spacing(dy, "dy")
    if not path.exists():
        raise _fail(path, "no such file")
    if path.is_dir():
        raise _fail(path, "is a directory, not a grid file")
    suffix = path.suffix.lower()
    if suffix not in GRID_FORMATS:
        raise _fail(path, f"unknown grid extension {path.suffix!r}; choose one of "
                          + ", ".join(GRID_FORMATS))
    try:
        if suffix == ".npz":
            if dx is not None or dy is not None:
                raise _fail(path, "an .npz grid carries its own x and y; do not give dx/dy")
            arrays = _load_npz(path)
            x, y, z = (np.asarray(arrays[k], dtype=float) for k in _NPZ_KEYS)
        else:
            z = _load_npy(path) if suffix == ".npy" else _load_csv(path)
            z = np.asarray(z, dtype=float)
            if z.ndim != 2:
                raise _fail(path, f"`z` must be 2-D, got shape {z.shape}")
            x = step_x * np.arange(z.shape[0], dtype=float)
            y = step_y * np.arange(z.shape[1], dtype=float)
    except OSError as exc:
        raise _fail(path, f"cannot be read ({exc.strerror or _one_line(exc)})") from None
    _check_grid(path, x, y, z)
    return x, y, np.ascontiguousarray(z)
