"""The options of a fit, validated once: :class:`Problem`.

Every fitting function of :mod:`.functions` turns its arguments into one
:class:`Problem` here (:func:`make_problem`): the axes and data checked, closed
directions closed, weights normalised with voids at weight 0, prescribed slopes read
at the nodes and at the edge midpoints, the smoothing, tolerance and solver words
checked.  The solvers (:mod:`.solvers`) then read the problem and nothing else.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from .._validation import as_float_array
from .cg import TOL as CG_TOL
from .direct import SLOPE_TOL
from .smoothing import UNIFORM_RTOL, is_uniform

__all__ = [
    "Problem",
    "make_problem",
    "SLOPE_KEYS",
    "CROSS_KEYS",
    "CLOSE_TOL",
    "check_smoothing",
    "check_tol",
    "check_weights",
    "check_periodic",
    "close_data",
    "prescribed",
    "component_slopes",
    "seam_targets",
    "slope_functions",
    "seam_angles",
    "interpolates",
    "is_uniform",
    "UNIFORM_RTOL",
]

#: Keys of ``slopes``: derivative (``sx`` = ∂S/∂x, ``sy`` = ∂S/∂y) and side.
SLOPE_KEYS = ("sx_left", "sx_right", "sx_bottom", "sx_top", "sy_left", "sy_right", "sy_bottom", "sy_top")


def check_smoothing(smoothing):
    if smoothing is None or (isinstance(smoothing, str) and smoothing == "auto"):
        return smoothing
    if isinstance(smoothing, str):
        raise ValueError(f"unknown `smoothing` {smoothing!r}; give None, a float >= 0 or 'auto'")
    if isinstance(smoothing, (bool, np.bool_)) or not isinstance(smoothing, (int, float, np.integer, np.floating)):
        raise TypeError(f"`smoothing` must be None, a float >= 0 or 'auto', got {type(smoothing).__name__}")
    value = float(smoothing)
    if not np.isfinite(value) or value < 0:
        raise ValueError(f"`smoothing` must be a finite float >= 0, got {smoothing!r}")
    return value


def _slope_values(key: str, value, t: np.ndarray) -> np.ndarray:
    """Node values of one ``slopes`` entry (array of node values, or callable of t)."""
    if callable(value):
        try:
            v = value(t.copy())
        except Exception as exc:
            raise ValueError(f"`slopes['{key}']` callable failed: {exc}") from exc
        v = as_float_array(v, f"slopes['{key}'](t)")
        try:
            nodes = np.array(np.broadcast_to(v, t.shape))
        except ValueError:
            raise ValueError(
                f"`slopes['{key}']` callable must return a scalar or shape ({t.size},) "
                f"(values at the side's nodes), got shape {v.shape}"
            ) from None
    else:
        nodes = as_float_array(value, f"slopes['{key}']")
        if nodes.shape != t.shape:
            raise ValueError(
                f"`slopes['{key}']` must have shape ({t.size},) (values at the side's nodes), got {nodes.shape}"
            )
    if not np.all(np.isfinite(nodes)):
        raise ValueError(f"`slopes['{key}']` must be finite; got {nodes[~np.isfinite(nodes)][0]}")
    return nodes


def prescribed(x: np.ndarray, y: np.ndarray, slopes):
    """The validated ``slopes`` at the nodes.

    Returns ``(sxn, syn, used, labels)``: node arrays of the prescribed ∂S/∂x and
    ∂S/∂y (NaN where none), ``{key: node values}``, and for each prescribed node
    value ``(0 sx | 1 sy, i, j)`` the first ``"slopes['key'][r]"`` that gave it.
    Two sides prescribing the same derivative at a corner must agree.
    """
    m, n = len(x) - 1, len(y) - 1
    nodes = (np.full((m + 1, n + 1), np.nan), np.full((m + 1, n + 1), np.nan))
    used: dict[str, np.ndarray] = {}
    labels: dict[tuple[int, int, int], str] = {}
    if slopes is None:
        return nodes[0], nodes[1], used, labels
    if not isinstance(slopes, Mapping):
        raise TypeError(f"`slopes` must be None or a mapping, got {type(slopes).__name__}")
    unknown = sorted(str(k) for k in slopes if k not in SLOPE_KEYS)
    if unknown:
        raise ValueError(f"unknown `slopes` key(s) {', '.join(map(repr, unknown))}; allowed: " + ", ".join(SLOPE_KEYS))
    for key in SLOPE_KEYS:
        if key not in slopes:
            continue
        deriv, side = key.split("_")
        along_y = side in ("left", "right")
        values = _slope_values(key, slopes[key], y if along_y else x)
        used[key] = values.copy()
        d = 0 if deriv == "sx" else 1
        fixed = {"left": 0, "right": m, "bottom": 0, "top": n}[side]
        for r, v in enumerate(values):
            i, j = (fixed, r) if along_y else (r, fixed)
            label = labels.get((d, i, j))
            if label is not None:  # a corner shared by two sides
                v0 = float(nodes[d][i, j])
                if abs(v - v0) > SLOPE_TOL * max(1.0, abs(v), abs(v0)):
                    raise ValueError(
                        f"inconsistent `slopes` at a corner: {label} = {v0!r} but "
                        f"slopes['{key}'][{r}] = {float(v)!r} prescribe the same "
                        "derivative at the same node"
                    )
                continue
            nodes[d][i, j] = v
            labels[(d, i, j)] = f"slopes['{key}'][{r}]"
    return nodes[0], nodes[1], used, labels


def check_tol(tol) -> float:
    if tol is not None and (
        isinstance(tol, (bool, np.bool_)) or not isinstance(tol, (int, float, np.integer, np.floating))
    ):
        raise TypeError(f"`tol` must be a float in (0, 1), got {type(tol).__name__}")
    tol = CG_TOL if tol is None else float(tol)
    if not (np.isfinite(tol) and 0 < tol < 1):
        raise ValueError(f"`tol` must be a float in (0, 1), got {tol!r}")
    return tol


def check_size(x: np.ndarray, y: np.ndarray) -> None:
    m, n = len(x) - 1, len(y) - 1
    if m < 2 or n < 2:
        raise ValueError(
            f"method='global' needs at least 2 cells along each axis (else a quadratic "
            f"vanishing at every node makes the fit non-unique); got {m}×{n} cells"
        )


# --------------------------------------------------------------------------- which solver


def interpolates(smoothing) -> bool:
    """True when ``smoothing`` asks for the interpolant (None or 0)."""
    return smoothing is None or (not isinstance(smoothing, str) and smoothing == 0)


def check_weights(weights, data: np.ndarray, smoothing) -> np.ndarray | None:
    """Validated node weights, NaN voids of ``data`` at weight 0, mean 1 over the others
    (None: neither weights nor voids).  Vector data ``(m+1, n+1, d)`` have one weight per
    node; a NaN in any component makes the node a void."""
    voids = ~np.isfinite(data)
    if data.ndim == 3:
        voids = voids.any(axis=2)
    if weights is None and not voids.any():
        return None
    if weights is None:
        w = np.ones(voids.shape)
    else:
        w = as_float_array(weights, "weights")
        if w.shape != voids.shape:
            raise ValueError(f"`weights` must have the shape of the node grid, {voids.shape}, got {w.shape}")
        bad = np.argwhere(~(np.isfinite(w) & (w >= 0)))
        if bad.size:
            i, j = bad[0]
            raise ValueError(f"`weights` must be finite and >= 0; weights[{i}, {j}] = {w[i, j]!r}")
    w = np.where(voids, 0.0, w)
    if interpolates(smoothing) and (voids.any() or not np.all(w > 0)):
        what = "NaN voids in z" if voids.any() else "zero `weights`"
        raise ValueError(
            f"{what} need smoothing: interpolation passes through every node; give smoothing='auto' (or a λ > 0)"
        )
    if np.count_nonzero(w) < 6:
        raise ValueError(
            f"only {np.count_nonzero(w)} nodes carry data (finite z, weight > 0); the fit needs at least 6"
        )
    return w / w[w > 0].mean()  # only ratios matter: mean 1 over the nodes with data


def check_periodic(periodic, x: np.ndarray, y: np.ndarray) -> tuple[bool, bool]:
    """``periodic`` as ``(closed along x, closed along y)``; a bool closes both or neither."""
    if isinstance(periodic, (bool, np.bool_)):
        periodic = (bool(periodic), bool(periodic))
    try:
        pair = tuple(periodic)
    except TypeError:
        pair = ()
    if len(pair) != 2 or not all(isinstance(p, (bool, np.bool_)) for p in pair):
        raise ValueError(f"`periodic` must be a pair of bools (closed along x, closed along y), got {periodic!r}")
    pair = (bool(pair[0]), bool(pair[1]))
    for closed, t, name in ((pair[0], x, "x"), (pair[1], y, "y")):
        if closed and len(t) - 1 < 3:
            raise ValueError(
                f"a closed direction needs at least 3 cells; `{name}` has {len(t) - 1}: "
                f"give more nodes along {name}, or do not close it"
            )
    return pair


#: Relative tolerance for "the last row (column) of a closed direction repeats the first".
CLOSE_TOL = 1e-9


def close_data(
    data: np.ndarray, periodic: tuple[bool, bool], array: str = "z", axes: tuple[str, str] = ("x", "y")
) -> np.ndarray:
    """``data`` with the repeated row (column) of a closed direction checked against the first
    and made equal to it (ValueError naming the first node that differs, as ``array[i, j]``,
    and the direction by ``axes``)."""
    out = np.array(data)
    # the scale of each component (vector data: a small component is checked on its own scale)
    magnitude = np.where(np.isfinite(out), np.abs(out), 0.0)
    scale = np.maximum(magnitude.max(axis=(0, 1)), 1e-300)
    for axis, closed, name in ((0, periodic[0], axes[0]), (1, periodic[1], axes[1])):
        if not closed:
            continue
        first, last = np.take(out, 0, axis=axis), np.take(out, -1, axis=axis)
        # a void in one copy of the repeated node takes the other copy's value
        first = np.where(np.isnan(first), last, first)
        if axis == 0:
            out[0] = first
        else:
            out[:, 0] = first
        bad = np.argwhere(np.abs(first - last) > CLOSE_TOL * scale)
        if bad.size:
            at = tuple(int(a) for a in bad[0])
            where = ", ".join(
                map(
                    str,
                    (("-1",) + tuple(map(str, at))) if axis == 0 else ((str(at[0]), "-1") + tuple(map(str, at[1:]))),
                )
            )
            line = "row" if axis == 0 else "column"
            raise ValueError(
                f"periodic along {name} needs the last node {line} to repeat the first (as scipy's "
                f"CubicSpline(bc_type='periodic') does): {array}[{where}] = {float(last[at])!r} but "
                f"the first is {float(first[at])!r}; append the first {line} to close the grid"
            )
        if axis == 0:
            out[-1] = out[0]
        else:
            out[:, -1] = out[:, 0]
    return out


def component_slopes(slopes, r: int, dims: int):
    """``slopes`` of component ``r`` of vector data with ``dims`` components: each array of
    node values has a trailing axis of length ``dims``, each callable returns one."""
    if slopes is None:
        return None
    if not isinstance(slopes, Mapping):
        raise TypeError(f"`slopes` must be None or a mapping, got {type(slopes).__name__}")
    out = {}
    for key, value in slopes.items():
        if callable(value):

            def pick(t, f=value, key=key):
                v = np.asarray(f(t), dtype=float)
                if v.shape not in (np.shape(t) + (dims,), (dims,)):
                    raise ValueError(
                        f"for vector data `slopes['{key}']` must return shape {np.shape(t) + (dims,)} "
                        f"(the side's points plus {dims} components) or ({dims},), got {v.shape}"
                    )
                return v[..., r]

            out[key] = pick
        else:
            v = as_float_array(value, f"slopes['{key}']")
            if v.ndim != 2 or v.shape[1] != dims:
                raise ValueError(
                    f"`slopes['{key}']` of vector data must have shape (side nodes, {dims}), got {v.shape}"
                )
            out[key] = v[:, r]
    return out


def prescribed_all(x, y, data, slopes):
    """:func:`prescribed` of scalar data, or the list of one per component of vector data."""
    if data.ndim == 2:
        return prescribed(x, y, slopes)
    return [prescribed(x, y, component_slopes(slopes, r, data.shape[2])) for r in range(data.shape[2])]


#: Keys of ``slopes`` that prescribe the derivative *across* their side (the others are along it).
CROSS_KEYS = {"sx_left": "left", "sx_right": "right", "sy_bottom": "bottom", "sy_top": "top"}


def seam_targets(x: np.ndarray, y: np.ndarray, slopes) -> list:
    """``[(side, values), ...]``: the prescribed cross derivative at the midpoint of every edge
    of each side whose cross derivative ``slopes`` gives (``sx_left`` … ``sy_top``).

    A callable is evaluated at the midpoints; node values are interpolated there by the
    cubic spline through them along the side (not-a-knot; exact for polynomials of degree
    <= 3 in the side's coordinate, so targets of degree <= 2 are met along whole edges).
    """
    from scipy.interpolate import make_interp_spline

    out = []
    if not slopes:
        return out
    for key, side in CROSS_KEYS.items():
        if key not in slopes:
            continue
        t = y if side in ("left", "right") else x
        mid = 0.5 * (t[:-1] + t[1:])
        value = slopes[key]
        if callable(value):
            values = np.array(np.broadcast_to(as_float_array(value(mid.copy()), f"slopes['{key}'](t)"), mid.shape))
        else:
            nodes = as_float_array(value, f"slopes['{key}']")
            values = make_interp_spline(t, nodes, k=min(3, t.size - 1))(mid)
        if not np.all(np.isfinite(values)):
            raise ValueError(f"`slopes['{key}']` must be finite between the nodes too (at the edge midpoints)")
        out.append((side, values))
    return out


def slope_functions(x: np.ndarray, y: np.ndarray, slopes) -> dict:
    """Each ``slopes`` entry as a function of the side's coordinate: callables as given, node
    values by the cubic spline through them (the interpolant :func:`seam_targets` uses)."""
    from scipy.interpolate import make_interp_spline

    out = {}
    for key, value in (slopes or {}).items():
        t = y if key.endswith(("_left", "_right")) else x
        out[key] = (
            value
            if callable(value)
            else make_interp_spline(t, as_float_array(value, f"slopes['{key}']"), k=min(3, t.size - 1))
        )
    return out


def seams_all(x, y, data, slopes):
    """:func:`seam_targets` of scalar data, or one list per component of vector data."""
    if slopes is None:
        return None
    if data.ndim == 2:
        return seam_targets(x, y, slopes)
    return [seam_targets(x, y, component_slopes(slopes, r, data.shape[2])) for r in range(data.shape[2])]


def seams_in_grid_units(seams, h: float, k: float):
    """Seam targets in grid units (∂/∂u = h ∂/∂x, ∂/∂v = k ∂/∂y)."""
    if not seams:
        return seams
    if isinstance(seams[0], list):
        return [seams_in_grid_units(comp, h, k) for comp in seams]
    return [(side, values * (h if side in ("left", "right") else k)) for side, values in seams]


def slopes_in_grid_units(given, h: float, k: float):
    """Prescribed node slopes in grid units (``prescribed`` result or a list of them)."""
    if isinstance(given, list):
        return [slopes_in_grid_units(g, h, k) for g in given]
    sxn, syn, used, labels = given
    return sxn * h, syn * k, used, labels


# --------------------------------------------------------------------------- the problem

#: Values of ``solver`` (:mod:`.solvers` holds the table that decides between them).
SOLVERS = ("auto", "direct", "iterative", "local")


@dataclass
class Problem:
    """A fit's data and options, validated (made by :func:`make_problem`)."""

    x: np.ndarray
    """(m+1,) strictly increasing."""
    y: np.ndarray
    """(n+1,) strictly increasing."""
    data: np.ndarray
    """(m+1, n+1) or (m+1, n+1, d); closed directions closed; NaN at voids."""
    smoothing: float | str | None
    """None: interpolate; a float >= 0 (0: the interpolant); ``'auto'``: λ by GCV."""
    weights: np.ndarray | None
    """Node weights, mean 1 over the nodes with data and 0 at voids (None: all 1, no voids)."""
    slopes: Mapping | None
    """The ``slopes`` as given (callables included)."""
    given: tuple | list
    """:func:`prescribed` at the nodes (a list of them, one per component, for vector data)."""
    seams: list | None
    """:func:`seam_targets` (one list per component for vector data); None without slopes."""
    periodic: tuple[bool, bool]
    solver: str
    """The solver asked for (one of :data:`SOLVERS`)."""
    tol: float | None
    """The iterative solvers' tolerance as given (None: each solver's default)."""

    @property
    def nodes(self) -> int:
        return len(self.x) * len(self.y)

    @property
    def cells(self) -> str:
        return f"{len(self.x) - 1}×{len(self.y) - 1}"

    @property
    def vector(self) -> bool:
        return self.data.ndim == 3

    @property
    def interpolates(self) -> bool:
        return interpolates(self.smoothing)

    @property
    def uniform(self) -> bool:
        return is_uniform(self.x) and is_uniform(self.y)

    @property
    def voids(self) -> int:
        bad = ~np.isfinite(self.data)
        return int((bad.any(axis=2) if bad.ndim == 3 else bad).sum())

    @property
    def aspect(self) -> float:
        """Largest cell aspect ratio ``max(h/k, k/h)`` over the grid."""
        h, k = np.diff(self.x), np.diff(self.y)
        return float(max(h.max() / k.min(), k.max() / h.min()))


def make_problem(
    x: np.ndarray,
    y: np.ndarray,
    data: np.ndarray,
    *,
    smoothing=None,
    weights=None,
    slopes=None,
    periodic=None,
    solver: str = "auto",
    tol=None,
) -> Problem:
    """The :class:`Problem` of a global fit (``x, y, data`` already validated axes and values)."""
    check_size(x, y)
    smoothing = check_smoothing(smoothing)
    if not isinstance(solver, str) or solver not in SOLVERS:
        raise ValueError(f"unknown `solver` {solver!r}; allowed: " + ", ".join(map(repr, SOLVERS)))
    periodic = check_periodic((False, False) if periodic is None else periodic, x, y)
    if tol is not None:
        tol = check_tol(tol)
    if any(periodic):  # the repeated row first (a void in one copy takes the other's value)
        data = close_data(data, periodic)
        if isinstance(slopes, Mapping):
            seam = [
                key
                for key in slopes
                if (periodic[0] and key.endswith(("_left", "_right")))
                or (periodic[1] and key.endswith(("_bottom", "_top")))
            ]
            if seam:
                raise ValueError(
                    f"`slopes` key {seam[0]!r} names a side that the closed direction turns into "
                    "a seam (no side to prescribe there): drop it, or do not close that direction"
                )
    w = check_weights(weights, data, smoothing)
    given = prescribed_all(x, y, data, slopes)
    seams = seams_all(x, y, data, slopes)
    return Problem(
        x=x,
        y=y,
        data=data,
        smoothing=smoothing,
        weights=w,
        slopes=slopes,
        given=given,
        seams=seams,
        periodic=periodic,
        solver=solver,
        tol=tol,
    )


def seam_angles(spline, slopes, samples: int = 16) -> dict:
    """Worst angle (radians) along each side with prescribed ``slopes`` between the surface's
    normal and the normal the slopes ask for, at the nodes and in between.

    The asked-for normal is ``(−Tx, −Ty, 1)`` with the prescribed derivatives where ``slopes``
    give them and the surface's own otherwise (a neighbour sharing the side's heights);
    between nodes a prescribed array is read by the cubic spline through its node values,
    callables as given.  ``samples`` points per edge.  Empty without ``slopes`` and for
    vector values.
    """
    if not slopes or spline.value_shape:
        return {}
    x, y = spline.x, spline.y
    targets = slope_functions(x, y, slopes)
    out = {}
    for side in ("left", "right", "bottom", "top"):
        keys = [k for k in targets if k.endswith("_" + side)]
        if not keys:
            continue
        along = y if side in ("left", "right") else x
        t = np.concatenate(
            [np.linspace(a, b, samples, endpoint=False) for a, b in zip(along[:-1], along[1:])] + [along[-1:]]
        )
        fixed = {"left": x[0], "right": x[-1], "bottom": y[0], "top": y[-1]}[side]
        xq, yq = (np.full_like(t, fixed), t) if side in ("left", "right") else (t, np.full_like(t, fixed))
        _, sx, sy = spline.value_and_gradient(xq, yq)
        tx = targets[f"sx_{side}"](t) if f"sx_{side}" in targets else sx
        ty = targets[f"sy_{side}"](t) if f"sy_{side}" in targets else sy
        ns = np.stack([-sx, -sy, np.ones_like(sx)], axis=-1)
        nt = np.stack(np.broadcast_arrays(-np.asarray(tx, float), -np.asarray(ty, float), 1.0), axis=-1)
        # arctan2 of |ns × nt| and ns · nt: accurate for tiny angles too
        cos = np.sum(ns * nt, axis=-1)
        sin = np.linalg.norm(np.cross(ns, nt), axis=-1)
        out[side] = float(np.arctan2(sin, cos).max())
    return out
