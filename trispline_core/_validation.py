"""Argument checks shared by the public API: validate once, then compute.

Every check raises ValueError or TypeError naming the argument and the bad
value, so that a user sees what to fix.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = ["as_axis", "as_values", "as_float_array", "check_choice", "MIN_RELATIVE_STEP",
           "MAX_COORDINATE"]

#: Smallest node spacing accepted, relative to the axis span.  The recursion's
#: rounding error grows like 1e-16 · span / (smallest step) relative to the data
#: (measured: 3e-9 at a relative step of 1e-8, 3e-7 at 1e-10, 1e-5 at 1e-12).
MIN_RELATIVE_STEP = 1e-11

#: Largest coordinate magnitude accepted (h·k and the cubic terms must stay finite).
MAX_COORDINATE = 1e100


def as_float_array(value, name: str) -> np.ndarray:
    """``value`` as a float64 array; TypeError if it is not numeric."""
    if isinstance(value, (str, bytes)):
        raise TypeError(f"`{name}` must be numeric, got a {type(value).__name__}")
    try:
        arr = np.asarray(value)
    except Exception as exc:  # ragged nested sequences and the like
        raise ValueError(f"`{name}` could not be read as an array: {exc}") from None
    if arr.dtype == object:
        if any(item is None for item in arr.flat):
            raise TypeError(f"`{name}` must be numeric; it holds None")
        try:
            arr = arr.astype(float)
        except (TypeError, ValueError):
            raise TypeError(f"`{name}` must be numeric; it holds non-numeric objects") from None
    if arr.dtype.kind in "USV" or arr.dtype.kind == "M" or arr.dtype.kind == "m":
        raise TypeError(f"`{name}` must be numeric, got dtype {arr.dtype}")
    if arr.dtype.kind == "c":
        raise TypeError(f"`{name}` must be real, got complex dtype {arr.dtype}")
    return np.asarray(arr, dtype=np.float64)


def as_axis(value, name: str) -> np.ndarray:
    """A strictly increasing, finite, 1-D axis of at least two nodes."""
    arr = as_float_array(value, name)
    if arr.ndim != 1:
        raise ValueError(f"`{name}` must be 1-D, got shape {arr.shape}")
    if arr.size < 2:
        raise ValueError(f"`{name}` needs at least 2 nodes (one cell), got {arr.size}")
    bad = np.flatnonzero(~np.isfinite(arr))
    if bad.size:
        raise ValueError(f"`{name}` must be finite; {name}[{bad[0]}] = {float(arr[bad[0]])}")
    steps = np.diff(arr)
    bad = np.flatnonzero(~(steps > 0))
    if bad.size:
        b = bad[0]
        raise ValueError(f"`{name}` must be strictly increasing; {name}[{b + 1}] = {float(arr[b + 1])!r} "
                         f"is not greater than {name}[{b}] = {float(arr[b])!r}")
    scale = max(abs(arr[0]), abs(arr[-1]))
    if scale > MAX_COORDINATE:
        raise ValueError(f"`{name}` reaches {float(scale):g}, beyond {MAX_COORDINATE:g}: the patches multiply "
                         "two cell sizes and would overflow; rescale the coordinates")
    if steps.min() <= 64 * np.finfo(float).eps * scale:
        b = int(np.argmin(steps))
        raise ValueError(f"`{name}` has nodes too close to tell apart in float64: "
                         f"{name}[{b + 1}] - {name}[{b}] = {float(steps[b])!r} at magnitude {scale:g}")
    span = arr[-1] - arr[0]
    if steps.min() < MIN_RELATIVE_STEP * span:
        b = int(np.argmin(steps))
        raise ValueError(f"`{name}` has near-duplicate nodes: {name}[{b + 1}] - {name}[{b}] = "
                         f"{float(steps[b])!r} is below {MIN_RELATIVE_STEP:g} of the axis span "
                         f"{float(span):g}; the recursion divides by the spacing and would lose all "
                         "accuracy there: merge or drop the near-duplicate nodes")
    return np.array(arr, order="C")


def as_values(value, name: str, shape: tuple[int, ...], voids: str | None = None) -> np.ndarray:
    """A finite float64 array of exactly ``shape``.

    ``voids``: None refuses NaN; ``'allow'`` lets NaN through (infinities are still
    refused); any other string refuses NaN with that advice appended.
    """
    arr = as_float_array(value, name)
    if arr.shape != shape:
        hint = ""
        if arr.ndim == 2 and arr.shape == shape[::-1]:
            hint = (" (it looks transposed: the convention is z[i, j] = f(x[i], y[j]), "
                    "as in scipy's RectBivariateSpline)")
        raise ValueError(f"`{name}` must have shape {shape}, got {arr.shape}{hint}")
    bad = np.isinf(arr) if voids == "allow" else ~np.isfinite(arr)
    if bad.any():
        idx = tuple(int(a[0]) for a in np.nonzero(bad))
        idx_txt = ", ".join(map(str, idx))
        advice = f" ({voids})" if voids not in (None, "allow") and np.isnan(arr[idx]) else ""
        raise ValueError(f"`{name}` must be finite; {name}[{idx_txt}] = {arr[idx]}{advice}")
    return np.array(arr, order="C")


def check_choice(value, name: str, allowed: Sequence[str]) -> str:
    """``value`` if it is one of ``allowed`` (strings), else a ValueError listing them."""
    if not isinstance(value, str) or value not in allowed:
        raise ValueError(f"unknown `{name}` {value!r}; choose one of "
                         + ", ".join(repr(a) for a in allowed))
    return value
