"""trispline_core — the C¹ triangular spline of Li & Wang (2001), numpy/scipy/numba only.

>>> from trispline_core import TriSpline
>>> s = TriSpline(x, y, z)                    # doctest: +SKIP
>>> s(0.5, 0.25, nu=(1, 0))                   # doctest: +SKIP

Where to read what (the folders carry the architecture; modules inside a folder
are its API, and nothing private is imported across folders):

* ``__init__.py``             — the public API (this list)
* ``_validation.py``          — input checks (public as :func:`check_axis`, :func:`check_values`)
* ``errors.py``               — :class:`ConvergenceError`, :class:`RecursionRingingWarning`

``scheme/`` — the paper:

* ``scheme/basis.py``         — the ten basis functions φ1 … φ10
* ``scheme/patches.py``       — the two cubic patches and their exact polynomial forms
* ``scheme/recursion.py``     — the paper's recursion (the theorem), compiled and as a plain loop
* ``scheme/boundary.py``      — the recursion's boundary data: given, exact, or estimated
* ``scheme/ringing.py``       — how far the surface leaves the data range; the ringing warning

``evaluator/`` — the spline object:

* ``evaluator/spline.py``     — :class:`TriSpline`: fitting entry point, evaluation, exact polynomials
* ``evaluator/kernels.py``    — compiled evaluation loops

``fit/`` — beyond the paper: the global method (energy minimisation over the C¹ space):

* ``fit/global_fit.py``       — options, solver choice and limits, the fit report
* ``fit/energy.py``           — the energy and C¹ conditions as sparse maps, shared helpers
* ``fit/direct.py``           — the direct solve: one KKT factorisation (SuperLU)
* ``fit/ordering.py``         — nested-dissection order of the KKT system
* ``fit/gcv.py``              — λ by generalised cross-validation (``smoothing='auto'``)
* ``fit/seeds.py``            — where the null-space march starts; slopes as seeds
* ``fit/march.py``            — the null-space march and its adjoint (compiled)
* ``fit/energy_kernels.py``   — the energy product ``H p`` (compiled)
* ``fit/gram.py``             — the preconditioner's Gram product (compiled)
* ``fit/cg.py``               — the conjugate-gradient solver (:class:`SolverInfo`)
* ``fit/local_basis.py``      — a locally supported basis of the C¹ space on uniform grids
* ``fit/smoothing_operator.py`` — the smoothing operator on it: exact, and as a stencil table
* ``fit/smoothing.py``        — smoothing at any size: preconditioned CG, GCV, weights and voids
"""

from ._validation import as_axis as check_axis
from ._validation import as_values as check_values
from .errors import ConvergenceError, RecursionRingingWarning
from .evaluator.spline import DERIVATIVES, METHODS, TriSpline
from .fit.cg import SolverInfo
from .fit.global_fit import (
                             AUTO_MAX_NODES,
                             DIRECT_MAX_NODES,
                             DIRECT_SMOOTHING_MAX_NODES,
                             ITERATIVE_FROM,
                             ITERATIVE_MAX_NODES,
                             LOCAL_MAX_NODES,
)
from .scheme.patches import BB_INDICES, MONOMIAL_POWERS
from .scheme.ringing import RINGING_THRESHOLD

__all__ = ["TriSpline", "BB_INDICES", "MONOMIAL_POWERS", "DERIVATIVES", "METHODS", "check_axis",
           "check_values", "ConvergenceError", "RecursionRingingWarning", "SolverInfo",
           "DIRECT_MAX_NODES", "DIRECT_SMOOTHING_MAX_NODES", "ITERATIVE_MAX_NODES", "AUTO_MAX_NODES",
           "ITERATIVE_FROM", "LOCAL_MAX_NODES", "RINGING_THRESHOLD"]
__version__ = "0.1.0"
