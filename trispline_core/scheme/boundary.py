"""Boundary data for the recursion: given, from exact derivatives, or estimated.

The recursion needs ∂S/∂x and the twist on the bottom line ``y = y_0``, and
∂S/∂y and the twist on the left line ``x = x_0``.  Because the recursion is only
marginally stable, an error in these data travels through the whole grid
without decaying; the estimate must therefore be of high order.

``"auto"`` estimate (documented in :class:`TriSpline`):

* ∂S/∂x on the bottom line is the derivative, at the nodes, of the 1-D
  interpolating spline of degree ``min(5, m)`` through ``z[:, 0]`` (scipy's
  ``make_interp_spline`` knots: not-a-knot for odd degree, midpoints for even)
  (``∂S/∂y`` on the left line likewise through ``z[0, :]``);
* the cross derivative ∂f/∂y on the bottom line is the derivative at ``y_0`` of
  the interpolating spline of degree ``min(5, q − 1)`` through the first
  ``q = min(n + 1, 8)`` rows of each column; the twist on the bottom line is
  the x-derivative of that function along the line, by the same 1-D spline
  rule (and symmetrically on the left line);
* the two twist estimates at the corner are averaged so they agree.

All of it touches only O(m + n) nodes near two sides, so its cost is small
next to the recursion.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

import numpy as np
from scipy.interpolate import make_interp_spline

from .._validation import as_float_array

__all__ = ["BOUNDARY_KEYS", "resolve_boundary", "estimate_boundary"]

BOUNDARY_KEYS = ("sx_bottom", "sxy_bottom", "sy_left", "sxy_left")

_WINDOW = 8  # nodes used across a side for the normal derivative
_DEGREE = 5  # degree of the 1-D splines


def _derivative_at_nodes(t: np.ndarray, values: np.ndarray) -> np.ndarray:
    """d/dt of the interpolating spline (degree ≤ 5, scipy's default knots) through (t, values), at t."""
    degree = min(_DEGREE, len(t) - 1)
    return make_interp_spline(t, values, k=degree)(t, 1)


def _normal_derivative(t: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """d/dt at t[0] of the spline through the first rows (axis 0 is t).

    That derivative is a fixed combination of the first q rows: its q weights come from the
    spline through the unit vectors, then the rows are combined elementwise (one banded
    solve with a right-hand side per column would start OpenBLAS's threads, which keep
    spinning on the other core while the recursion runs).
    """
    q = min(len(t), _WINDOW)
    degree = min(_DEGREE, q - 1)
    weights = make_interp_spline(t[:q], np.eye(q), k=degree)(t[0], 1)
    out = weights[0] * rows[0]
    for r in range(1, q):
        out = out + weights[r] * rows[r]
    return out


def estimate_boundary(x, y, z) -> dict[str, np.ndarray]:
    """The ``"auto"`` boundary data: high-order spline estimates from the grid values."""
    sx_bottom = _derivative_at_nodes(x, z[:, 0])
    sy_left = _derivative_at_nodes(y, z[0, :])
    fy_bottom = _normal_derivative(y, z.T)  # ∂f/∂y at (x_i, y_0)
    fx_left = _normal_derivative(x, z)  # ∂f/∂x at (x_0, y_j)
    sxy_bottom = _derivative_at_nodes(x, fy_bottom)
    sxy_left = _derivative_at_nodes(y, fx_left)
    corner = 0.5 * (sxy_bottom[0] + sxy_left[0])
    sxy_bottom[0] = sxy_left[0] = corner
    return dict(sx_bottom=sx_bottom, sxy_bottom=sxy_bottom, sy_left=sy_left, sxy_left=sxy_left)


def _from_callable(func: Callable, x, y) -> dict[str, np.ndarray]:
    xb, yb = x, np.full_like(x, y[0])
    xl, yl = np.full_like(y, x[0]), y
    out = {}
    for side, (X, Y) in (("bottom", (xb, yb)), ("left", (xl, yl))):
        try:
            result = func(X, Y)
        except Exception as exc:
            raise ValueError(f"`boundary` callable failed on the {side} line: {exc}") from exc
        if not isinstance(result, (tuple, list)) or len(result) != 3:
            raise TypeError(f"`boundary` callable must return a tuple (fx, fy, fxy), got {type(result).__name__}")
        fx, fy, fxy = (
            np.broadcast_to(as_float_array(r, f"boundary(X, Y)[{n}]"), X.shape) for n, r in enumerate(result)
        )
        if side == "bottom":
            out["sx_bottom"], out["sxy_bottom"] = fx, fxy
        else:
            out["sy_left"], out["sxy_left"] = fy, fxy
    return out


def resolve_boundary(boundary, x, y, z) -> dict[str, np.ndarray]:
    """Turn the user's ``boundary`` argument into the four validated arrays."""
    if isinstance(boundary, str):
        if boundary != "auto":
            raise ValueError(
                f"unknown `boundary` {boundary!r}; give 'auto', a mapping with keys "
                f"{', '.join(BOUNDARY_KEYS)}, or a callable (X, Y) -> (fx, fy, fxy)"
            )
        data = estimate_boundary(x, y, z)
    elif isinstance(boundary, Mapping):
        keys = set(boundary)
        missing = [k for k in BOUNDARY_KEYS if k not in keys]
        extra = sorted(str(k) for k in keys - set(BOUNDARY_KEYS))
        if missing or extra:
            parts = []
            if missing:
                parts.append("missing " + ", ".join(missing))
            if extra:
                parts.append("unexpected " + ", ".join(extra))
            raise ValueError(
                f"`boundary` mapping must have exactly the keys {', '.join(BOUNDARY_KEYS)}; " + "; ".join(parts)
            )
        data = dict(boundary)
    elif callable(boundary):
        data = _from_callable(boundary, x, y)
    else:
        raise TypeError(f"`boundary` must be 'auto', a mapping or a callable, got {type(boundary).__name__}")

    sizes = {"sx_bottom": len(x), "sxy_bottom": len(x), "sy_left": len(y), "sxy_left": len(y)}
    out = {}
    for key in BOUNDARY_KEYS:
        arr = as_float_array(data[key], f"boundary['{key}']")
        if arr.shape != (sizes[key],):
            raise ValueError(f"`boundary['{key}']` must have shape ({sizes[key]},), got {arr.shape}")
        bad = np.flatnonzero(~np.isfinite(arr))
        if bad.size:
            raise ValueError(f"`boundary['{key}']` must be finite; [{bad[0]}] = {arr[bad[0]]}")
        out[key] = np.array(arr)
    a, b = out["sxy_bottom"][0], out["sxy_left"][0]
    if not np.isclose(a, b, rtol=1e-9, atol=1e-12 * max(1.0, abs(a), abs(b))):
        raise ValueError(
            "the corner twists must agree: boundary['sxy_bottom'][0] = "
            f"{float(a)!r} but boundary['sxy_left'][0] = {float(b)!r}"
        )
    out["sxy_left"][0] = out["sxy_bottom"][0]
    return out
