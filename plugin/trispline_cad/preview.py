"""Pictures of a spline surface: shaded previews, zebra stripes, curvature maps, contours.

Everything is drawn from the exact evaluation interface of the surface (values,
gradients and the piecewise second derivatives), never from a faceted mesh, so a
picture shows the smoothness the mathematics has: a C¹ seam gives continuous zebra
stripes (they may turn a corner there), a C⁰ seam breaks them, and the curvature
maps show the jumps of the second derivatives across the edges of the triangles.

Figures are built on the Agg backend directly (``matplotlib.figure.Figure`` with
``FigureCanvasAgg``); no pyplot state and no display are touched.

>>> from trispline_cad.preview import render, STYLES            # doctest: +SKIP
>>> fig = render(spline, "bump.png", style="zebra")             # doctest: +SKIP

Any object with the evaluation interface of :class:`trispline_core.TriSpline`
can be drawn: attributes ``x`` and ``y`` (the node axes), ``__call__(xq, yq,
nu=(a, b))`` and ``value_and_gradient(xq, yq)``.  :func:`c0_twin` makes such an
object that is deliberately only C⁰, for comparisons.

Finished parts are drawn too, in the shaded style: an OCC ``TopoDS_Shape``, a
CadQuery ``Workplane`` or ``Shape``, a build123d ``Part``/``Shape`` or
``BuildPart`` (after a hole, a shell, a fillet …).  They are tessellated with
OCC's ``BRepMesh_IncrementalMesh`` on a copy of the shape (the part is not
touched) and drawn as lit, height-coloured triangles, faces turned away from
the viewer left out; see :func:`part_triangles`.
"""

from __future__ import annotations

import math
import numbers
import os
import sys
from typing import Any

import numpy as np
from matplotlib import colormaps
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.cm import ScalarMappable
from matplotlib.collections import LineCollection
from matplotlib.colors import Normalize
from matplotlib.figure import Figure
from matplotlib.image import NonUniformImage
from matplotlib.ticker import MaxNLocator
from numpy.typing import ArrayLike

from trispline_core import TriSpline
from trispline_core.evaluator.geometry import refined_axis

from .outputs import atomic_output, check_destination
from .shapes import SHAPE_KINDS, occ_shape, shape_or_mesh

__all__ = ["render", "STYLES", "zebra_image", "curvature", "c0_twin", "C0Twin", "part_triangles", "MAX_DRAWN_TRIANGLES"]

#: The picture styles of :func:`render`.
#:
#: * ``"shaded"``    — 3-D surface lit with the exact normals, colour = height;
#: * ``"zebra"``     — plan view of stripes of the exact unit normal (C¹ test);
#: * ``"curvature"`` — plan views of the mean and the Gaussian curvature;
#: * ``"contours"``  — plan view of filled contours and contour lines of S.
STYLES = ("shaded", "zebra", "curvature", "contours")

# default samples per cell: (target samples along the longer axis, most per cell)
_DEFAULT_SAMPLING = {"shaded": (100, 8), "zebra": (640, 48), "curvature": (320, 24), "contours": (240, 16)}
# most samples along one axis (per style); beyond it the axis is sampled uniformly
_MAX_SAMPLES = {"shaded": 161, "zebra": 2049, "curvature": 1025, "contours": 1025}
_MAX_GRID_LINES = 64  # cells per side up to which the triangles are drawn
#: Most triangles of a mesh :func:`render` draws (matplotlib: about 3 s per 400 000 drawn).
MAX_DRAWN_TRIANGLES = 2_000_000


# --------------------------------------------------------------------------- checks


def _has_surface_interface(spline) -> bool:
    return callable(spline) and all(hasattr(spline, name) for name in ("x", "y", "value_and_gradient"))


def _check_surface(spline) -> tuple[np.ndarray, np.ndarray]:
    """The node axes of ``spline``; TypeError if it lacks the evaluation interface."""
    missing = [name for name in ("x", "y", "value_and_gradient") if not hasattr(spline, name)]
    if missing or not callable(spline):
        what = ", ".join(missing) if missing else "__call__"
        raise TypeError(
            f"`spline` must have the evaluation interface of TriSpline (x, y, "
            f"__call__(xq, yq, nu=), value_and_gradient); {type(spline).__name__} "
            f"lacks {what} (render also draws finished parts: {SHAPE_KINDS}, or a "
            "trimesh.Trimesh)"
        )
    if getattr(spline, "value_shape", ()):
        raise ValueError(
            f"`spline` has vector values (value shape {spline.value_shape}): it is a surface "
            "through 3-D points, which render draws as its B-rep, "
            "render(make_point_shell(spline)); the spline styles take a height field z = S(x, y)"
        )
    x = np.asarray(spline.x, dtype=float)
    y = np.asarray(spline.y, dtype=float)
    for name, t in (("x", x), ("y", y)):
        if t.ndim != 1 or t.size < 2 or not np.all(np.diff(t) > 0):
            raise ValueError(
                f"`spline.{name}` must be a strictly increasing 1-D axis of at least 2 nodes; got shape {t.shape}"
            )
    return x, y


