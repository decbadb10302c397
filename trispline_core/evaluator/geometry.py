"""Geometry of a fitted spline that CAD needs and OpenCascade does not: control points, volumes, sampling.

Everything here is exact arithmetic on the patches of a :class:`~.spline.TriSpline`
(numpy only); the CAD side of the project turns the results into OCC curves,
faces and solids.

* :func:`refined_axis`         — the nodes with every interval cut into equal parts (sampling);
* :func:`edge_ordinates`       — the Bézier ordinates of every grid edge's cubic;
* :func:`edge_control_points`  — the same edges' 3-D control points ``(x, y, z)``;
* :func:`patch_control_points` — every triangle's cubic as a bicubic Bézier net in space;
* :func:`solid_volume`         — the exact volume between a height field and a plane below it;
* :func:`enclosed_volume`      — the exact volume inside a surface closed in both directions.
"""

from __future__ import annotations

import operator

import numpy as np

from ..scheme.patches import BB_INDICES
from .spline import TriSpline

__all__ = [
    "refined_axis",
    "edge_ordinates",
    "edge_control_points",
    "patch_control_points",
    "solid_volume",
    "enclosed_volume",
]

_BB = {abc: r for r, abc in enumerate(BB_INDICES)}
#: Ordinates of an edge's cubic, from node a to node b of a triangle, t = 0..3.
_EDGE_01 = [_BB[3 - t, t, 0] for t in range(4)]
_EDGE_12 = [_BB[0, 3 - t, t] for t in range(4)]
_EDGE_02 = [_BB[3 - t, 0, t] for t in range(4)]


def refined_axis(nodes, samples: int) -> np.ndarray:
    """The nodes with every interval cut into ``samples`` equal sub-intervals.

    Parameters
    ----------
    nodes : (p+1,) array_like
        Strictly increasing nodes.
    samples : int
        Sub-intervals per interval, ``>= 1``.

    Returns
    -------
    (p * samples + 1,) ndarray
        Contains every node exactly (``out[::samples] == nodes``).

    Examples
    --------
    >>> refined_axis(np.array([0.0, 1.0, 3.0]), 2).tolist()
    [0.0, 0.5, 1.0, 2.0, 3.0]
    """
    nodes = np.asarray(nodes, dtype=float)
    if isinstance(samples, (bool, np.bool_)):
        raise TypeError(f"`samples` must be an integer >= 1, got {samples!r}")
    try:
        samples = operator.index(samples)
    except TypeError:
        raise TypeError(f"`samples` must be an integer >= 1, got {samples!r}") from None
    if samples < 1:
        raise ValueError(f"`samples` must be an integer >= 1, got {samples}")
    steps = np.diff(nodes)
    fractions = np.arange(samples) / samples
    inner = nodes[:-1, None] + steps[:, None] * fractions[None, :]
    return np.concatenate([inner.ravel(), nodes[-1:]])


