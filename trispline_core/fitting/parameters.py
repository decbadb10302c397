"""Parameters of a grid of points: the ``(u, v)`` over which a vector spline passes through them.

A grid of points ``P[i, j]`` of shape ``(m+1, n+1, d)`` (d = 3 for a surface in space)
becomes a surface by fitting each coordinate as a function of ``(u_i, v_j)``:
``TriSpline(u, v, P, ...)``.  :func:`grid_parameters` gives the usual choices of
``u`` and ``v`` (Piegl & Tiller, *The NURBS Book*, §9.2.5: parameters of every
column averaged over the columns, and likewise for rows).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from .._validation import as_float_array, check_choice

__all__ = ["grid_parameters", "PARAMETER_KINDS"]

#: Values of ``kind``: the exponent of the chord lengths (1, ½, 0).
PARAMETER_KINDS = {"chord": 1.0, "centripetal": 0.5, "uniform": 0.0}


def _direction(points: np.ndarray, exponent: float, axis_name: str, index_name: str) -> np.ndarray:
    """Averaged parameters along axis 0 of ``points`` (lines along axis 1 are averaged)."""
    rows = points.shape[0]
    steps = np.linalg.norm(np.diff(points, axis=0), axis=-1)  # (rows-1, lines)
    lengths = steps.sum(axis=0)
    scale = float(np.abs(points).max()) or 1.0
    collapsed = lengths <= 1e-14 * scale  # a pole: every point equal
    if collapsed.all():
        raise ValueError(
            f"`points` do not move along {axis_name}: every line of nodes along it is a "
            "single repeated point, so there is no parameter to measure"
        )
    live = steps[:, ~collapsed]
    small = live <= 1e-12 * lengths[~collapsed]
    if small.any():
        r, c = np.argwhere(small)[0]
        line = int(np.flatnonzero(~collapsed)[c])
        a, b = ((r, line), (r + 1, line)) if axis_name == "u" else ((line, r), (line, r + 1))
        raise ValueError(
            f"`points[{a[0]}, {a[1]}]` and `points[{b[0]}, {b[1]}]` coincide (consecutive "
            f"nodes along {axis_name}, {index_name} = {r} and {r + 1}): a surface cannot pass through "
            "one point twice at two parameters; "
            "remove the repeated node, or collapse the whole line to a single point (a pole)"
        )
    if exponent == 0.0:
        t = np.linspace(0.0, 1.0, rows)
    else:
        w = live**exponent
        cum = np.vstack([np.zeros((1, w.shape[1])), np.cumsum(w, axis=0)])
        t = (cum / cum[-1]).mean(axis=1)
        t[0], t[-1] = 0.0, 1.0
    return t


def grid_parameters(points: ArrayLike, kind: str = "chord") -> tuple[np.ndarray, np.ndarray]:
    """Node parameters ``(u, v)`` of a grid of points, increasing from 0 to 1.

    Parameters
    ----------
    points : (m+1, n+1, d) array_like
        The points, ``points[i, j]`` at node ``(i, j)``; ``d >= 2`` (3 for a surface
        in space).  A closed direction repeats its first row (column) as the last.
    kind : {'chord', 'centripetal', 'uniform'}, optional
        ``'chord'`` (default): steps proportional to the distance between consecutive
        points (chord length); ``'centripetal'``: to its square root (Lee 1989; follows
        sharp turns more calmly); ``'uniform'``: equal steps.  Each line of nodes gives
        its own normalised parameters and ``u`` (``v``) is their mean over the lines
        (Piegl & Tiller, §9.2.5).

    Returns
    -------
    u : (m+1,) ndarray
    v : (n+1,) ndarray

    Raises
    ------
    ValueError
        Consecutive points that coincide within a line (the message names them); a
        line whose points are all equal (a pole, e.g. the tip of a sphere) is left
        out of the mean instead.  Such a row of the surface then has a degenerate
        edge, which the exact B-rep of the CAD side refuses.

    Examples
    --------
    >>> import numpy as np
    >>> from trispline_core import grid_parameters
    >>> s = np.array([0.0, 1.0, 3.0])                       # steps 1 and 2 along u
    >>> P = np.stack(np.broadcast_arrays(s[:, None], np.array([0.0, 1.0])[None, :], 0.0), axis=-1)
    >>> u, v = grid_parameters(P)
    >>> np.round(u, 6).tolist(), v.tolist()
    ([0.0, 0.333333, 1.0], [0.0, 1.0])
    """
    exponent = PARAMETER_KINDS[check_choice(kind, "kind", tuple(PARAMETER_KINDS))]
    p = as_float_array(points, "points")
    if p.ndim != 3 or p.shape[2] < 2 or p.shape[0] < 2 or p.shape[1] < 2:
        raise ValueError(
            f"`points` must have shape (m+1, n+1, d) with m, n >= 1 and d >= 2 (e.g. 3 for "
            f"points in space), got {p.shape}"
        )
    bad = np.argwhere(~np.isfinite(p))
    if bad.size:
        i, j, c = bad[0]
        raise ValueError(f"`points` must be finite; points[{i}, {j}, {c}] = {p[i, j, c]}")
    u = _direction(p, exponent, "u", "i")
    v = _direction(np.swapaxes(p, 0, 1), exponent, "v", "j")
    return u, v