def _positive_int(value, name: str) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise TypeError(f"`{name}` must be a positive integer, got {value!r}")
    if value < 1:
        raise ValueError(f"`{name}` must be a positive integer, got {value!r}")
    return int(value)


def _check_size(size) -> tuple[int, int]:
    try:
        w, h = size
    except (TypeError, ValueError):
        raise ValueError(f"`size` must be (width, height) in pixels, got {size!r}") from None
    for v in (w, h):
        if isinstance(v, bool) or not isinstance(v, numbers.Integral) or not 16 <= v <= 8192:
            raise ValueError(f"`size` must be two integers between 16 and 8192 pixels, got {size!r}")
    return int(w), int(h)


def _check_path(path):
    """``path`` as a ``pathlib.Path`` to a ``.png`` file in an existing, writable directory (or None)."""
    return None if path is None else check_destination(path, (".png",))[0]


# --------------------------------------------------------------------------- sampling


def _sample_axis(nodes: np.ndarray, per_cell: int, cap: int) -> np.ndarray:
    """``per_cell`` samples per cell including every node; uniform if above ``cap``."""
    if (nodes.size - 1) * per_cell + 1 > cap:
        return np.linspace(nodes[0], nodes[-1], cap)
    return refined_axis(nodes, per_cell)


def _default_per_cell(x: np.ndarray, y: np.ndarray, style: str) -> int:
    target, most = _DEFAULT_SAMPLING[style]
    return int(min(most, max(1, math.ceil(target / max(x.size - 1, y.size - 1)))))


def _sample_grid(spline, style: str, samples):
    x, y = _check_surface(spline)
    per_cell = _default_per_cell(x, y, style) if samples is None else _positive_int(samples, "samples")
    cap = _MAX_SAMPLES[style]
    return _sample_axis(x, per_cell, cap), _sample_axis(y, per_cell, cap)


def _unit_normals(sx: np.ndarray, sy: np.ndarray) -> np.ndarray:
    """Unit upward normals ``(-Sx, -Sy, 1)/|.|`` of z = S(x, y), stacked last."""
    q = np.sqrt(1.0 + sx * sx + sy * sy)
    return np.stack([-sx / q, -sy / q, 1.0 / q], axis=-1)


# --------------------------------------------------------------------------- measures


def curvature(spline, xq, yq) -> tuple[np.ndarray, np.ndarray]:
    """Mean and Gaussian curvature of the graph z = S(x, y), from exact derivatives.

    Parameters
    ----------
    spline : TriSpline or an object with its evaluation interface
    xq, yq : array_like
        Points; they broadcast together.

    Returns
    -------
    H, K : ndarray of the broadcast shape
        Mean curvature (positive where the surface is convex seen from below,
        i.e. for a valley) and Gaussian curvature.

    Notes
    -----
    With g = 1 + Sx² + Sy²::

        H = ((1 + Sy²) Sxx − 2 Sx Sy Sxy + (1 + Sx²) Syy) / (2 g^{3/2})
        K = (Sxx Syy − Sxy²) / g²

    The spline is only C¹: its second derivatives, hence H and K, jump across
    the edges of the triangles; on an edge the evaluator's side convention is used.
    """
    _check_surface(spline)
    _, sx, sy = spline.value_and_gradient(xq, yq)
    sxx = spline(xq, yq, nu=(2, 0))
    sxy = spline(xq, yq, nu=(1, 1))
    syy = spline(xq, yq, nu=(0, 2))
    g = 1.0 + sx * sx + sy * sy
    H = ((1 + sy * sy) * sxx - 2 * sx * sy * sxy + (1 + sx * sx) * syy) / (2 * g**1.5)
    K = (sxx * syy - sxy * sxy) / (g * g)
    return H, K


def _direction_vector(direction) -> np.ndarray:
    if isinstance(direction, numbers.Real) and not isinstance(direction, bool):
        a = math.radians(float(direction))
        return np.array([math.cos(a), math.sin(a), 0.0])
    d = np.asarray(direction, dtype=float) if not isinstance(direction, (str, bytes)) else None
    if d is None or d.shape != (3,) or not np.all(np.isfinite(d)) or not np.linalg.norm(d) > 0:
        raise ValueError(
            f"`direction` must be an angle in degrees (a light direction in the "
            f"xy-plane) or a non-zero 3-vector, got {direction!r}"
        )
    return d / np.linalg.norm(d)


