"""trispline_core — the C¹ triangular spline of Li & Wang (2001), numpy/scipy/numba only.

>>> from trispline_core import interpolate, smooth
>>> s, report = interpolate(x, y, z)          # doctest: +SKIP
>>> s, report = smooth(x, y, z)               # doctest: +SKIP
>>> s(0.5, 0.25, nu=(1, 0))                   # doctest: +SKIP

Fitting functions return the evaluator :class:`TriSpline` and a :class:`FitReport`;
``TriSpline(x, y, z, sx, sy, sxy)`` evaluates given node parameters, and
``TriSpline(x, y, z)`` is shorthand for ``interpolate(x, y, z)[0]``.

Where to read what (the folders carry the architecture; modules inside a folder
are its API, and nothing private is imported across folders):

* ``__init__.py``             — the public API (this list)
* ``_validation.py``          — input checks (public as :func:`check_axis`, :func:`check_values`)
* ``errors.py``               — :class:`FitError` and its kinds (what the solvers' fallbacks catch),
  :class:`RecursionRingingWarning`

``scheme/`` — the paper:

* ``scheme/basis.py``         — the ten basis functions φ1 … φ10
* ``scheme/patches.py``       — the two cubic patches and their exact polynomial forms
* ``scheme/recursion.py``     — the paper's recursion (the theorem), compiled and as a plain loop
* ``scheme/boundary.py``      — the recursion's boundary data: given, exact, or estimated
* ``scheme/ringing.py``       — how far the surface leaves the data range; the ringing warning

``evaluator/`` — the spline object:

* ``evaluator/spline.py``     — :class:`TriSpline`: node parameters, evaluation, exact polynomials
* ``evaluator/kernels.py``    — compiled evaluation loops
* ``evaluator/geometry.py``   — what CAD needs without OCC: control points, exact volumes, sampling

``fitting/`` — beyond the paper: the global method (energy minimisation over the C¹ space):

* ``fitting/functions.py``        — the fitting functions: :func:`interpolate`, :func:`smooth`, :func:`fit`
* ``fitting/problem.py``          — the options of a fit, validated once (:class:`Problem`)
* ``fitting/solvers.py``          — which solver for which fit: the decision table, limits, fallbacks
* ``fitting/report.py``           — :class:`FitReport`, what a fit did
* ``fitting/knots.py``            — the spline grid: given, refined, or chosen for a tolerance
* ``fitting/data_term.py``        — the data's normal equations on a spline grid, summed over points
* ``fitting/least_squares.py``    — least squares plus λ·energy on evenly spaced knots; GCV
* ``fitting/uneven_knots.py``     — the same on unevenly spaced knots (direct KKT solve)
* ``fitting/scattered.py``        — scattered points: :func:`smooth_scattered`, :func:`approximate_scattered`
* ``fitting/energy.py``           — the energy and C¹ conditions as sparse maps, shared helpers
* ``fitting/direct.py``           — the direct solve: one KKT factorisation (SuperLU)
* ``fitting/ordering.py``         — nested-dissection order of the KKT system
* ``fitting/gcv.py``              — λ by generalised cross-validation (``smoothing='auto'``)
* ``fitting/seeds.py``            — where the null-space march starts; slopes as seeds
* ``fitting/march.py``            — the null-space march and its adjoint (compiled)
* ``fitting/energy_kernels.py``   — the energy product ``H p`` (compiled)
* ``fitting/gram.py``             — the preconditioner's Gram product (compiled)
* ``fitting/cg.py``               — the conjugate-gradient solver (:class:`SolverInfo`)
* ``fitting/local_basis.py``      — a locally supported basis of the C¹ space on uniform grids
* ``fitting/smoothing_operator.py`` — the smoothing operator on it: exact, and as a stencil table
* ``fitting/smoothing.py``        — smoothing at any size: preconditioned CG, GCV, weights and voids
* ``fitting/parameters.py``       — :func:`grid_parameters`: ``(u, v)`` of a grid of 3-D points

Vector values (``z`` of shape ``(m+1, n+1, d)``, e.g. the x, y, z of a grid of points
over parameters from :func:`grid_parameters`) are fitted per component by the same
operator, and ``periodic=`` closes directions (the global method and smoothing).
"""

