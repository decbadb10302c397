"""Number checks shared by the CAD side (one wording for every module and the CLI)."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["check_real", "check_positive", "check_tolerance"]


def _as_real(value, name: str) -> float:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise TypeError(f"`{name}` must be a real number, got {type(value).__name__} {value!r}")
    return float(value)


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