def zebra_image(
    spline, *, samples_per_cell: int | None = None, stripes: int = 12, direction: Any = 0.0
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Zebra stripes of the exact unit normal, sampled on a plan-view grid.

    The stripe value at a point is ``cos(2π N n·d / (hi − lo)) >= 0`` with n
    the exact unit normal (from the gradient), d a fixed light direction, N =
    ``stripes`` and ``[lo, hi]`` the range of n·d over the samples.  A stripe
    follows a level line of n·d, so a C¹ seam (continuous normal) keeps every stripe
    continuous and at most turns it, while a seam where the slope jumps breaks the
    stripes.

    Parameters
    ----------
    spline : TriSpline or an object with its evaluation interface
    samples_per_cell : int, optional
        Samples per cell along each axis; the node lines are always sampled.
        Default: enough for about 640 samples along the longer axis, at most 48 per
        cell (above 2049 samples per axis the axis is sampled uniformly instead).
    stripes : int, optional
        Number of black/white stripe pairs over the range of n·d (default 12).
    direction : float or (3,) array_like, optional
        Light direction d: an angle in degrees of a horizontal direction (0 = +x,
        the default: stripes follow level lines of n_x), or a 3-vector.

    Returns
    -------
    X : (p,) ndarray, Y : (q,) ndarray
        Sample abscissae and ordinates.
    image : (p, q) ndarray
        1.0 on white stripes, 0.0 on black; ``image[a, b]`` is at ``(X[a], Y[b])``.
    """
    x, y = _check_surface(spline)
    stripes = _positive_int(stripes, "stripes")
    d = _direction_vector(direction)
    if samples_per_cell is None:
        per_cell = _default_per_cell(x, y, "zebra")
    else:
        per_cell = _positive_int(samples_per_cell, "samples_per_cell")
    X = _sample_axis(x, per_cell, _MAX_SAMPLES["zebra"])
    Y = _sample_axis(y, per_cell, _MAX_SAMPLES["zebra"])
    _, sx, sy = spline.value_and_gradient(X[:, None], Y[None, :])
    f = _unit_normals(sx, sy) @ d
    lo, hi = float(np.nanmin(f)), float(np.nanmax(f))
    span = hi - lo if hi - lo > 1e-12 else 1.0
    # phase 0 at n·d = 0, so flat regions (and symmetry lines) sit mid-stripe
    image = (np.cos(2 * np.pi * stripes * f / span) >= 0).astype(float)
    return X, Y, image


# --------------------------------------------------------------------------- the C⁰ twin


class C0Twin(TriSpline):
    """A spline with other cell twists than its fit: continuous, in general not C¹.

    Made by :func:`c0_twin` from node parameters (``TriSpline(x, y, z, sx, sy, sxy)``): the node
    values and slopes of ``base`` with other twists S11(i, j).  Only the twist
    term ``h k S11(i, j) φ10`` of each cell changes; φ10 vanishes with its
    gradient at the three nodes, so the surface still interpolates the same
    values and slopes, but the C¹ conditions (5)–(7) of the paper fail and the
    gradient jumps along the edges (most in their middles).

    Attributes
    ----------
    base : TriSpline
        The spline the twin was made from.
    (and those of :class:`~trispline_core.TriSpline`)
    """

    base: TriSpline

    def __repr__(self) -> str:
        return f"C0Twin({self.base!r})"


def c0_twin(spline, twists: Any = 0.0) -> C0Twin:
    """A deliberately C⁰ surface on the same data: ``spline`` with other cell twists.

    Parameters
    ----------
    spline : TriSpline
        Needs the node parameters ``z``, ``sx``, ``sy``, ``sxy`` (shape
        ``(m+1, n+1)``) and the evaluation interface; not itself a twin.
    twists : float or (m, n) array_like, optional
        The twists S11(i, j) of the cells in the twin (default 0: every twist
        dropped, a common mistake).  Where they differ from the recursion's the
        twin's gradient jumps across the cell's edges.

    Returns
    -------
    C0Twin
        A :class:`~trispline_core.TriSpline` (built from node parameters) with
        the same values and slopes at every node.

    Examples
    --------
    >>> import numpy as np
    >>> from trispline_core import TriSpline
    >>> x = y = np.linspace(0, 1, 5)
    >>> s = TriSpline(x, y, np.sin(3 * x[:, None]) * np.cos(2 * y[None, :]))
    >>> t = c0_twin(s)
    >>> bool(np.allclose(t(x[:, None], y[None, :]), s.z))            # same node values
    True
    >>> left, right = t.value_and_gradient([0.5 - 1e-9, 0.5 + 1e-9], [0.6, 0.6])[1]
    >>> bool(abs(left - right) > 1e-3)                               # slope breaks on x = 0.5
    True
    """
    x, y = _check_surface(spline)
    if isinstance(spline, C0Twin):
        raise TypeError(
            "`spline` is already a C0Twin; make the twin from the fitted spline (its `.base`), "
            "whose node twists `sxy` are those of the fit"
        )
    parameters = [getattr(spline, name, None) for name in ("z", "sx", "sy", "sxy")]
    if any(p is None or np.shape(p) != (x.size, y.size) for p in parameters):
        raise TypeError(
            f"`spline` must carry the node values `z`, slopes `sx`, `sy` and twists `sxy` of "
            f"shape {(x.size, y.size)}; {type(spline).__name__} does not"
        )
    try:
        new = np.broadcast_to(np.asarray(twists, dtype=float), (x.size - 1, y.size - 1))
    except (TypeError, ValueError):
        raise ValueError(
            f"`twists` must be a number or an array of shape {(x.size - 1, y.size - 1)} "
            f"(one per cell), got {np.shape(twists)}"
        ) from None
    if not np.all(np.isfinite(new)):
        raise ValueError("`twists` must be finite")
    z, sx, sy, sxy = (np.array(p, dtype=float) for p in parameters)
    sxy[:-1, :-1] = new
    twin = C0Twin(x, y, z, sx, sy, sxy)
    twin.base = spline
    return twin


# --------------------------------------------------------------------------- drawing


def _grid_segments(x, y, show_grid):
    """Cell edges and diagonals as 2-D segments (or none for big grids)."""
    if not show_grid or max(x.size, y.size) - 1 > _MAX_GRID_LINES:
        return [], []
    x0, x1, y0, y1 = x[0], x[-1], y[0], y[-1]
    edges = [((xi, y0), (xi, y1)) for xi in x] + [((x0, yj), (x1, yj)) for yj in y]
    diagonals = [((x[i], y[j]), (x[i + 1], y[j + 1])) for i in range(x.size - 1) for j in range(y.size - 1)]
    return edges, diagonals


def _plan_axes(ax, spline, show_grid, title, colour="k"):
    x, y = np.asarray(spline.x, float), np.asarray(spline.y, float)
    ax.set_xlim(x[0], x[-1])
    ax.set_ylim(y[0], y[-1])
    ratio = (x[-1] - x[0]) / (y[-1] - y[0])
    ax.set_aspect("equal" if 1 / 8 <= ratio <= 8 else "auto", adjustable="box")
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    if title:
        ax.set_title(title, fontsize=10)
    edges, diagonals = _grid_segments(x, y, show_grid)
    if edges:
        faint = min(1.0, max(0.3, 16 / max(x.size - 1, y.size - 1)))  # fainter on dense grids
        ax.add_collection(LineCollection(edges, colors=colour, linewidths=0.4, alpha=0.35 * faint, zorder=3))
        ax.add_collection(LineCollection(diagonals, colors=colour, linewidths=0.3, alpha=0.2 * faint, zorder=3))
    return ax


def _colorbar(fig, mappable, ax, label):
    """A colour bar exactly as tall as the (equal-aspect) plan view beside it."""
    bar = fig.colorbar(mappable, cax=ax.inset_axes((1.04, 0.0, 0.05, 1.0)))
    bar.ax.set_title(label, fontsize=9)


def _image(ax, X, Y, values, cmap, norm):
    im = NonUniformImage(ax, interpolation="nearest", cmap=cmap, norm=norm, extent=(X[0], X[-1], Y[0], Y[-1]))
    im.set_data(X, Y, values.T)
    ax.add_image(im)
    return im


def _draw_zebra(fig, spline, samples, show_grid, title):
    X, Y, image = zebra_image(spline, samples_per_cell=samples)
    # grid in colour: black lines would vanish on the black stripes
    ax = _plan_axes(fig.subplots(), spline, show_grid, title or "zebra (exact normals)", "tab:red")
    _image(ax, X, Y, image, colormaps["gray"], Normalize(0, 1))


def _symmetric_norm(values, floor: float) -> Normalize:
    """Colours symmetric about 0, clipped at the 99.5th percentile of |values| (at least ``floor``)."""
    finite = np.abs(values[np.isfinite(values)])
    top = float(np.percentile(finite, 99.5)) if finite.size else 0.0
    top = max(top, floor)  # rounding noise of a flat surface stays white
    return Normalize(-top, top)


def _draw_curvature(fig, spline, samples, show_grid, title):
    X, Y = _sample_grid(spline, "curvature", samples)
    H, K = curvature(spline, X[:, None], Y[None, :])
    cmap = colormaps["RdBu_r"]
    extent = max(X[-1] - X[0], Y[-1] - Y[0])
    for ax, name, values, floor in zip(
        fig.subplots(1, 2), ("mean curvature H", "Gaussian curvature K"), (H, K), (1e-9 / extent, 1e-9 / extent**2)
    ):
        _plan_axes(ax, spline, show_grid, name)
        norm = _symmetric_norm(values, floor)
        _image(ax, X, Y, values, cmap, norm)
        _colorbar(fig, ScalarMappable(norm, cmap), ax, name.split()[-1])
    fig.suptitle(
        title or "curvature from exact second derivatives (colours clipped at the 99.5th percentile of |·|)", fontsize=9
    )


def _draw_contours(fig, spline, samples, show_grid, title):
    X, Y = _sample_grid(spline, "contours", samples)
    Z = spline(X[:, None], Y[None, :])
    ax = _plan_axes(fig.subplots(), spline, show_grid, title or "contours of S")
    lo, hi = float(np.nanmin(Z)), float(np.nanmax(Z))
    levels = MaxNLocator(nbins=16).tick_values(lo, hi) if hi > lo else np.array([lo - 0.5, lo + 0.5])
    filled = ax.contourf(X, Y, Z.T, levels=levels, cmap=colormaps["viridis"])
    ax.contour(X, Y, Z.T, levels=levels, colors="k", linewidths=0.4, alpha=0.6)
    _colorbar(fig, filled, ax, "z")


def _light(elev: float, azim: float) -> np.ndarray:
    """The light of the shaded views: from the viewer's upper left."""
    a, e = math.radians(azim + 40.0), math.radians(min(elev + 30.0, 80.0))
    return np.array([math.cos(e) * math.cos(a), math.cos(e) * math.sin(a), math.sin(e)])


def _eye(elev: float, azim: float) -> np.ndarray:
    """Unit vector from the scene towards the viewer."""
    e, a = math.radians(elev), math.radians(azim)
    return np.array([math.cos(e) * math.cos(a), math.cos(e) * math.sin(a), math.sin(e)])


def _shade(unit_normals: np.ndarray, light: np.ndarray) -> np.ndarray:
    """Brightness 0.35 … 1 of a lit (Lambert) surface with these unit normals."""
    return 0.35 + 0.65 * np.clip(unit_normals @ light, 0.0, 1.0)


def _shaded_axes(fig):
    return fig.add_axes((-0.03, -0.02, 0.9, 1.0), projection="3d", computed_zorder=False)


def _finish_shaded(fig, ax, span, elev, azim, norm, cmap, title):
    """Box, view, labels, the z colour bar and the title of a shaded view."""
    ax.set_box_aspect(tuple(span), zoom=1.05)
    ax.view_init(elev=elev, azim=azim)
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_zlabel("z")
    bar = fig.colorbar(ScalarMappable(norm, cmap), cax=fig.add_axes((0.91, 0.2, 0.022, 0.6)))
    bar.ax.set_title("z", fontsize=9)
    fig.suptitle(title, fontsize=10, y=0.97)


def _draw_shaded(fig, spline, samples, show_grid, title, view):
    elev, azim = (30.0, -60.0) if view is None else view
    X, Y = _sample_grid(spline, "shaded", samples)
    S, sx, sy = spline.value_and_gradient(X[:, None], Y[None, :])
    # colours from the exact normals at the centres of the sampling quads
    xc, yc = 0.5 * (X[1:] + X[:-1]), 0.5 * (Y[1:] + Y[:-1])
    Sc, sxc, syc = spline.value_and_gradient(xc[:, None], yc[None, :])
    normals = _unit_normals(sxc, syc)
    span = np.array([X[-1] - X[0], Y[-1] - Y[0], 0.0])
    zlo, zhi = float(np.nanmin(S)), float(np.nanmax(S))
    span[2] = min(max(zhi - zlo, 0.25 * span[:2].max()), span[:2].max())
    light = _light(elev, azim)
    scale = np.array([1.0, 1.0, 1.0]) / np.maximum(span, 1e-300) * span.max()
    n_box = normals / scale  # normals of the stretched picture
    n_box /= np.linalg.norm(n_box, axis=-1, keepdims=True)
    shade = _shade(n_box, light)
    norm = Normalize(zlo, zhi if zhi > zlo else zlo + 1.0)
    cmap = colormaps["viridis"]
    colours = np.ones(S.shape + (4,))
    colours[:-1, :-1, :3] = cmap(norm(Sc))[..., :3] * shade[..., None]

    ax = _shaded_axes(fig)
    XX, YY = np.meshgrid(X, Y, indexing="ij")
    ax.plot_surface(
        XX,
        YY,
        S,
        facecolors=colours,
        rcount=X.size,
        ccount=Y.size,
        shade=False,
        linewidth=0,
        antialiased=False,
        zorder=1,
    )
    lines = _surface_lines(spline, show_grid, _eye(elev, azim) / scale)
    if lines is not None:
        from mpl_toolkits.mplot3d.art3d import Line3DCollection

        ax.add_collection3d(Line3DCollection(lines, colors="k", linewidths=0.35, alpha=0.35, zorder=2))
    _finish_shaded(fig, ax, span, elev, azim, norm, cmap, title or "shaded (exact normals)")


def _surface_lines(spline, show_grid, eye):
    """Cell edges and diagonals lifted onto the surface, back-facing pieces removed.

    Returns an ``(N, 2, 3)`` array of short segments, or None.
    """
    x, y = np.asarray(spline.x, float), np.asarray(spline.y, float)
    if not show_grid or max(x.size, y.size) - 1 > _MAX_GRID_LINES:
        return None
    pieces = 8  # segments per cell side
    m, n = x.size - 1, y.size - 1
    ty = refined_axis(y, pieces)
    tx = refined_axis(x, pieces)
    t = np.linspace(0.0, 1.0, pieces + 1)
    groups = [
        np.broadcast_arrays(x[:, None], ty[None, :]),  # lines x = x_i
        np.broadcast_arrays(tx[None, :], y[:, None]),  # lines y = y_j
    ]
    i, j = np.meshgrid(np.arange(m), np.arange(n), indexing="ij")
    i, j = i.ravel(), j.ravel()
    groups.append((x[i, None] + np.diff(x)[i, None] * t, y[j, None] + np.diff(y)[j, None] * t))
    out = []
    for gx, gy in groups:
        Z, sx, sy = spline.value_and_gradient(gx, gy)
        facing = (_unit_normals(sx, sy) @ eye) > 0
        xyz = np.stack([gx, gy, Z], axis=-1)  # (L, P, 3)
        segs = np.stack([xyz[:, :-1], xyz[:, 1:]], axis=2)  # (L, P-1, 2, 3)
        keep = facing[:, :-1] & facing[:, 1:]
        out.append(segs[keep])
    segs = np.concatenate(out)
    return segs if len(segs) else None


_DRAW = {"zebra": _draw_zebra, "curvature": _draw_curvature, "contours": _draw_contours}


# --------------------------------------------------------------------------- finished parts


def part_triangles(
    part, deflection: float | None = None, angular_deflection: float = 0.25
) -> tuple[np.ndarray, np.ndarray]:
    """Triangles of a finished part's faces, outward, from OCC's tessellation.

    Parameters
    ----------
    part : TopoDS_Shape, CadQuery Workplane or Shape, build123d shape, part or builder
        The part (any form :func:`trispline_cad.shapes.occ_shape` takes); a copy of its
        topology is meshed (``BRepMesh_IncrementalMesh``), so the part itself gains no
        triangulation.
    deflection : float, optional
        Linear deflection; default 1/500 of the bounding-box diagonal.
    angular_deflection : float, optional
        Angular deflection in radians (default 0.25: a full circle in about 26 pieces).

    Returns
    -------
    corners : (T, 3, 3) ndarray
        The triangles' corners, counter-clockwise seen from outside the part (the
        faces' orientation is applied).
    normals : (T, 3) ndarray
        Their unit normals (zero for degenerate triangles).

    Raises
    ------
    TypeError
        If ``part`` is not a shape.
    ValueError
        If it is null, empty or has no faces.
    """
    from OCP.Bnd import Bnd_Box
    from OCP.BRepBndLib import BRepBndLib
    from OCP.BRepBuilderAPI import BRepBuilderAPI_Copy

    from .files import face_triangulations

    shape = occ_shape(part, "part", "to draw")
    box = Bnd_Box()
    BRepBndLib.Add_s(shape, box)
    if box.IsVoid():
        raise ValueError("`part` has no geometry to draw")
    x0, y0, z0, x1, y1, z1 = box.Get()
    if deflection is None:
        deflection = math.dist((x0, y0, z0), (x1, y1, z1)) / 500 or 1e-3
    copy = BRepBuilderAPI_Copy(shape, False, False).Shape()  # new topology, shared geometry
    pieces = [
        nodes[corners] for nodes, corners in face_triangulations(copy, deflection, angular_deflection) if len(corners)
    ]
    if not pieces:
        raise ValueError("`part` has no faces to draw")
    triangles = np.concatenate(pieces)
    return triangles, _triangle_normals(triangles)


def _triangle_normals(triangles: np.ndarray) -> np.ndarray:
    """Unit normals of ``(T, 3, 3)`` triangles by the right-hand rule (zero if degenerate)."""
    normals = np.cross(triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0])
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    np.divide(normals, length, out=normals, where=length > 0)
    return normals


