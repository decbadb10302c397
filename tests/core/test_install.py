"""A shared, read-only install: an unprivileged user with no home folder imports and evaluates.

numba's ``cache=True`` raises ``cannot cache function ...: no locator available`` when neither
the package's ``__pycache__`` nor the user's cache folder is writable; trispline_core/compiled.py
points numba at a private temporary folder, and compiles uncached (one note) when there is none.
The test installs the package non-editable into a folder nobody may write and runs as ``nobody``.
"""

from __future__ import annotations

import os
import pathlib
import pwd
import shutil
import stat
import subprocess
import sys
import sysconfig
import tempfile

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
CODE = (
    "import trispline_core, numpy as np\n"
    "s = trispline_core.TriSpline(np.arange(4.), np.arange(5.), np.ones((4, 5)))\n"
    "print(float(s(1.5, 2.5)))\n"
)
NOTE = "RuntimeWarning: trispline: no writable folder"


def _as_nobody(python, env, code=CODE):
    # su resets nothing we rely on: env is passed explicitly through `env -i`
    assignments = " ".join(f"{k}={v}" for k, v in env.items())
    cmd = f"cd / && env -i {assignments} {python} -c '{code}'"
    return subprocess.run(["su", "nobody", "-s", "/bin/sh", "-c", cmd], capture_output=True, text=True, timeout=300)


def _interpreter_for_nobody(site):
    """An interpreter of this Python version that ``nobody`` can run with ``site`` on its path."""
    version = f"{sys.version_info.major}.{sys.version_info.minor}"
    candidates = [
        sys.executable,
        getattr(sys, "_base_executable", ""),
        os.path.realpath(sys.executable),
        shutil.which(f"python{version}") or "",
        f"/usr/bin/python{version}",
        f"/usr/local/bin/python{version}",
    ]
    for python in dict.fromkeys(c for c in candidates if c):
        out = _as_nobody(python, {"PYTHONPATH": site}, "import sys, numpy, numba, scipy; print(sys.version_info[:2])")
        if out.returncode == 0 and out.stdout.strip() == str(sys.version_info[:2]):
            return python
    return None


@pytest.fixture(scope="module")
def readonly_install():
    if not hasattr(os, "geteuid") or os.geteuid() != 0:
        pytest.skip("needs root to run as the user `nobody` (CI runs as root)")
    if shutil.which("su") is None:
        pytest.skip("`su` is not available")
    try:
        nobody = pwd.getpwnam("nobody").pw_uid
    except KeyError:
        pytest.skip("no user `nobody`")
    base = pathlib.Path(tempfile.mkdtemp(prefix="trispline-ro-"))
    try:
        base.chmod(0o755)
        target = base / "site"
        built = subprocess.run(
            [sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--target", str(target), str(ROOT)],
            capture_output=True,
            timeout=300,
        )
        if built.returncode != 0:  # no build backend at hand (offline): the same files
            shutil.rmtree(target, ignore_errors=True)
            shutil.copytree(
                ROOT / "trispline_core", target / "trispline_core", ignore=shutil.ignore_patterns("__pycache__")
            )
        assert not list((target / "trispline_core").rglob("*.nbi")), "the install carries a numba cache"
        for path in [target, *target.rglob("*")]:  # read-only for everybody, root's own files
            mode = path.lstat().st_mode
            if not stat.S_ISLNK(mode):
                path.chmod(mode & ~0o222 | 0o444 | (0o111 if stat.S_ISDIR(mode) else 0))
        site = f"{target}:{sysconfig.get_paths()['purelib']}"
        python = _interpreter_for_nobody(site)
        if python is None:
            pytest.skip("no interpreter of this version that `nobody` can run with this environment's packages")
        yield python, site, base, nobody
    finally:
        for path in [base, *base.rglob("*")]:
            if not path.is_symlink():
                path.chmod(0o755)
        shutil.rmtree(base, ignore_errors=True)


def _shared_tmp(base, name):
    tmp = base / name
    tmp.mkdir()
    tmp.chmod(0o1777)
    return tmp


@pytest.mark.slow
def test_readonly_install_without_home_caches_in_a_private_temporary_folder(readonly_install):
    python, site, base, nobody = readonly_install
    tmp = _shared_tmp(base, "tmp")
    env = {"HOME": "/nonexistent", "PYTHONPATH": site, "TMPDIR": str(tmp), "PATH": "/usr/bin:/bin"}
    for _ in range(2):  # the second run loads what the first cached
        out = _as_nobody(python, env)
        assert out.returncode == 0, out.stderr[-2000:]
        assert float(out.stdout.strip()) == 1.0
        assert NOTE not in out.stderr
    cache = tmp / f"trispline-numba-{nobody}"
    assert cache.is_dir() and cache.stat().st_uid == nobody
    assert stat.S_IMODE(cache.stat().st_mode) == 0o700
    assert any(p.suffix == ".nbi" for p in cache.rglob("*")), "nothing was cached"


@pytest.mark.slow
def test_readonly_install_with_no_writable_cache_folder_compiles_uncached_with_one_note(readonly_install):
    python, site, base, nobody = readonly_install
    env = {"HOME": "/nonexistent", "PYTHONPATH": site, "NUMBA_CACHE_DIR": "/nonexistent/cache", "PATH": "/usr/bin:/bin"}
    out = _as_nobody(python, env)
    assert out.returncode == 0, out.stderr[-2000:]
    assert float(out.stdout.strip()) == 1.0
    assert out.stderr.count(NOTE) == 1


@pytest.mark.slow
def test_readonly_install_refuses_a_cache_folder_planted_by_another_user(readonly_install):
    python, site, base, nobody = readonly_install
    tmp = _shared_tmp(base, "planted")
    planted = tmp / f"trispline-numba-{nobody}"
    planted.mkdir(mode=0o777)  # root's, writable by all: must not be used
    planted.chmod(0o777)
    env = {"HOME": "/nonexistent", "PYTHONPATH": site, "TMPDIR": str(tmp), "PATH": "/usr/bin:/bin"}
    out = _as_nobody(python, env)
    assert out.returncode == 0, out.stderr[-2000:]
    assert float(out.stdout.strip()) == 1.0
    assert out.stderr.count(NOTE) == 1
    assert not any(planted.iterdir())
