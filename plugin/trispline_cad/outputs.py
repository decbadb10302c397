"""Output files: checked before any work is done, written atomically, staged until a command succeeds.

* :func:`check_destination` — the path and its extension, checked first;
* :func:`atomic_output` — a destination is either untouched or complete (a hidden
  ``.part`` file renamed in place); :func:`remove_staged` removes this process's
  unfinished ones (on termination);
* :func:`staged_name` — a hidden name beside an output that a command publishes
  only once all of its outputs are written.

A ``.part`` or staged file left by a killed writer (SIGKILL, out of memory) is
removed by a later write into the same folder once it is :data:`STALE_PART_SECONDS`
old.  Nothing here imports OCC, trimesh or matplotlib.
"""

from __future__ import annotations

import contextlib
import os
import pathlib
import re
import socket
import tempfile
import time
from collections.abc import Iterator

__all__ = ["PathLike", "check_destination", "atomic_output", "remove_staged", "STALE_PART_SECONDS", "staged_name"]

PathLike = str | os.PathLike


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
        raise ValueError(
            f"unknown output extension {path.suffix!r} of {str(path)!r}; choose one of " + ", ".join(formats)
        )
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
    except OSError:  # EPERM: it exists, as another user's process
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
        fd, name = tempfile.mkstemp(prefix=f".{path.name}.{_host()}-{os.getpid()}.", suffix=".part", dir=path.parent)
    except OSError as exc:
        raise OSError(exc.errno, f"cannot write in directory {str(path.parent)!r}: {exc.strerror}") from None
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
