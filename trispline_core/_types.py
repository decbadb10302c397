"""Type aliases of the public API's parameters (for annotations)."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Literal

from numpy.typing import ArrayLike

__all__ = ["ArrayLike", "Boundary", "Knots", "Periodic", "Slopes", "Smoothing", "Weights"]

#: ``'auto'``, a mapping of the four side arrays, or a callable ``(X, Y) -> (fx, fy, fxy)``.
Boundary = Literal["auto"] | Mapping[str, ArrayLike] | Callable[..., tuple]
#: ``None`` (interpolate), ``'auto'`` (GCV), a λ >= 0, or ``inf`` (the least-squares quadratic).
Smoothing = Literal["auto"] | float | None
#: Prescribed side derivatives: arrays of the side's node values or callables of the coordinate.
Slopes = Mapping[str, ArrayLike | Callable[..., ArrayLike]] | None
#: Closed directions ``(along x, along y)``.
Periodic = tuple[bool, bool] | None
#: Weights of the data (the nodes' or the points' shape), or None.
Weights = ArrayLike | None
#: The spline grid: None (the data's), a refinement factor r, cells ``(m, n)`` or node arrays ``(X, Y)``.
Knots = int | tuple[int, int] | tuple[ArrayLike, ArrayLike] | None
