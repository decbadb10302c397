"""Small helpers shared across the CAD side: one wording for every module and the CLI.

* numbers — :func:`check_real`, :func:`check_positive`, :func:`check_tolerance`, :func:`check_count`;
* sampling — :func:`refined_axis`, the nodes with every interval cut into equal parts;
* output files — :func:`check_destination` (checked before any work is done) and
  :func:`atomic_output` (a destination is either untouched or complete).

Nothing here imports OCC, trimesh or matplotlib.
"""

from __future__ import annotations

import contextlib
import math
import operator
import os
import pathlib
import tempfile
from collections.abc import Iterator

import numpy as np

__all__ = ["check_real", "check_positive", "check_tolerance", "check_count", "refined_axis",
           "check_destination", "atomic_output"]

PathLike = str | os.PathLike


# --------------------------------------------------------------------------- numbers

def _as_real(value, name: str) -> float:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise TypeError(f"`{name}` must be a real number, got {type(value).__name__} {value!r}")
    return float(value)


def check_real(value, name: str) -> float:
    """``value`` as a finite float; TypeError if it is not a real number (bools are not)."""
    value = _as_real(value, name)
    if not math.isfinite(value):
        raise ValueError(f"`{name}` must be finite, got {value!r}")
    return value


def check_positive(value, name: str) -> float:
    """``value`` as a positive finite float."""
    value = _as_real(value, name)
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"`{name}` must be a positive finite number, got {value!r}")
    return value


def check_tolerance(tolerance) -> float:
    """``tolerance`` as a positive finite float."""
    return check_positive(tolerance, "tolerance")


def check_count(value, name: str) -> int:
    """``value`` as an int ``>= 1``; TypeError if it is not an integer (bools are not)."""
    if isinstance(value, bool):
        raise TypeError(f"`{name}` must be an integer >= 1, got {value!r}")
    try:
        number = operator.index(value)
    except TypeError:
        raise TypeError(f"`{name}` must be an integer >= 1, got {value!r}") from None
    if number < 1:
        raise ValueError(f"`{name}` must be an integer >= 1, got {number}")
    return number


# --------------------------------------------------------------------------- sampling

def refined_axis(nodes: np.ndarray, samples: int) -> np.ndarray:
    """The nodes with every interval cut into ``samples`` equal sub-intervals.

    Parameters
    ----------
    nodes : (p+1,) ndarray
        Strictly increasing nodes.
    samples : int
        Sub-intervals per interval, ``>= 1``.

    Returns
    -------
    (p * samples + 1,) ndarray
        Contains every node exactly (``out[::samples] == nodes``).

    Examples
    --------
    >>> refined_axis(np.array([0.0, 1.0, 3.0]), 2).tolist()
    [0.0, 0.5, 1.0, 2.0, 3.0]
    """
    nodes = np.asarray(nodes, dtype=float)
    samples = check_count(samples, "samples")
    steps = np.diff(nodes)
    fractions = np.arange(samples) / samples
    inner = nodes[:-1, None] + steps[:, None] * fractions[None, :]
    return np.concatenate([inner.ravel(), nodes[-1:]])


# --------------------------------------------------------------------------- output files

def check_destination(path: PathLike, formats: tuple[str, ...] | None = None) -> tuple[pathlib.Path, str]:
    """Validate an output path before any work is done; return it and its lower-case extension.

    Parameters
    ----------
    path : str or os.PathLike
        The file to be written.
    formats : tuple of str, optional
        Allowed extensions, lower case, with the dot (default: any).

    Raises
    ------
    ValueError
        The extension is not in ``formats`` (the message lists them), ``path`` is
        a directory, or its directory does not exist.
    OSError
        The directory is not writable (as far as ``os.access`` can tell).
    """
    if not isinstance(path, (str, os.PathLike)):
        raise TypeError(f"`path` must be a str or os.PathLike, got {type(path).__name__}")
    path = pathlib.Path(os.fspath(path))
    if path.is_dir():
        raise ValueError(f"output path {str(path)!r} is a directory; give a file name")
    suffix = path.suffix.lower()
    if formats is not None and suffix not in formats:
        raise ValueError(f"unknown output extension {path.suffix!r} of {str(path)!r}; "
                         "choose one of " + ", ".join(formats))
    parent = path.parent
    if not parent.exists():
        raise ValueError(f"output directory {str(parent)!r} does not exist")
    if not parent.is_dir():
        raise ValueError(f"output directory {str(parent)!r} is not a directory")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise PermissionError(f"output directory {str(parent)!r} is not writable")
    return path, suffix


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


@contextlib.contextmanager
def atomic_output(path: PathLike) -> Iterator[pathlib.Path]:
    """Context manager yielding a temporary path that becomes ``path`` on success.

    The temporary lives in ``path``'s directory (so the final ``os.replace`` is
    atomic) and gets the permissions an ordinary new file would get.  If the
    block raises, the temporary is removed and ``path`` is left untouched.

    Parameters
    ----------
    path : str or os.PathLike
        The destination file.

    Raises
    ------
    ValueError
        If ``path`` is a directory or its directory does not exist.
    OSError
        If the directory is not writable.
    """
    path, _ = check_destination(path)
    try:
        fd, name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".part", dir=path.parent)
    except OSError as exc:
        raise OSError(exc.errno, f"cannot write in directory {str(path.parent)!r}: "
                      f"{exc.strerror}") from None
    tmp = pathlib.Path(name)
    try:
        os.fchmod(fd, 0o666 & ~_umask())
        os.close(fd)
        yield tmp
        if not tmp.exists() or tmp.stat().st_size == 0:
            raise OSError(f"nothing was written for {str(path)!r}")
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise
