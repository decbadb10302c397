"""Small helpers shared across the CAD side: one wording for every module and the CLI.

* numbers — :func:`check_real`, :func:`check_positive`, :func:`check_tolerance`, :func:`check_count`;
* sampling — :func:`refined_axis`, the nodes with every interval cut into equal parts;
* output files — :func:`check_destination` (checked before any work is done),
  :func:`atomic_output` (a destination is either untouched or complete) and
  :func:`run_isolated` (a long native call, such as OCC's STEP writer, that a signal can interrupt);
* termination — :func:`handle_termination` (SIGTERM and SIGHUP unwind like Ctrl-C, so that every
  staged file is removed, and the process exits with ``128 + signum``).

Nothing here imports OCC, trimesh or matplotlib.
"""

from __future__ import annotations

import contextlib
import math
import operator
import os
import pathlib
import re
import signal
import socket
import sys
import tempfile
import time
import traceback
import warnings
from collections.abc import Callable, Iterator

import numpy as np

__all__ = ["MAX_BASE", "occ_shape", "check_real", "check_positive", "check_tolerance", "check_count", "refined_axis",
           "check_destination", "atomic_output", "run_isolated", "handle_termination", "Terminated",
           "remove_staged",
           "STALE_PART_SECONDS", "staged_name"]

PathLike = str | os.PathLike


# --------------------------------------------------------------------------- numbers

def _as_real(value, name: str) -> float:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise TypeError(f"`{name}` must be a real number, got {type(value).__name__} {value!r}")
    return float(value)


#: Largest base magnitude accepted (as trispline_core bounds coordinates): walls, volumes and meshes
#: of a solid stay finite.
MAX_BASE = 1e100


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


#: A staged ``.part`` file whose writer process is gone is removed by the next
#: write to the same destination once it is this many seconds old.
STALE_PART_SECONDS = 60.0

#: The ``.part`` files of this process that are being written (removed on termination).
_STAGED: set[pathlib.Path] = set()


def _host() -> str:
    return "".join(c if c.isalnum() or c == "-" else "-" for c in socket.gethostname())[:32] or "host"


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:                              # EPERM: it exists, as another user's process
        return True
    return True


def _remove_stale_parts(folder: pathlib.Path) -> None:
    """Remove the ``.<name>.<host>-<pid>.<random>.part`` files (and the CLI's staged
    ``….staged.<ext>`` outputs, :func:`staged_name`) in ``folder`` left by
    writers of this host that no longer run (killed by SIGKILL, e.g. out of memory)
    and older than :data:`STALE_PART_SECONDS`.  Files of other hosts and of live
    processes are kept; errors are ignored."""
    pattern = re.compile(rf"^\..+\.{re.escape(_host())}-(\d+)\.[^.]+\.(part|staged\.[A-Za-z0-9]+)$")
    now = time.time()
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return
    for entry in entries:
        match = pattern.match(entry.name)
        if match is None:
            continue
        pid = int(match.group(1))
        if pid == os.getpid() or _alive(pid):
            continue
        with contextlib.suppress(OSError):
            if now - entry.stat(follow_symlinks=False).st_mtime >= STALE_PART_SECONDS:
                os.unlink(entry.path)


def staged_name(final: pathlib.Path) -> pathlib.Path:
    """A hidden name beside ``final`` for an output staged until a command succeeds:
    ``.<name>.<host>-<pid>.<random>.staged<suffix>`` (the suffix kept for the writers;
    the next write into the folder removes it if its process was killed)."""
    return final.with_name(f".{final.name}.{_host()}-{os.getpid()}.{os.urandom(4).hex()}.staged{final.suffix}")


