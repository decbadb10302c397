"""numba's ``njit`` with this project's cache policy, applied to this project's kernels only.

Every compiled kernel of the core (and of the CAD plugin's STEP compaction) is decorated
with :func:`njit` from here instead of ``numba.njit``. It compiles as numba does and
caches on disk like ``cache=True``, with two differences that matter for a shared,
read-only install:

1. When numba's own cache folders are all unusable (the package's ``__pycache__``, the
   folder ``NUMBA_CACHE_DIR`` names, the user's cache folder), the kernel is cached in a
   private temporary folder ``<tmp>/trispline-numba-<uid>``, mode 0700, owned by this user;
   a folder of that name that another user planted, or that others may write, is refused
   (numba's cache index is a pickle).
2. When no folder is usable at all (or ``NUMBA_CACHE_DIR`` names one that is not), the
   kernel compiles uncached and one ``RuntimeWarning`` per process says so, where
   ``numba.njit(cache=True)`` raises ``RuntimeError: cannot cache function ...: no locator
   available``.

Nothing of numba is patched, no environment variable is set, and no other library's
functions see any of this: the policy lives in the cache object given to each of this
project's dispatchers (the same ``FunctionCache`` numba's ``cache=True`` gives them, or one
whose locator points at the private folder). tests/core/test_compiled.py fails if numba
changes the names this relies on.
"""

from __future__ import annotations

import os
import stat
import tempfile
import warnings

import numba
from numba.core import caching

__all__ = ["njit", "private_cache_folder"]

_NOTE_SHOWN = False


def _writable(path):
    """Can this process create ``path`` (if missing) and write a file in it?"""
    try:
        os.makedirs(path, mode=0o700, exist_ok=True)
        tempfile.TemporaryFile(dir=path).close()
        return True
    except OSError:
        return False


def _private(path):
    """``path`` exists (or is created), is ours, is no symlink and nobody else may write it."""
    try:
        os.makedirs(path, mode=0o700, exist_ok=True)
        st = os.lstat(path)
    except OSError:
        return False
    return (
        stat.S_ISDIR(st.st_mode)
        and st.st_uid == os.getuid()
        and not st.st_mode & (stat.S_IWGRP | stat.S_IWOTH)
        and _writable(path)
    )


def private_cache_folder():
    """The private temporary folder kernels are cached in when numba's own folders are unusable.

    Returns
    -------
    str or None
        ``<tmp>/trispline-numba-<uid>`` when it is (or can be made) this user's own folder
        that nobody else may write; ``None`` when it cannot, when the platform has no user
        ids, or when ``NUMBA_CACHE_DIR`` is set (the user chose the folder; numba's answer
        stands).
    """
    if os.environ.get("NUMBA_CACHE_DIR"):
        return None
    try:
        folder = os.path.join(tempfile.gettempdir(), f"trispline-numba-{os.getuid()}")
    except (OSError, AttributeError):  # no usable temporary folder; no getuid (Windows)
        return None
    return folder if _private(folder) else None


class _PrivateFolderLocator(caching.UserProvidedCacheLocator):
    """numba's locator for a user-given folder, pointed at :func:`private_cache_folder`."""

    #: None until first needed, then the private folder, or "" when there is none.
    folder: str | None = None

    def __init__(self, py_func, py_file):
        super().__init__(py_func, py_file)
        self._cache_path = os.path.join(_PrivateFolderLocator.folder, self.get_suitable_cache_subpath(py_file))

    @classmethod
    def from_function(cls, py_func, py_file):
        if not cls.folder:
            return None
        # skip UserProvidedCacheLocator's test of NUMBA_CACHE_DIR; keep the source-file checks
        return super(caching.UserProvidedCacheLocator, cls).from_function(py_func, py_file)


class _PrivateFolderImpl(caching.CompileResultCacheImpl):
    _locator_classes = [_PrivateFolderLocator]


class _PrivateFolderCache(caching.FunctionCache):
    _impl_class = _PrivateFolderImpl


def _no_locator(exc):
    return isinstance(exc, RuntimeError) and "no locator" in str(exc)


def _enable_cache(dispatcher):
    """Give ``dispatcher`` numba's own cache, else one in the private folder, else none (one note)."""
    try:
        dispatcher.enable_caching()  # numba's own: what numba.njit(cache=True) does
        return
    except RuntimeError as exc:
        if not _no_locator(exc):
            raise
    if _PrivateFolderLocator.folder is None:
        _PrivateFolderLocator.folder = private_cache_folder() or ""
    if _PrivateFolderLocator.folder:
        try:
            dispatcher._cache = _PrivateFolderCache(dispatcher.py_func)
            return
        except RuntimeError as exc:
            if not _no_locator(exc):
                raise
    global _NOTE_SHOWN
    if not _NOTE_SHOWN:
        _NOTE_SHOWN = True
        warnings.warn(
            "trispline: no writable folder for numba's cache (set NUMBA_CACHE_DIR to one); "
            "the kernels are compiled afresh in this process",
            RuntimeWarning,
            stacklevel=3,
        )


def njit(*args, cache=True, **options):
    """``numba.njit`` with this project's cache policy (see the module's docstring).

    Parameters
    ----------
    *args
        The function, when used as ``@njit`` without parentheses.
    cache : bool, default True
        Cache the compiled code on disk, in the first usable folder.
    **options
        Passed to ``numba.njit`` (``nogil``, ``parallel``, ``inline``, ``error_model``, ...).

    Returns
    -------
    numba dispatcher, or a decorator that makes one
    """

    def decorate(func):
        dispatcher = numba.njit(**options)(func)
        if cache:
            _enable_cache(dispatcher)
        return dispatcher

    if args:
        if len(args) != 1 or not callable(args[0]):
            raise TypeError("njit takes the function, or keyword options only (no signatures here)")
        return decorate(args[0])
    return decorate