def _as_mesh(obj):
    """``obj`` if it is a trimesh.Trimesh (ValueError beyond :data:`MAX_DRAWN_TRIANGLES`), else None."""
    trimesh = sys.modules.get("trimesh")  # a mesh exists only if trimesh is loaded
    if trimesh is None or not isinstance(obj, trimesh.Trimesh):
        return None
    if len(obj.faces) > MAX_DRAWN_TRIANGLES:
        raise ValueError(
            f"`spline`: the mesh has {len(obj.faces):,} triangles, more than "
            f"MAX_DRAWN_TRIANGLES = {MAX_DRAWN_TRIANGLES:,} that a picture draws; draw the "
            "spline it was sampled from, or a coarser mesh"
        )
    return obj


def _split_long(
    triangles: np.ndarray, normals: np.ndarray, longest: float, budget: int = 200_000
) -> tuple[np.ndarray, np.ndarray]:
    """Cut triangles with an edge longer than ``longest`` into four (at the edge midpoints),
    repeatedly, while the count stays within ``budget``: a flat colour per small triangle
    follows the height across big planar faces, and the painter's sort of matplotlib's
    3-D axes orders small triangles right."""
    for _ in range(8):
        edges = np.linalg.norm(triangles - np.roll(triangles, -1, axis=1), axis=2).max(axis=1)
        long = edges > longest
        if not long.any() or len(triangles) + 3 * int(long.sum()) > budget:
            break
        a, b, c = (triangles[long, k] for k in range(3))
        ab, bc, ca = 0.5 * (a + b), 0.5 * (b + c), 0.5 * (c + a)
        quads = np.stack(
            [np.stack(t, axis=1) for t in ((a, ab, ca), (ab, b, bc), (ca, bc, c), (ab, bc, ca))], axis=1
        ).reshape(-1, 3, 3)
        triangles = np.concatenate([triangles[~long], quads])
        normals = np.concatenate([normals[~long], np.repeat(normals[long], 4, axis=0)])
    return triangles, normals


