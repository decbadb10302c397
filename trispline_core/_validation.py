"""Argument checks shared by the public API: validate once, then compute.

Every check raises ValueError or TypeError naming the argument and the bad
value, so that a user sees what to fix.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

from .compiled import njit

__all__ = [
    "as_axis",
    "as_values",
    "as_float_array",
    "check_choice",
    "check_scale",
    "check_fitted",
    "MIN_RELATIVE_STEP",
    "MAX_COORDINATE",
    "MIN_STEP",
    "MAX_VALUE",
]

#: Smallest node spacing accepted, relative to the axis span.  The recursion's
#: rounding error grows like 1e-16 · span / (smallest step) relative to the data
#: (measured: 3e-9 at a relative step of 1e-8, 3e-7 at 1e-10, 1e-5 at 1e-12).
MIN_RELATIVE_STEP = 1e-11

#: Largest coordinate magnitude accepted (h·k and the cubic terms must stay finite).
MAX_COORDINATE = 1e100

#: Smallest node spacing accepted: the patches multiply two and three steps (1e-300 stays a normal float).
MIN_STEP = 1e-100

#: Largest data magnitude accepted: the global fit squares the values (1e300 stays finite).
MAX_VALUE = 1e150

#: Largest ``|z| / step³`` accepted (slopes, twists and third derivatives scale like |z|/step … |z|/step³).
_MAX_DERIVATIVE = 1e300


_EXPONENT = np.uint64(0x7FF0000000000000)  # all exponent bits: inf (no mantissa) or NaN
_MAGNITUDE = np.uint64(0x7FFFFFFFFFFFFFFF)  # everything but the sign bit


@njit(cache=True, nogil=True)
def _scan_bits(bits):
    """One pass over float64 values seen as ``uint64`` bits: the bits of the largest finite
    ``|value|`` (0 if none), and whether any value is NaN or infinite.

    Integer comparisons of the magnitude bits order non-negative floats exactly as their
    values, so the maximum is exact (and the loop vectorises).
    """
    best = np.uint64(0)
    nan = False
    inf = False
    for i in range(bits.shape[0]):
        a = bits[i] & _MAGNITUDE
        finite = a < _EXPONENT
        best = max(best, a if finite else np.uint64(0))
        nan |= a > _EXPONENT
        inf |= a == _EXPONENT
    return best, nan, inf


@njit(cache=True, nogil=True)
def _copy_scan_bits(src, dst):
    """:func:`_scan_bits` of ``src`` while copying it into ``dst`` (one pass instead of two)."""
    best = np.uint64(0)
    nan = False
    inf = False
    for i in range(src.shape[0]):
        b = src[i]
        dst[i] = b
        a = b & _MAGNITUDE
        finite = a < _EXPONENT
        best = max(best, a if finite else np.uint64(0))
        nan |= a > _EXPONENT
        inf |= a == _EXPONENT
    return best, nan, inf


def _as_float(bits) -> float:
    return float(np.array([bits], dtype=np.uint64).view(np.float64)[0])


def _copy_scan(arr: np.ndarray) -> tuple[np.ndarray, float, bool, bool]:
    """A C-contiguous float64 copy of ``arr`` and its :func:`_scan`, in one pass where ``arr``
    is itself C-contiguous float64 (else a copy, then the scan)."""
    if arr.dtype == np.float64 and arr.flags.c_contiguous:
        out = np.empty(arr.shape)
        best, nan, inf = _copy_scan_bits(arr.reshape(-1).view(np.uint64), out.reshape(-1).view(np.uint64))
        return out, _as_float(best), bool(nan), bool(inf)
    out = np.array(arr, dtype=np.float64, order="C")
    return (out,) + _scan(out)


def _scan(arr: np.ndarray) -> tuple[float, bool, bool]:
    """``(max |finite entry| or 0.0, any NaN, any ±inf)`` of a float64 array, one compiled pass."""
    flat = np.ravel(arr)
    if flat.dtype != np.float64:
        flat = flat.astype(np.float64)
    best, nan, inf = _scan_bits(flat.view(np.uint64))
    return _as_float(best), bool(nan), bool(inf)


def as_float_array(value, name: str) -> np.ndarray:
    """``value`` as a float64 array; TypeError if it is not numeric."""
    if isinstance(value, (str, bytes)):
        raise TypeError(f"`{name}` must be numeric, got a {type(value).__name__}")
    if isinstance(value, np.ma.MaskedArray):  # masked entries are missing: NaN (a void where allowed)
        arr = as_float_array(np.ma.getdata(value), name).copy()
        arr[np.ma.getmaskarray(value)] = np.nan
        return arr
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


def as_axis(value: ArrayLike, name: str) -> np.ndarray:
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
        raise ValueError(
            f"`{name}` must be strictly increasing; {name}[{b + 1}] = {float(arr[b + 1])!r} "
            f"is not greater than {name}[{b}] = {float(arr[b])!r}"
        )
    scale = max(abs(arr[0]), abs(arr[-1]))
    if scale > MAX_COORDINATE:
        raise ValueError(
            f"`{name}` reaches {float(scale):g}, beyond {MAX_COORDINATE:g}: the patches multiply "
            "two cell sizes and would overflow; rescale the coordinates"
        )
    if steps.min() <= 64 * np.finfo(float).eps * scale:
        b = int(np.argmin(steps))
        raise ValueError(
            f"`{name}` has nodes too close to tell apart in float64: "
            f"{name}[{b + 1}] - {name}[{b}] = {float(steps[b])!r} at magnitude {scale:g}"
        )
    if steps.min() < MIN_STEP:
        raise ValueError(
            f"`{name}` has steps down to {float(steps.min()):.3g}, below {MIN_STEP:g}: the patches "
            f"multiply two and three steps, which underflow; rescale the coordinates (e.g. multiply "
            f"{name} by {_power_of_ten(1 / steps.min()):g})"
        )
    span = arr[-1] - arr[0]
    if steps.min() < MIN_RELATIVE_STEP * span:
        b = int(np.argmin(steps))
        raise ValueError(
            f"`{name}` has near-duplicate nodes: {name}[{b + 1}] - {name}[{b}] = "
            f"{float(steps[b])!r} is below {MIN_RELATIVE_STEP:g} of the axis span "
            f"{float(span):g}; the recursion divides by the spacing and would lose all "
            "accuracy there: merge or drop the near-duplicate nodes"
        )
    return np.array(arr, order="C")


def as_values(
    value: ArrayLike, name: str, shape: tuple[int, ...], voids: str | None = None, trailing: bool = False
) -> np.ndarray:
    """A finite float64 array of exactly ``shape`` (``trailing``: or ``shape + (d,)``, vector values).

    ``voids``: None refuses NaN; ``'allow'`` lets NaN through (infinities are still
    refused); any other string refuses NaN with that advice appended.
    """
    return values_and_max(value, name, shape, voids, trailing)[0]


def values_and_max(
    value, name: str, shape: tuple[int, ...], voids: str | None = None, trailing: bool = False
) -> tuple[np.ndarray, float]:
    """:func:`as_values` and the largest finite ``|value|`` (0.0 if none), from the same pass:
    hand it to :func:`check_scale` to spare that check its own pass over the values."""
    arr = as_float_array(value, name)
    if trailing and arr.ndim == len(shape) + 1 and arr.shape[:-1] == shape and arr.shape[-1] >= 1:
        pass
    elif arr.shape != shape:
        hint = ""
        if arr.ndim == 2 and arr.shape == shape[::-1]:
            hint = (
                " (it looks transposed: the convention is z[i, j] = f(x[i], y[j]), as in scipy's RectBivariateSpline)"
            )
        what = f"{shape}"
        if trailing and arr.ndim > len(shape):
            what += f" or {what[:-1]}, d) for values of d components"
        raise ValueError(f"`{name}` must have shape {what}, got {arr.shape}{hint}")
    out, vmax, has_nan, has_inf = _copy_scan(arr)
    if has_inf or (has_nan and voids != "allow"):
        bad = np.isinf(arr) if voids == "allow" else ~np.isfinite(arr)
        idx = tuple(int(a[0]) for a in np.nonzero(bad))
        idx_txt = ", ".join(map(str, idx))
        advice = f" ({voids})" if voids not in (None, "allow") and np.isnan(arr[idx]) else ""
        raise ValueError(f"`{name}` must be finite; {name}[{idx_txt}] = {arr[idx]}{advice}")
    return out, vmax


def _power_of_ten(value: float) -> float:
    return 10.0 ** round(float(np.log10(value)))


def check_scale(x: np.ndarray, y: np.ndarray, z: np.ndarray, zmax: float | None = None) -> None:
    """ValueError if the values are too large for the fit, alone or over the smallest step.

    ``x``, ``y`` checked axes; ``z`` checked values (NaN voids ignored).  ``zmax``: the
    largest finite ``|z|`` if already known (:func:`values_and_max`), else found here.
    """
    if zmax is None:
        zmax = _scan(z)[0]  # the largest finite |z|, 0 if there is none
    if zmax > MAX_VALUE:
        raise ValueError(
            f"`z` reaches {zmax:.3g}, beyond {MAX_VALUE:g}: the fit squares the values, which "
            f"overflow; rescale z (e.g. divide it by {_power_of_ten(zmax):g})"
        )
    step = float(min(np.diff(x).min(), np.diff(y).min()))
    if zmax > 0 and np.log10(zmax) - 3 * np.log10(step) > np.log10(_MAX_DERIVATIVE):
        raise ValueError(
            f"the node parameters would overflow: |z| up to {zmax:.3g} with steps down to "
            f"{step:.3g} (derivatives scale like |z|/step³ = 1e{np.log10(zmax) - 3 * np.log10(step):.0f}, "
            f"beyond {_MAX_DERIVATIVE:g}); rescale z or the coordinates (e.g. divide z by "
            f"{_power_of_ten(zmax):g}, or multiply x and y by {_power_of_ten(1 / step):g})"
        )


def check_fitted(x, y, z, sx, sy, sxy) -> None:
    """ValueError naming a scale problem if a fit returned non-finite node parameters."""
    for name, arr in (("z", z), ("sx", sx), ("sy", sy), ("sxy", sxy)):
        _, has_nan, has_inf = _scan(arr)
        if has_nan or has_inf:
            data = np.abs(z[np.isfinite(z)])
            zmax = float(data.max()) if data.size else float("nan")
            step = float(min(np.diff(x).min(), np.diff(y).min()))
            hints = ([f"divide z by {_power_of_ten(zmax):g}"] if zmax > 1e10 else []) + (
                [f"multiply x and y by {_power_of_ten(1 / step):g}"] if step < 1e-10 else []
            )
            hint = f" (e.g. {', or '.join(hints)})" if hints else ""
            raise ValueError(
                f"the node parameters overflow (`{name}` is not finite): |z| up to {zmax:.3g} "
                f"and steps down to {step:.3g} are beyond what float64 carries through the fit; "
                f"rescale z or the coordinates{hint}"
            )


def check_choice(value, name: str, allowed: Sequence[str]) -> str:
    """``value`` if it is one of ``allowed`` (strings), else a ValueError listing them."""
    if not isinstance(value, str) or value not in allowed:
        raise ValueError(f"unknown `{name}` {value!r}; choose one of " + ", ".join(repr(a) for a in allowed))
    return value
