"""Signals and long native calls: a command stops at once on Ctrl-C, SIGTERM or SIGHUP.

* :func:`handle_termination` — within the block SIGTERM and SIGHUP raise
  :class:`Terminated` (a BaseException, like KeyboardInterrupt), so every staged
  file is removed on the way up and the process exits with ``128 + signum``;
* :func:`run_isolated` — a long native call that holds the GIL (OCC's STEP
  writer) runs in a forked child inside that block, so that a signal is acted on
  at once rather than after the call.

Nothing here imports OCC, trimesh or matplotlib.
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import traceback
import warnings
from collections.abc import Callable, Iterator

from .outputs import remove_staged

__all__ = ["Terminated", "handle_termination", "run_isolated"]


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
        if hit:  # already unwinding: do not interrupt the cleanup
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
        remove_staged()  # normally none are left: atomic_output unwinds
        _isolate = isolate
        for number, old in previous.items():
            signal.signal(number, old)


def _die_with_parent() -> None:
    """Linux: have the kernel SIGKILL this (child) process when its parent dies."""
    with contextlib.suppress(Exception):
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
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
        warnings.simplefilter("ignore", DeprecationWarning)  # "multi-threaded, fork() may deadlock"
        pid = os.fork()
    if pid == 0:  # the child: write, report, never return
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