import os as _os


def _writable(path):
    """Can this process create ``path`` (if missing) and write a file in it?"""
    import tempfile

    try:
        _os.makedirs(path, mode=0o700, exist_ok=True)
        tempfile.TemporaryFile(dir=path).close()
        return True
    except OSError:
        return False


def _private_dir(path):
    """``path`` exists (or is created), is ours, is no symlink and nobody else may write it.

    A shared temporary folder must not serve a cache that another user planted: numba's
    cache index is a pickle.
    """
    import stat

    try:
        _os.makedirs(path, mode=0o700, exist_ok=True)
        st = _os.lstat(path)
    except OSError:
        return False
    return (
        stat.S_ISDIR(st.st_mode)
        and st.st_uid == _os.getuid()
        and not st.st_mode & (stat.S_IWGRP | stat.S_IWOTH)
        and _writable(path)
    )


def _numba_cache_dir():
    """Where numba should cache the kernels when the installed package cannot be written.

    None: numba's own choice works (``NUMBA_CACHE_DIR`` is set, or every package folder's
    ``__pycache__`` is writable), or no folder is writable (then the kernels compile
    uncached, see :func:`_guard_numba_caching`).
    """
    if _os.environ.get("NUMBA_CACHE_DIR"):
        return None
    here = _os.path.dirname(_os.path.abspath(__file__))
    if all(_writable(_os.path.join(here, sub, "__pycache__")) for sub in ("", "scheme", "evaluator", "fitting")):
        return None
    import tempfile

    home = _os.environ.get("XDG_CACHE_HOME") or _os.path.join(_os.path.expanduser("~"), ".cache")
    if _os.path.isabs(home) and _writable(_os.path.join(home, "trispline")):
        return _os.path.join(home, "trispline")
    try:
        shared = _os.path.join(tempfile.gettempdir(), f"trispline-numba-{_os.getuid()}")
    except (OSError, AttributeError):  # no usable temporary folder; no getuid (Windows)
        return None
    return shared if _private_dir(shared) else None


def _guard_numba_caching():
    """Kernels of this package compile uncached (one note per process) when numba finds no cache folder.

    numba raises ``RuntimeError: cannot cache function ...: no locator available`` at
    decoration time for ``cache=True`` when no folder is writable; this wraps
    ``Dispatcher.enable_caching`` (numba's only entry for ``cache=True``) for functions of
    this project's packages only (the core, and the CAD plugin's STEP compaction); every other
    library's functions get numba's own behaviour, error included.
    tests/core/test_install.py fails if numba changes this.
    """
    from numba.core.dispatcher import Dispatcher

    original = Dispatcher.enable_caching
    if getattr(original, "_trispline_guard", False):
        return

    def enable_caching(self):
        try:
            original(self)
        except RuntimeError as exc:
            module = getattr(self.py_func, "__module__", None) or ""
            if "no locator" not in str(exc) or not module.startswith("trispline"):  # this project's packages
                raise
            global _CACHE_NOTE_SHOWN
            if not _CACHE_NOTE_SHOWN:
                _CACHE_NOTE_SHOWN = True
                import warnings

                warnings.warn(
                    "trispline: no writable folder for numba's cache (set NUMBA_CACHE_DIR to one); "
                    "the kernels are compiled afresh in this process",
                    RuntimeWarning,
                    stacklevel=1,
                )

    enable_caching._trispline_guard = True
    Dispatcher.enable_caching = enable_caching


#: The threading layers numba tries, in this order, unless the user chose (see
#: :func:`_choose_threading_layer`): OpenMP, else the built-in workqueue (always
#: available, so TBB, listed last because numba wants all three, is never reached).
_THREADING_LAYER_PRIORITY = ("omp", "workqueue", "tbb")


