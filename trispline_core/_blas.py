"""One BLAS thread while a fit runs (threadpoolctl).

The fits hand BLAS only vectors and skinny matrices: the dot products of every
conjugate-gradient step (one entry per node), the QR factorisation of the
N × 6 quadratics, least-squares fits of a few columns, SuperLU's dense kernels
on small supernodes.  OpenBLAS splits such calls over its threads, which gains
nothing at these sizes, and after each call those threads keep spinning for a
while on the other cores, the cores where numba's parallel kernels and SuperLU
run.  :func:`one_blas_thread` therefore runs each public fitting function with
one BLAS thread and gives the caller's setting back when it returns; numba's
threads (and OpenMP's) are left as they are.  docs/measurements.md ("Smoothing
on even grids") has the times with and without it.

The limit is process-wide (BLAS libraries have no per-thread setting): a fit
running in one thread limits BLAS calls another thread makes meanwhile, and the
first fit to return gives the setting back while a second may still be running.
Either costs time, never correctness.
"""

from __future__ import annotations

import functools
import threading

from threadpoolctl import ThreadpoolController

__all__ = ["one_blas_thread"]

_controller: ThreadpoolController | None = None
_lock = threading.Lock()


def _get_controller() -> ThreadpoolController:
    """The BLAS libraries loaded in this process, found once (numpy's and scipy's, each their own)."""
    global _controller
    if _controller is None:
        with _lock:
            if _controller is None:
                _controller = ThreadpoolController()
    return _controller


def one_blas_thread(func):
    """``func`` run with BLAS limited to one thread (see the module docstring)."""

    @functools.wraps(func)
    def run(*args, **kwargs):
        with _get_controller().limit(limits=1, user_api="blas"):
            return func(*args, **kwargs)

    return run