def _draw_shaded_part(fig, part, title, view):
    """The shaded view of a tessellated part or a mesh: true proportions, the spline view's
    light and colours (viridis by height), one flat colour per triangle; a solid's back faces are left
    out, an open surface shows both sides."""
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    elev, azim = (30.0, -60.0) if view is None else view
    mesh = _as_mesh(part)
    if mesh is not None:
        triangles = np.asarray(mesh.vertices, dtype=float)[np.asarray(mesh.faces)]
        triangles, normals = triangles, _triangle_normals(triangles)
    else:
        triangles, normals = part_triangles(part)
    lo, hi = triangles.reshape(-1, 3).min(axis=0), triangles.reshape(-1, 3).max(axis=0)
    span = np.maximum(hi - lo, 1e-3 * float((hi - lo).max()))
    facing = normals @ _eye(elev, azim)
    if _encloses(part, mesh):  # a solid: its back faces are hidden behind its front ones
        front = facing > 0
        triangles, normals = triangles[front], normals[front]
    else:  # an open surface: both sides can be seen, lit from the viewer's side
        normals = np.where((facing < 0)[:, None], -normals, normals)
    triangles, normals = _split_long(triangles, normals, float(span.max()) / 32)
    norm = Normalize(lo[2], hi[2] if hi[2] > lo[2] else lo[2] + 1.0)
    cmap = colormaps["viridis"]
    colours = np.ones((len(triangles), 4))
    colours[:, :3] = cmap(norm(triangles[:, :, 2].mean(axis=1)))[:, :3] * _shade(normals, _light(elev, azim))[:, None]
    ax = _shaded_axes(fig)
    ax.add_collection3d(
        Poly3DCollection(triangles, facecolors=colours, edgecolors="none", linewidths=0, antialiased=False, zorder=1)
    )
    centre = 0.5 * (lo + hi)
    half = 0.5 * span
    ax.set_xlim(centre[0] - half[0], centre[0] + half[0])
    ax.set_ylim(centre[1] - half[1], centre[1] + half[1])
    ax.set_zlim(centre[2] - half[2], centre[2] + half[2])
    _finish_shaded(
        fig,
        ax,
        span,
        elev,
        azim,
        norm,
        cmap,
        title or ("shaded (triangle mesh)" if mesh is not None else "shaded (tessellated B-rep)"),
    )


