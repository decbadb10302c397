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
* ``compiled.py``             — numba's ``njit`` with this project's disk-cache policy (no patching)
* ``_blas.py``                — one BLAS thread while a public fitting function runs (threadpoolctl)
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
* ``fitting/circulant.py``        — the same on closed, evenly spaced grids (tori, tubes): by the FFT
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


_choose_threading_layer()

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
