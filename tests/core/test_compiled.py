"""trispline_core/compiled.py: this project's kernels cache by its policy, and nothing else of numba changes.

The read-only install as another user is tests/core/test_install.py (needs root); these
tests drive the same three branches in this process by taking numba's own locators away.
"""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
import warnings

import numpy as np
import pytest
from numba.core import caching

from trispline_core import compiled


def _module_in(folder, name):
    """A module with one kernel decorated by compiled.njit, from a real file (numba's locators need one)."""
    path = folder / f"{name}.py"
    path.write_text(
        "from trispline_core.compiled import njit\n\n@njit(nogil=True)\ndef twice(a):\n    return 2.0 * a\n"
    )
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture
def no_numba_locator(monkeypatch):
    """numba's own locators all refuse (as on a read-only install without a home folder)."""
    monkeypatch.setattr(caching.CacheImpl, "_locator_classes", [])
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    monkeypatch.setattr(compiled, "_NOTE_SHOWN", False)


def test_importing_the_packages_patches_nothing_of_numba_and_sets_no_environment():
    code = (
        "import os, numba.core.dispatcher as d, numba.core.caching as c\n"
        "before = (d.Dispatcher.enable_caching, c.CacheImpl._locator_classes[:], c.FunctionCache._impl_class)\n"
        "import trispline_core, trispline_cad.stepfiles\n"
        "after = (d.Dispatcher.enable_caching, c.CacheImpl._locator_classes[:], c.FunctionCache._impl_class)\n"
        "print(before == after, 'NUMBA_CACHE_DIR' in os.environ)\n"
    )
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.split() == ["True", "False"]


def test_kernels_of_the_package_use_numbas_own_cache_when_it_has_a_folder():
    from trispline_core.scheme import recursion

    kernels = [v for v in vars(recursion).values() if hasattr(v, "py_func") and hasattr(v, "_cache")]
    assert kernels
    for kernel in kernels:
        assert type(kernel._cache) is caching.FunctionCache  # what numba.njit(cache=True) gives


def test_without_numbas_folders_kernels_cache_in_the_private_folder(tmp_path, monkeypatch, no_numba_locator):
    folder = tmp_path / "private"
    folder.mkdir(mode=0o700)
    monkeypatch.setattr(compiled._PrivateFolderLocator, "folder", str(folder))
    first = _module_in(tmp_path, "kernel_a")
    assert type(first.twice._cache) is compiled._PrivateFolderCache
    assert first.twice(np.float64(1.5)) == 3.0
    assert any(p.suffix == ".nbi" for p in folder.rglob("*")), "nothing was cached in the private folder"
    again = _module_in(tmp_path, "kernel_a")  # a new dispatcher for the same source loads the cached code
    assert again.twice(np.float64(2.0)) == 4.0
    assert again.twice.stats.cache_hits, "the second dispatcher compiled afresh instead of loading the cache"


def test_without_any_folder_kernels_compile_uncached_with_one_note(tmp_path, monkeypatch, no_numba_locator):
    monkeypatch.setattr(compiled._PrivateFolderLocator, "folder", "")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        first = _module_in(tmp_path, "kernel_b")
        second = _module_in(tmp_path, "kernel_c")
    assert first.twice(np.float64(1.0)) == 2.0 and second.twice(np.float64(3.0)) == 6.0
    notes = [w for w in caught if "no writable folder for numba's cache" in str(w.message)]
    assert len(notes) == 1 and notes[0].category is RuntimeWarning


def test_other_errors_of_numbas_cache_are_not_swallowed(tmp_path, monkeypatch):
    def broken(self, py_func):
        raise RuntimeError("a fault inside numba's cache set-up")

    monkeypatch.setattr(caching.FunctionCache, "__init__", broken)
    with pytest.raises(RuntimeError, match="a fault inside"):
        _module_in(tmp_path, "kernel_d")


def test_private_folder_is_refused_when_others_may_write_it(tmp_path, monkeypatch):
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    monkeypatch.setattr(compiled.tempfile, "gettempdir", lambda: str(tmp_path))
    planted = tmp_path / f"trispline-numba-{os.getuid()}"
    planted.mkdir()
    planted.chmod(0o777)
    assert compiled.private_cache_folder() is None
    planted.chmod(0o700)
    assert compiled.private_cache_folder() == str(planted)
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "chosen"))
    assert compiled.private_cache_folder() is None  # the user chose; numba's answer stands


def test_njit_refuses_signatures():
    with pytest.raises(TypeError, match="keyword options only"):
        compiled.njit("f8(f8)")