def _encloses(part, mesh) -> bool:
    """True for a closed mesh or a shape holding a solid (drawn front faces only)."""
    if mesh is not None:
        return bool(mesh.is_watertight)
    from OCP.TopAbs import TopAbs_SOLID
    from OCP.TopExp import TopExp_Explorer

    return TopExp_Explorer(occ_shape(part, "part", "to draw"), TopAbs_SOLID).More()


def _part(obj):
    """None for a spline (an object with the evaluation interface), else the part to draw: an OCC
    shape or a mesh (:func:`~trispline_cad.shapes.shape_or_mesh`); TypeError naming both kinds."""
    if _has_surface_interface(obj):
        return None
    try:
        part = shape_or_mesh(obj, "spline", "to draw")
    except TypeError:
        _check_surface(obj)  # not a part either: the spline interface's own TypeError
        raise
    return _as_mesh(part) or part


# --------------------------------------------------------------------------- public


def render(
    spline: Any,
    path: str | os.PathLike | None = None,
    *,
    style: str = "shaded",
    size: tuple[int, int] = (800, 600),
    dpi: float = 100,
    samples: int | None = None,
    show_grid: bool = True,
    view: tuple[float, float] | None = None,
    title: str | None = None,
    footprint: tuple[ArrayLike, ArrayLike] | None = None,
) -> Figure:
    """Draw a picture of the surface z = S(x, y), or of a finished part; optionally write it as a PNG.

    Parameters
    ----------
    spline : TriSpline, an object with its evaluation interface, or a finished part
        A surface: attributes ``x``, ``y`` (node axes), ``__call__(xq, yq, nu=)``
        and ``value_and_gradient(xq, yq)``.  A part: an OCC ``TopoDS_Shape``, a
        CadQuery ``Workplane`` (its shapes) or ``Shape``, a build123d ``Part``,
        ``Shape`` or ``BuildPart``, drawn ``"shaded"`` from its tessellation
        (:func:`part_triangles`) in true proportions; or a ``trimesh.Trimesh``
        (e.g. :func:`trispline_cad.mesh.to_mesh`'s solid) of at most
        :data:`MAX_DRAWN_TRIANGLES` triangles, drawn the same way.  ``samples``
        and ``show_grid`` apply to surfaces only.
    path : str or os.PathLike, optional
        Where to write the picture (a ``.png`` name in an existing directory).  It is
        written atomically: to a temporary file in the same directory, then moved in
        place, so an error leaves no partial file.
    style : {'shaded', 'zebra', 'curvature', 'contours'}, optional
        See :data:`STYLES`.
    size : (int, int), optional
        Width and height of the picture in pixels (the PNG has exactly this size).
    dpi : float, optional
        Dots per inch (scales text and lines relative to the picture).
    samples : int, optional
        Samples per cell along each axis (default: per style, fewer for big grids).
    show_grid : bool, optional
        Draw the cell edges and diagonals faintly (grids up to 64 cells per side).
    view : (float, float), optional
        ``(elevation, azimuth)`` in degrees for the shaded view (default (30, -60));
        the plan-view styles ignore it.
    title : str, optional
        Title of the picture.
    footprint : (x, y) array_like, optional
        Scattered data points: their footprint is drawn in an inset (plan view, at most
        :data:`MAX_FOOTPRINT_POINTS` of them), beside the outline of the spline's grid, so
        that where the surface has data and where it is filled can be seen.

    Returns
    -------
    matplotlib.figure.Figure
        On an Agg canvas; shows itself in a notebook.

    Examples
    --------
    >>> import numpy as np
    >>> from trispline_core import TriSpline
    >>> x = y = np.linspace(0, 1, 5)
    >>> s = TriSpline(x, y, np.cos(2 * x[:, None]) * np.sin(3 * y[None, :]))
    >>> fig = render(s, style="zebra", size=(320, 240), samples=4)
    >>> [round(float(v)) for v in fig.get_size_inches() * fig.dpi]
    [320, 240]
    """
    if not isinstance(style, str) or style not in STYLES:
        raise ValueError(f"unknown `style` {style!r}; choose one of {', '.join(STYLES)}")
    width, height = _check_size(size)
    if isinstance(dpi, bool) or not isinstance(dpi, numbers.Real) or not 10 <= dpi <= 1200:
        raise ValueError(f"`dpi` must be a number between 10 and 1200, got {dpi!r}")
    path = _check_path(path)
    part = _part(spline)
    if part is None:
        _check_surface(spline)
    elif style != "shaded":
        raise ValueError(
            f"`style` {style!r} needs a spline's exact derivatives; a finished part "
            f"({type(spline).__name__}) is drawn 'shaded' only"
        )
    if samples is not None:
        _positive_int(samples, "samples")
    if view is not None:
        try:
            view = (float(view[0]), float(view[1]))
            if len(view) != 2 or not all(map(math.isfinite, view)):
                raise ValueError
        except (TypeError, ValueError, IndexError):
            raise ValueError(f"`view` must be (elevation, azimuth) in degrees, got {view!r}") from None
    if title is not None and not isinstance(title, str):
        raise TypeError(f"`title` must be a str or None, got {type(title).__name__}")

    fig = Figure(figsize=(width / dpi, height / dpi), dpi=dpi)
    FigureCanvasAgg(fig)
    if style != "shaded":
        fig.set_layout_engine("constrained")
    if part is not None:
        _draw_shaded_part(fig, part, title, view)
    elif style == "shaded":
        _draw_shaded(fig, spline, samples, bool(show_grid), title, view)
    else:
        _DRAW[style](fig, spline, samples, bool(show_grid), title)
    if footprint is not None:
        _draw_footprint(fig, footprint, spline if part is None else None)
    if path is not None:
        _write_png(fig, path, dpi)
    return fig