@contextlib.contextmanager
def atomic_output(path: PathLike) -> Iterator[pathlib.Path]:
    """Context manager yielding a temporary path that becomes ``path`` on success.

    The temporary, ``.<name>.<host>-<pid>.<random>.part``, lives in ``path``'s
    directory (so the final ``os.replace`` is atomic) and gets the permissions
    an ordinary new file would get.  If the block raises (KeyboardInterrupt and
    :class:`Terminated` included), the temporary is removed and ``path`` is left
    untouched.  A process killed outright (SIGKILL, out of memory) cannot clean
    up; its temporary is removed by a later write into the same directory once
    its process is gone and it is :data:`STALE_PART_SECONDS` old.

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
    _remove_stale_parts(path.parent)
    try:
        fd, name = tempfile.mkstemp(prefix=f".{path.name}.{_host()}-{os.getpid()}.", suffix=".part",
                                    dir=path.parent)
    except OSError as exc:
        raise OSError(exc.errno, f"cannot write in directory {str(path.parent)!r}: "
                      f"{exc.strerror}") from None
    tmp = pathlib.Path(name)
    _STAGED.add(tmp)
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
    finally:
        _STAGED.discard(tmp)


def remove_staged() -> None:
    """Remove every ``.part`` file this process is still writing (ignoring errors)."""
    for tmp in list(_STAGED):
        with contextlib.suppress(OSError):
            tmp.unlink()
        _STAGED.discard(tmp)


# --------------------------------------------------------------------------- termination

class Terminated(BaseException):
    """Raised in the main thread by :func:`handle_termination`'s handlers (SIGTERM, SIGHUP).

    A BaseException, like KeyboardInterrupt, so that ``except Exception`` does not
    swallow it and every cleanup on the way up runs.  ``status`` is ``128 + signum``.
    """

    def __init__(self, signum: int):
        self.signum = signum
        self.status = 128 + signum
        super().__init__(f"terminated by {signal.Signals(signum).name}")


#: Whether :func:`run_isolated` forks (set by :func:`handle_termination`).
_isolate = False


@contextlib.contextmanager
def handle_termination(signals: tuple[str, ...] = ("SIGTERM", "SIGHUP")) -> Iterator[None]:
    """Within the block, ``signals`` raise :class:`Terminated` in the main thread, and
    :func:`run_isolated` runs its long native calls in a child process so that a
    signal (Ctrl-C included) is acted on at once rather than after the call.

    The previous handlers are restored afterwards, and any staged ``.part`` file
    still registered is removed.  Outside the
    main thread this does nothing (Python can only install handlers there).
    """
    global _isolate
    import threading
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous: dict[int, object] = {}
    hit = []

    def handler(signum, frame):
        if hit:                                  # already unwinding: do not interrupt the cleanup
            return
        hit.append(signum)
        raise Terminated(signum)

    for name in signals:
        number = getattr(signal, name, None)
        if number is None:
            continue
        previous[number] = signal.signal(number, handler)
    isolate, _isolate = _isolate, True
    try:
        yield
    finally:
        remove_staged()                          # normally none are left: atomic_output unwinds
        _isolate = isolate
        for number, old in previous.items():
            signal.signal(number, old)


def _die_with_parent() -> None:
    """Linux: have the kernel SIGKILL this (child) process when its parent dies."""
    with contextlib.suppress(Exception):
        import ctypes
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGKILL)            # PR_SET_PDEATHSIG
        if os.getppid() == 1:
            os._exit(1)


def run_isolated(function: Callable[[], None]) -> None:
    """Call ``function()`` (one that only writes files), in a forked child process when
    inside :func:`handle_termination` on a POSIX system.

    OCC's writers hold the GIL for the whole write (seconds to minutes), so a
    Python signal handler, Ctrl-C's included, would only run once it returns.
    In a child, the parent waits in ``waitpid``, which a signal interrupts: on any
    exception the child is killed (SIGKILL) and reaped, then the exception goes on.
    The child dies with the parent (``PR_SET_PDEATHSIG``).  An exception in the
    child is re-raised in the parent as the same type if it is a ValueError or an
    OSError, else as RuntimeError, with the child's message.
    """
    if not _isolate or not hasattr(os, "fork"):
        function()
        return
    read, write = os.pipe()
    sys.stdout.flush()
    sys.stderr.flush()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)   # "multi-threaded, fork() may deadlock"
        pid = os.fork()
    if pid == 0:                                 # the child: write, report, never return
        status = 0
        try:
            os.close(read)
            for number in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
                signal.signal(number, signal.SIG_DFL)
            _die_with_parent()
            function()
        except BaseException as exc:
            status = 1
            kind = exc.__class__.__name__ if isinstance(exc, (ValueError, OSError)) else "RuntimeError"
            text = str(exc) or "".join(traceback.format_exception_only(type(exc), exc)).strip()
            with contextlib.suppress(BaseException):
                os.write(write, f"{kind}\n{text[:4000]}".encode(errors="replace"))
        finally:
            os._exit(status)
    os.close(write)
    try:
        _, status = os.waitpid(pid, 0)
    except BaseException:
        with contextlib.suppress(OSError):
            os.kill(pid, signal.SIGKILL)
        with contextlib.suppress(OSError):
            os.waitpid(pid, 0)
        os.close(read)
        raise
    with os.fdopen(read, "rb") as pipe:
        report = pipe.read().decode(errors="replace")
    if os.waitstatus_to_exitcode(status) == 0:
        return
    kind, _, text = report.partition("\n")
    if not report:
        raise RuntimeError(f"the writer process ended with status {os.waitstatus_to_exitcode(status)}")
    raise {"ValueError": ValueError, "OSError": OSError}.get(kind, RuntimeError)(text)


def occ_shape(obj, name: str = "obj", purpose: str = "to use"):
    """The OCC shape of a finished part, or None if ``obj`` is not one.

    A ``TopoDS_Shape``; an object wrapping one in ``.wrapped`` (CadQuery and build123d
    shapes: Solid, Compound, Part …); a CadQuery ``Workplane`` (the shapes on its stack);
    a build123d builder with a ``.part`` (``BuildPart``); a list or tuple of those
    (build123d ``ShapeList``).  Several shapes become one compound.  Used by the
    preview, ``cut_solid`` and ``check_solid``; ``name`` is the argument named in errors,
    ``purpose`` what the shape is for ("to draw").
    """
    try:
        from OCP.TopoDS import TopoDS_Shape
    except ImportError:                                      # no OpenCascade: no shapes
        return None
    if isinstance(obj, TopoDS_Shape):
        return obj
    if isinstance(getattr(obj, "wrapped", None), TopoDS_Shape):
        return obj.wrapped
    if callable(getattr(obj, "vals", None)) and callable(getattr(obj, "val", None)):
        items = obj.vals()                                   # cadquery Workplane
    elif isinstance(getattr(getattr(obj, "part", None), "wrapped", None), TopoDS_Shape):
        return obj.part.wrapped                              # build123d BuildPart
    elif isinstance(obj, (list, tuple)) and obj:
        items = list(obj)
    else:
        return None
    shapes = [occ_shape(item, name, purpose) for item in items]
    shapes = [shape for shape in shapes if shape is not None]
    if not shapes:
        raise ValueError(f"`{name}`: the {type(obj).__name__} holds no shape {purpose} "
                         f"({len(items)} objects, none of them a solid, face or other OCC shape)")
    if len(shapes) == 1:
        return shapes[0]
    from OCP.BRep import BRep_Builder
    from OCP.TopoDS import TopoDS_Compound
    compound, builder = TopoDS_Compound(), BRep_Builder()
    builder.MakeCompound(compound)
    for shape in shapes:
        builder.Add(compound, shape)
    return compound