def _choose_threading_layer():
    """numba's parallel kernels run on OpenMP or workqueue, never TBB, unless the user chose.

    numba's own default tries TBB first; with Debian's ``libtbb12`` installed, processes
    that ran a smoothing fit could hang at exit in TBB's finalisation (issue 24 item 5).
    A choice by the user wins: ``NUMBA_THREADING_LAYER`` or ``NUMBA_THREADING_LAYER_PRIORITY``
    in the environment, or numba's config changed before this import (e.g. by
    ``.numba_config.yaml`` or by code).  Nothing changes once numba has started its layer.
    """
    if _os.environ.get("NUMBA_THREADING_LAYER") or _os.environ.get("NUMBA_THREADING_LAYER_PRIORITY"):
        return
    import numba.core.config as config

    if str(config.THREADING_LAYER).lower() != "default" or list(config.THREADING_LAYER_PRIORITY) != [
        "tbb",
        "omp",
        "workqueue",
    ]:
        return
    try:
        from numba.np.ufunc import parallel

        if parallel._is_initialized:
            return
    except (ImportError, AttributeError):
        pass
    config.THREADING_LAYER_PRIORITY = list(_THREADING_LAYER_PRIORITY)


_CACHE_NOTE_SHOWN = False
_dir = _numba_cache_dir()
if _dir is not None:
    _os.environ["NUMBA_CACHE_DIR"] = _dir
    import numba.core.config as _numba_config

    _numba_config.reload_config()  # numba may have been imported before us
_guard_numba_caching()
_choose_threading_layer()  # after any reload_config, which would undo it
del _dir

from ._validation import as_axis as check_axis  # noqa: E402
from ._validation import as_values as check_values  # noqa: E402
from .errors import (  # noqa: E402
    ClosedGridWarning,
    ConstraintError,
    ConvergenceError,
    FitError,
    RecursionRingingWarning,
    SingularSystemError,
    UnsupportedSlopesError,
)
from .evaluator.spline import DERIVATIVES, TriSpline  # noqa: E402
from .fitting.functions import FIT_METHODS, INTERPOLATION_METHODS, approximate, fit, interpolate, smooth  # noqa: E402,E501
from .fitting.parameters import grid_parameters  # noqa: E402
from .fitting.problem import SOLVERS  # noqa: E402
from .fitting.report import FitReport  # noqa: E402
from .fitting.scattered import approximate_scattered, smooth_scattered  # noqa: E402
from .fitting.solvers import (  # noqa: E402
    AUTO_MAX_NODES,
    DIRECT_MAX_NODES,
    DIRECT_SMOOTHING_MAX_NODES,
    ITERATIVE_FROM,
    ITERATIVE_MAX_NODES,
    LOCAL_MAX_NODES,
)
from .scheme.patches import BB_INDICES, MONOMIAL_POWERS  # noqa: E402
from .scheme.ringing import RINGING_THRESHOLD  # noqa: E402

__all__ = [
    "TriSpline",
    "FitReport",
    "interpolate",
    "smooth",
    "fit",
    "approximate",
    "smooth_scattered",
    "approximate_scattered",
    "grid_parameters",
    "FitError",
    "ConvergenceError",
    "SingularSystemError",
    "ConstraintError",
    "UnsupportedSlopesError",
    "RecursionRingingWarning",
    "ClosedGridWarning",
    "INTERPOLATION_METHODS",
    "FIT_METHODS",
    "SOLVERS",
    "DERIVATIVES",
    "BB_INDICES",
    "MONOMIAL_POWERS",
    "RINGING_THRESHOLD",
    "DIRECT_MAX_NODES",
    "DIRECT_SMOOTHING_MAX_NODES",
    "ITERATIVE_MAX_NODES",
    "AUTO_MAX_NODES",
    "ITERATIVE_FROM",
    "LOCAL_MAX_NODES",
    "check_axis",
    "check_values",
]
__version__ = "0.1.0"
