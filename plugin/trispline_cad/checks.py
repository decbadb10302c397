"""Number checks with one wording for every module and the command line.

``check_real``, ``check_positive``, ``check_count`` turn a user's number into a
float or int, or raise TypeError/ValueError naming the argument and the value;
``check_tolerance`` is ``check_positive`` for a B-spline tolerance.  Nothing here
imports OCC, trimesh or matplotlib.
"""

from __future__ import annotations

import math
import operator

import numpy as np

__all__ = ["MAX_BASE", "check_real", "check_positive", "check_tolerance", "check_count"]


def _as_real(value, name: str) -> float:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise TypeError(f"`{name}` must be a real number, got {type(value).__name__} {value!r}")
    return float(value)


#: Largest base magnitude accepted (as trispline_core bounds coordinates): walls, volumes and meshes
#: of a solid stay finite.
MAX_BASE = 1e100


def check_real(value, name: str) -> float:
    """``value`` as a finite float; TypeError if it is not a real number (bools are not)."""
    value = _as_real(value, name)
    if not math.isfinite(value):
        raise ValueError(f"`{name}` must be finite, got {value!r}")
    return value


def check_positive(value, name: str) -> float:
    """``value`` as a positive finite float."""
    value = _as_real(value, name)
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"`{name}` must be a positive finite number, got {value!r}")
    return value


def check_tolerance(tolerance) -> float:
    """``tolerance`` as a positive finite float."""
    return check_positive(tolerance, "tolerance")


def check_count(value, name: str) -> int:
    """``value`` as an int ``>= 1``; TypeError if it is not an integer (bools are not)."""
    if isinstance(value, bool):
        raise TypeError(f"`{name}` must be an integer >= 1, got {value!r}")
    try:
        number = operator.index(value)
    except TypeError:
        raise TypeError(f"`{name}` must be an integer >= 1, got {value!r}") from None
    if number < 1:
        raise ValueError(f"`{name}` must be an integer >= 1, got {number}")
    return number
