"""trispline_core — the C¹ triangular spline of Li & Wang (2001), numpy/scipy/numba only.

>>> from trispline_core import TriSpline
>>> s = TriSpline(x, y, z)                    # doctest: +SKIP
>>> s(0.5, 0.25, nu=(1, 0))                   # doctest: +SKIP

Where to read what:

* ``_basis.py``      — the ten basis functions φ1 … φ10
* ``_patches.py``    — the two cubic patches and their exact polynomial forms
* ``_recursion.py``  — the paper's recursion (the theorem)
* ``_boundary.py``   — boundary data: given, exact, or estimated
* ``_kernels.py``    — compiled loops for the recursion and evaluation
* ``_spline.py``     — :class:`TriSpline`, the public object
"""

from .scheme.patches import BB_INDICES, MONOMIAL_POWERS
from .evaluator.spline import DERIVATIVES, METHODS, TriSpline
from ._validation import as_axis as check_axis
from ._validation import as_values as check_values

__all__ = ["TriSpline", "BB_INDICES", "MONOMIAL_POWERS", "DERIVATIVES", "METHODS", "check_axis",
           "check_values"]
__version__ = "0.1.0"