#: The most points of a footprint drawn (an even subsample beyond).
MAX_FOOTPRINT_POINTS = 20_000


def _draw_footprint(fig: Figure, footprint, spline) -> None:
    """An inset in the upper left corner: the points in plan view, and the spline grid's outline."""
    try:
        xs, ys = (np.asarray(a, dtype=float).ravel() for a in footprint)
    except (TypeError, ValueError):
        raise ValueError("`footprint` must be the points' (x, y) coordinates, two arrays of equal length") from None
    if xs.shape != ys.shape or xs.size == 0:
        raise ValueError(f"`footprint` must be two arrays of equal length, got {xs.shape} and {ys.shape}")
    step = max(1, xs.size // MAX_FOOTPRINT_POINTS)
    ax = fig.add_axes((0.02, 0.68, 0.26, 0.26))
    ax.scatter(xs[::step], ys[::step], s=0.3, c="#1f4e79", linewidths=0, alpha=0.6, rasterized=True)
    if spline is not None:
        x0, x1, y0, y1 = float(spline.x[0]), float(spline.x[-1]), float(spline.y[0]), float(spline.y[-1])
        ax.plot([x0, x1, x1, x0, x0], [y0, y0, y1, y1, y0], color="#c0392b", lw=0.8)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xticks([])
    ax.set_yticks([])
    ax.set_title(f"{xs.size:,} points", fontsize=7)


def _write_png(fig: Figure, path, dpi: float) -> None:
    """Write ``fig`` to ``path`` atomically (:func:`trispline_cad.outputs.atomic_output`)."""
    with atomic_output(path) as tmp, open(tmp, "wb") as handle:
        fig.savefig(handle, format="png", dpi=dpi)