def edge_ordinates(b: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Bézier ordinates of every grid edge's cubic, from the triangles' ordinates ``b``.

    Parameters
    ----------
    b : (m, n, 2, 10) or (m, n, 2, 10, d) ndarray
        :meth:`TriSpline.bezier_ordinates`.

    Returns
    -------
    horizontal : (m, n+1, 4) ndarray
        The edge from node ``(i, j)`` to ``(i+1, j)``.
    vertical : (m+1, n, 4) ndarray
        The edge from node ``(i, j)`` to ``(i, j+1)``.
    diagonal : (m, n, 4) ndarray
        The edge from node ``(i, j)`` to ``(i+1, j+1)``.

    Vector values add their last axis ``d`` to each.  Since S is C⁰, the two
    triangles along an interior edge give the same ordinates; the ones of the
    triangle below (left of) the edge are taken.
    """
    m, n = b.shape[:2]
    tail = b.shape[4:]
    hz = np.empty((m, n + 1, 4) + tail)
    hz[:, :n] = np.take(b[:, :, 1], _EDGE_01, axis=2)  # bottom edge of triangle II
    hz[:, n] = np.take(b[:, n - 1, 0], _EDGE_12, axis=1)  # top edge of triangle I, last row
    vz = np.empty((m + 1, n, 4) + tail)
    vz[:m] = np.take(b[:, :, 0], _EDGE_01, axis=2)  # left edge of triangle I
    vz[m] = np.take(b[m - 1, :, 1], _EDGE_12, axis=1)  # right edge of triangle II, last column
    return hz, vz, np.take(b[:, :, 0], _EDGE_02, axis=2)


def edge_control_points(spline: TriSpline) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """3-D control points of every grid edge's cubic of a height field: :func:`edge_ordinates` with x and y.

    Returns ``(horizontal (m, n+1, 4, 3), vertical (m+1, n, 4, 3), diagonal (m, n, 4, 3))``;
    x and y are linear along each edge, so their control values are the thirds of the edge.
    """
    x, y = spline.x, spline.y
    hz, vz, dz = edge_ordinates(spline.bezier_ordinates())
    t = np.arange(4) / 3.0
    xt = x[:-1, None] + np.diff(x)[:, None] * t  # (m, 4)
    yt = y[:-1, None] + np.diff(y)[:, None] * t  # (n, 4)
    horiz = np.stack(np.broadcast_arrays(xt[:, None, :], y[None, :, None], hz), axis=-1)
    vert = np.stack(np.broadcast_arrays(x[:, None, None], yt[None, :, :], vz), axis=-1)
    diag = np.stack(np.broadcast_arrays(xt[:, None, :], yt[None, :, :], dz), axis=-1)
    return horiz, vert, diag


def patch_control_points(spline: TriSpline) -> np.ndarray:
    """Each triangle's cubic of a height field as a bicubic Bézier net in space, ``(m, n, 2, 4, 4, 3)``.

    ``[i, j, tri, p, q]`` is pole ``(x_i + h p/3, y_j + k q/3, c_pq)`` with ``c`` from
    :meth:`TriSpline.bicubic_control_points` (a vector spline's own control points
    are that method's result itself).
    """
    x, y = spline.x, spline.y
    t = np.arange(4) / 3.0
    xt = x[:-1, None] + np.diff(x)[:, None] * t
    yt = y[:-1, None] + np.diff(y)[:, None] * t
    z = spline.bicubic_control_points()
    xs = xt[:, None, None, :, None]
    ys = yt[None, :, None, None, :]
    return np.stack(np.broadcast_arrays(xs, ys, z), axis=-1)


def solid_volume(spline: TriSpline, base: float) -> float:
    """Exact volume between the height field ``z = S(x, y)`` and the plane ``z = base`` below it.

    ``∫∫ S dx dy − base · area`` (:meth:`TriSpline.integral`): the volume of the
    solid with the surface on top, vertical walls and a flat base at ``z = base``.
    ``base`` is not checked against the surface (below it the result is the solid's
    volume; elsewhere a signed volume).
    """
    if not isinstance(spline, TriSpline):
        raise TypeError(f"`spline` must be a TriSpline, got {type(spline).__name__}")
    if spline.value_shape:
        raise ValueError(
            f"`spline` has vector values (value shape {spline.value_shape}): a solid down to a "
            "base needs a height field z = S(x, y); for a surface closed in both directions use "
            "enclosed_volume"
        )
    x0, x1, y0, y1 = spline.bounds
    return spline.integral() - float(base) * (x1 - x0) * (y1 - y0)


def enclosed_volume(spline: TriSpline) -> float:
    """Exact signed volume ``(1/3) ∬ S · (S_u × S_v) du dv`` enclosed by a closed vector spline.

    Parameters
    ----------
    spline : TriSpline
        Values of 3 components (a surface through a grid of 3-D points), closed in
        both directions (``periodic=(True, True)``).

    Returns
    -------
    float
        Positive when ``S_u × S_v`` points outwards.

    Notes
    -----
    The integrand is a polynomial of degree 7 on each triangle, integrated exactly
    by a collapsed (Duffy) 5 × 5 Gauss rule.
    """
    if not isinstance(spline, TriSpline):
        raise TypeError(f"`spline` must be a TriSpline, got {type(spline).__name__}")
    if spline.value_shape != (3,):
        raise ValueError(
            "`spline` must have values of 3 components (a surface through a grid of points of "
            f"shape (m+1, n+1, 3)); this one has value shape {spline.value_shape}: the volume "
            "under a height field down to a base is solid_volume(spline, base)"
        )
    if not all(spline.periodic):
        raise ValueError(
            f"the enclosed volume needs a surface closed in both directions; this one has "
            f"periodic={spline.periodic}: fit it with periodic=(True, True)"
        )
    g, w = np.polynomial.legendre.leggauss(5)
    g, w = 0.5 * (g + 1), 0.5 * w
    a, c = np.meshgrid(g, g, indexing="ij")
    wa = np.outer(w, w) * (1 - a)  # Duffy: (s, t) = (a, c (1 − a)) on s + t <= 1
    s, t = a.ravel(), (c * (1 - a)).ravel()
    wa = wa.ravel()
    total = 0.0
    x, y = spline.x, spline.y
    for tri in (0, 1):
        # triangle I: u = s, v = s + t (v >= u); triangle II: v = s, u = s + t
        for i in range(len(x) - 1):
            h = x[i + 1] - x[i]
            ku = y[:-1, None] + np.diff(y)[:, None] * ((s + t) if tri == 0 else s)[None, :]
            uu = x[i] + h * (s if tri == 0 else s + t)
            U = np.broadcast_to(uu, ku.shape)
            val, du, dv = spline.value_and_gradient(U, ku)
            cross = np.cross(du, dv)
            jac = h * np.diff(y)[:, None]  # du dv = h k ds dt for both triangles
            total += float(np.sum(np.einsum("...c,...c->...", val, cross) * wa * jac))
    return total / 3.0
