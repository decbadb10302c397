"""The evaluator: :class:`TriSpline` holds the node parameters and evaluates the C¹ surface.

The fitting functions of :mod:`trispline_core.fitting.functions` (``interpolate``,
``smooth``, ``fit``) return a ``TriSpline`` with a report; ``TriSpline(x, y, z, sx, sy,
sxy)`` builds one from node parameters directly, and ``TriSpline(x, y, z)`` is the
documented convenience for ``interpolate(x, y, z)[0]``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .._types import ArrayLike, Periodic
from .._validation import as_axis, as_float_array, as_values, check_scale
from ..scheme import patches as _patches
from ..scheme import ringing as _ringing
from . import kernels as _kernels

__all__ = ["TriSpline", "DERIVATIVES"]

DERIVATIVES = ((0, 0), (1, 0), (0, 1), (2, 0), (1, 1), (0, 2))


def _check_inside(name: str, q: np.ndarray, shape: tuple, nodes: np.ndarray) -> None:
    """ValueError naming the first point of ``q`` (flat, of ``shape``) outside the nodes; NaN passes."""
    outside = (q < nodes[0]) | (q > nodes[-1])
    if outside.any():
        p = int(np.flatnonzero(outside)[0])
        where = "[" + ", ".join(map(str, np.unravel_index(p, shape))) + "]" if shape else ""
        raise ValueError(
            f"`{name}` has a point outside the grid: {name}{where} = {float(q[p])!r} "
            f"is not in [{float(nodes[0])!r}, {float(nodes[-1])!r}]; pass "
            "extrapolate=True to use the nearest cell's patch"
        )


def _is_uniform(t: np.ndarray) -> bool:
    steps = np.diff(t)
    return bool(np.ptp(steps) <= 1e-12 * abs(steps.mean()))


class TriSpline:
    """C¹ piecewise-cubic spline on the diagonal triangulation of a rectangular grid.

    Every cell ``[x_i, x_{i+1}] × [y_j, y_{j+1}]`` is cut by its diagonal from
    ``(x_i, y_j)`` to ``(x_{i+1}, y_{j+1})`` into triangle I (above) and triangle II
    (below); each carries the cubic patch of Li & Wang (2001), written with the ten
    basis functions φ1 … φ10 of :mod:`trispline_core.scheme.basis` and fixed by the node
    values, ∂S/∂x, ∂S/∂y at its three vertices and the twist ∂²S/∂x∂y of the cell.

    This is the evaluator (scipy's ``BSpline`` to ``make_interp_spline``): it knows the
    node parameters, not how they were fitted.  Fit with
    :func:`~trispline_core.interpolate`, :func:`~trispline_core.smooth` or
    :func:`~trispline_core.fit`, which return the spline and a
    :class:`~trispline_core.FitReport`.

    Parameters
    ----------
    x : (m+1,) array_like
        Strictly increasing node abscissae; spacing may vary.  ``m >= 1``.
    y : (n+1,) array_like
        Strictly increasing node ordinates.  ``n >= 1``.
    z : (m+1, n+1) or (m+1, n+1, d) array_like
        Node values (scipy's ``RectBivariateSpline`` convention, ``z[i, j]`` at
        ``(x[i], y[j])``); a trailing axis makes the values vectors, and evaluation then
        returns the broadcast shape plus ``(d,)``.
    sx, sy, sxy : array_like of the shape of ``z``, optional
        The node parameters S10 = ∂S/∂x, S01 = ∂S/∂y and S11 (the twist).  The twist of cell
        ``(i, j)`` is ``sxy[i, j]``; twists on the last row and column belong to no cell.
        The patches are the paper's whatever the parameters; S is C¹ exactly when they
        satisfy conditions (5)–(7), as every fit's do.  **Convenience:** without them,
        ``TriSpline(x, y, z, **options)`` is ``interpolate(x, y, z, **options)[0]`` (the
        paper's recursion by default; ``boundary``, ``method``, ``order``, ``slopes``,
        ``periodic``, ``solver``, ``tol`` as for :func:`~trispline_core.interpolate`).
    periodic : (bool, bool), optional
        The closed directions of the surface (the last node row/column repeats the first;
        the CAD side then shares the seam's edges).  Default (False, False).

    Attributes
    ----------
    x, y, z, sx, sy, sxy : ndarray
        The grid and node parameters (float64); ``z, sx, sy, sxy`` are read-only (the
        evaluator keeps contiguous and packed copies of them): build a new spline to change them.
    periodic : (bool, bool)
    value_shape : tuple
        ``()`` for scalar values, ``(d,)`` for vector values.

    Examples
    --------
    >>> import numpy as np
    >>> from trispline_core import TriSpline
    >>> x = np.linspace(0, 1, 5); y = np.linspace(0, 2, 9)
    >>> z = x[:, None] ** 2 + x[:, None] * y[None, :]
    >>> s = TriSpline(x, y, z, boundary=lambda X, Y: (2 * X + Y, X, np.ones_like(X)))
    >>> round(float(s(0.3, 1.1)), 12)                    # 0.09 + 0.33: cubics are reproduced
    0.42
    >>> round(float(s(0.3, 1.1, nu=(1, 0))), 12)         # 2x + y
    1.7
    >>> t = TriSpline(s.x, s.y, s.z, s.sx, s.sy, s.sxy)  # the evaluator from parameters
    >>> bool(np.array_equal(t.grid(x, y), s.grid(x, y)))
    True
    """

    def __init__(
        self,
        x: ArrayLike,
        y: ArrayLike,
        z: ArrayLike,
        sx: ArrayLike | None = None,
        sy: ArrayLike | None = None,
        sxy: ArrayLike | None = None,
        *,
        periodic: Periodic = None,
        **fit_options: Any,
    ):
        given = [a is not None for a in (sx, sy, sxy)]
        if not any(given):
            for word in ("smoothing", "weights"):
                if word in fit_options:
                    raise TypeError(
                        f"TriSpline(x, y, z) interpolates and takes no `{word}`; use "
                        f"smooth(x, y, z, {word}=...) (it returns the spline and its report)"
                    )
            from ..fitting.functions import interpolate

            if periodic is not None:
                fit_options["periodic"] = periodic
            spline, _ = interpolate(x, y, z, **fit_options)
            self.__dict__.update(spline.__dict__)
            return
        if not all(given):
            missing = [n for n, g in zip(("sx", "sy", "sxy"), given) if not g]
            raise TypeError(
                f"give all three node parameters sx, sy, sxy (or none, to interpolate); {', '.join(missing)} missing"
            )
        if fit_options:
            raise TypeError(
                f"TriSpline(x, y, z, sx, sy, sxy) builds the evaluator from node parameters and takes "
                f"no fitting options (got {', '.join(sorted(fit_options))}); fit with "
                "trispline_core.interpolate() or smooth()"
            )
        x = as_axis(x, "x")
        y = as_axis(y, "y")
        z = as_values(z, "z", (x.size, y.size), trailing=True)
        check_scale(x, y, z)
        shape = z.shape
        self._set(
            x,
            y,
            z,
            as_values(sx, "sx", shape),
            as_values(sy, "sy", shape),
            as_values(sxy, "sxy", shape),
            _check_closed(periodic),
        )

    @classmethod
    def _trusted(cls, x, y, z, sx, sy, sxy, periodic=(False, False)) -> TriSpline:
        """The evaluator from parameters a fit has already validated (no copies, no checks)."""
        self = cls.__new__(cls)
        self._set(x, y, z, sx, sy, sxy, (bool(periodic[0]), bool(periodic[1])))
        return self

    def _set(self, x, y, z, sx, sy, sxy, periodic):
        for own in (z, sx, sy, sxy):  # the spline's own parameters (copies or a fit's output):
            own.flags.writeable = False  # read-only, so that no cache (_parts, _packed) goes stale
        self.x, self.y, self.z, self.sx, self.sy, self.sxy = x, y, z, sx, sy, sxy
        self.periodic = periodic
        self._init_lookup()

    def _init_lookup(self):
        self._uniform = (_is_uniform(self.x), _is_uniform(self.y))
        # contiguous (z, sx, sy, sxy) of each component for the compiled kernels
        self._parts = list(_components(self.z, self.sx, self.sy, self.sxy))
        self._packed_parts = None  # built by the first big scattered evaluation (_packed)

    def _packed(self) -> list:
        """Each component's node parameters packed per node, ``(m+1, n+1, 4)`` arrays of
        ``(z, sx, sy, sxy)``, built once by the first big scattered evaluation
        (:meth:`_pays_to_pack`): a point's cell
        then reads two contiguous runs of memory instead of eight scattered places (the
        same numbers, so the same results bit for bit).  It copies the parameters, which are
        read-only for that reason (:meth:`_set`)."""
        packed = getattr(self, "_packed_parts", None)
        if packed is None:
            packed = self._packed_parts = [_kernels.pack_parameters(*part) for part in self._parts]
        return packed

    def _pays_to_pack(self, points: int) -> bool:
        """Whether scattered evaluation at ``points`` points reads the packed parameters: once
        they exist, or when the call is big enough to repay packing them (a few ns per node;
        random cells on a grid beyond the caches save ~100 ns per point, measured on 2001²
        nodes).  Small calls on big grids keep to the separate arrays, without the copy."""
        return getattr(self, "_packed_parts", None) is not None or 16 * points >= self.x.size * self.y.size

    def __getstate__(self):
        state = dict(self.__dict__)
        state["_packed_parts"] = None  # a cache: rebuilt after unpickling, not stored
        return state

    def __setstate__(self, state):
        self.__dict__.update(state)
        for name in ("z", "sx", "sy", "sxy"):
            getattr(self, name).flags.writeable = False

    @property
    def value_shape(self) -> tuple:
        """``()`` for scalar values, ``(d,)`` for vector values (d components, e.g. 3 for points)."""
        return self.z.shape[2:]

    # ------------------------------------------------------------------ shape
    @property
    def cells(self) -> tuple[int, int]:
        """``(m, n)``: the number of cells along x and along y."""
        return self.x.size - 1, self.y.size - 1

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """``(x_min, x_max, y_min, y_max)`` of the grid."""
        return float(self.x[0]), float(self.x[-1]), float(self.y[0]), float(self.y[-1])

    def __repr__(self) -> str:
        m, n = self.cells
        x0, x1, y0, y1 = self.bounds
        values = f", values of {self.value_shape[0]} components" if self.value_shape else ""
        closed = f", periodic={self.periodic}" if any(self.periodic) else ""
        return (
            f"TriSpline({m}×{n} cells, {2 * m * n} triangles, x in [{x0:g}, {x1:g}], "
            f"y in [{y0:g}, {y1:g}]{values}{closed})"
        )

    # ------------------------------------------------------------------ evaluation
    def _points(self, xq, yq, extrapolate: bool):
        xq = as_float_array(xq, "xq")
        yq = as_float_array(yq, "yq")
        try:
            xq, yq = np.broadcast_arrays(xq, yq)
        except ValueError:
            raise ValueError(f"`xq` and `yq` must broadcast together; got shapes {xq.shape} and {yq.shape}") from None
        shape = xq.shape
        xf = np.ascontiguousarray(xq).ravel()
        yf = np.ascontiguousarray(yq).ravel()
        if not extrapolate:
            _check_inside("xq", xf, shape, self.x)
            _check_inside("yq", yf, shape, self.y)
        return xf, yf, shape

    @staticmethod
    def _check_nu(nu) -> tuple[int, int]:
        try:
            nu_t = tuple(int(a) for a in nu)
            if nu_t != tuple(nu):
                raise ValueError
        except (TypeError, ValueError):
            nu_t = None
        if nu_t not in DERIVATIVES:
            raise ValueError(f"unsupported `nu` {nu!r}; choose one of " + ", ".join(map(str, DERIVATIVES)))
        return nu_t

    def __call__(self, xq, yq, *, nu=(0, 0), extrapolate: bool = False) -> np.ndarray:
        """Values (or a derivative) of S at the points ``(xq, yq)``.

        Parameters
        ----------
        xq, yq : array_like
            Coordinates; they broadcast together like numpy arrays.
        nu : tuple of int, optional
            Derivative orders ``(in x, in y)``, one of ``(0, 0), (1, 0), (0, 1),
            (2, 0), (1, 1), (0, 2)``.  Second derivatives are piecewise (S is C¹):
            on an edge the triangle I side (``v >= u``) is used.
        extrapolate : bool, optional
            If False (default) a point outside the grid raises ValueError; if
            True the nearest cell's patch is used.

        Returns
        -------
        ndarray of the broadcast shape, plus :attr:`value_shape` (``(d,)``) for vector
        values.  NaN coordinates give NaN.
        """
        nu_t = self._check_nu(nu)
        xf, yf, shape = self._points(xq, yq, extrapolate)
        outs = []
        ux, uy = self._uniform
        if self._pays_to_pack(xf.size):
            for packed in self._packed():
                out = np.empty(xf.shape)
                _kernels.evaluate_packed(self.x, self.y, packed, xf, yf, nu_t[0], nu_t[1], ux, uy, out)
                outs.append(out.reshape(shape))
        else:
            for z, sx, sy, sxy in self._parts:
                out = np.empty(xf.shape)
                _kernels.evaluate(self.x, self.y, z, sx, sy, sxy, xf, yf, nu_t[0], nu_t[1], ux, uy, out)
                outs.append(out.reshape(shape))
        return outs[0] if not self.value_shape else np.stack(outs, axis=-1)

    def value_and_gradient(self, xq: ArrayLike, yq: ArrayLike, *, extrapolate: bool = False) -> np.ndarray:
        """``S, ∂S/∂x, ∂S/∂y`` in one pass, stacked: shape ``(3,) + broadcast shape``
        (plus :attr:`value_shape`)."""
        xf, yf, shape = self._points(xq, yq, extrapolate)
        outs = []
        ux, uy = self._uniform
        packed = self._packed() if self._pays_to_pack(xf.size) else [None] * len(self._parts)
        for p, (z, sx, sy, sxy) in zip(packed, self._parts):
            out = np.empty((3, xf.size))
            if p is not None:
                _kernels.evaluate_with_gradient_packed(self.x, self.y, p, xf, yf, ux, uy, out)
            else:
                _kernels.evaluate_with_gradient(self.x, self.y, z, sx, sy, sxy, xf, yf, ux, uy, out)
            outs.append(out.reshape((3,) + shape))
        return outs[0] if not self.value_shape else np.stack(outs, axis=-1)

    def grid(
        self, xq: ArrayLike, yq: ArrayLike, *, nu: tuple[int, int] = (0, 0), extrapolate: bool = False
    ) -> np.ndarray:
        """S on the tensor grid ``xq × yq`` (1-D each): shape ``(len(xq), len(yq))``.

        Like ``RectBivariateSpline.__call__(xq, yq, grid=True)``.
        """
        nu = self._check_nu(nu)
        xq = as_float_array(xq, "xq")
        yq = as_float_array(yq, "yq")
        if xq.ndim != 1 or yq.ndim != 1:
            raise ValueError(f"`xq` and `yq` must be 1-D for grid(); got shapes {xq.shape} and {yq.shape}")
        xq, yq = np.ascontiguousarray(xq), np.ascontiguousarray(yq)
        if not extrapolate:
            _check_inside("xq", xq, xq.shape, self.x)
            _check_inside("yq", yq, yq.shape, self.y)
        outs = []
        for z, sx, sy, sxy in self._parts:
            out = np.empty((xq.size, yq.size))
            _kernels.evaluate_grid(
                self.x, self.y, z, sx, sy, sxy, xq, yq, nu[0], nu[1], self._uniform[0], self._uniform[1], out
            )
            outs.append(out)
        return outs[0] if not self.value_shape else np.stack(outs, axis=-1)

    # ------------------------------------------------------------------ exact polynomials
    def _params(self):
        return self.x, self.y, self.z, self.sx, self.sy, self.sxy

    def _per_component(self, function) -> np.ndarray:
        """``function(x, y, z, sx, sy, sxy)`` of each component, stacked on a last axis (vectors)."""
        outs = [function(self.x, self.y, *part) for part in self._parts]
        return outs[0] if not self.value_shape else np.stack(outs, axis=-1)

    def bezier_ordinates(self) -> np.ndarray:
        """Bernstein–Bézier ordinates of every triangle's cubic, shape ``(m, n, 2, 10)``.

        ``[i, j, 0]`` is triangle I of cell ``(i, j)``, with nodes
        ``(i, j), (i, j+1), (i+1, j+1)``; ``[i, j, 1]`` is triangle II, with nodes
        ``(i, j), (i+1, j), (i+1, j+1)``.  Ordinate ``r`` is ``b_abc`` with
        ``(a, b, c) = BB_INDICES[r]`` the powers of the barycentric coordinates of
        those three nodes: ``S = Σ b_abc 3!/(a! b! c!) λ0^a λ1^b λ2^c``.  Since x and
        y are linear in the cell coordinates, these ordinates are exact.  Vector values
        add a last axis: ``(m, n, 2, 10, d)``.
        """
        return self._per_component(_patches.bezier_ordinates)

    def monomial_coefficients(self) -> np.ndarray:
        """Coefficients of ``P(s, t) = Σ c s^a t^b`` per triangle, shape ``(m, n, 2, 10)``.

        ``(s, t) = (u, v)`` on triangle I and ``(v, u)`` on triangle II; the powers
        are ``MONOMIAL_POWERS`` in order.  Vector values add a last axis.
        """
        return self._per_component(_patches.monomial_coefficients)

    def bicubic_control_points(self) -> np.ndarray:
        """Each triangle's cubic as a bicubic Bézier over its cell, ``(m, n, 2, 4, 4)``.

        ``[i, j, tri, p, q]`` is the z control point of ``B_p(u) B_q(v)``; the x, y
        control coordinates are ``x_i + h p / 3`` and ``y_j + k q / 3``.  This is
        what the CAD side turns into exact, trimmed OCC faces.  Vector values add a last
        axis, ``(m, n, 2, 4, 4, d)``: the control points themselves (the x, y above are
        then the parameter values u, v of the poles).
        """
        return self._per_component(_patches.bicubic_control_points)

    def overshoot(self, data: ArrayLike | None = None) -> float:
        """How far S leaves the range of ``data`` (default: the node values ``z``), as a
        fraction of that range (an upper bound).

        ``max(min(data) − min S, max S − max(data), 0) / ptp(data)``, where min S, max S
        are the extreme Bézier ordinates of :meth:`bezier_ordinates`, which bound the
        surface exactly (convex hull property); one compiled pass, no big arrays.  0 means
        S stays within the data's range.  Vector values: the worst component.  A fit's
        report carries it against the fitted data (``report.overshoot``).

        >>> import numpy as np
        >>> from trispline_core import TriSpline
        >>> x = np.linspace(0, 1, 9)
        >>> TriSpline(x, x, np.add.outer(x, x)).overshoot()          # a plane: S stays in range
        0.0
        """
        data = self.z if data is None else as_float_array(data, "data")
        if self.value_shape:  # vector values: the worst component
            return max(
                _ringing.overshoot(self.x, self.y, *part, data=data[..., r]) for r, part in enumerate(self._parts)
            )
        return _ringing.overshoot(*self._params(), data=data)

    def integral(self) -> float | np.ndarray:
        """Exact ∫∫ S dx dy over the grid (a cubic's integral over a triangle is its
        area times the mean of its ten Bézier ordinates); one per component for vector values."""
        area = 0.5 * np.outer(np.diff(self.x), np.diff(self.y))
        if self.value_shape:
            return np.array(
                [
                    float(np.sum(area * _patches.bezier_ordinates(self.x, self.y, *part).mean(axis=-1).sum(axis=-1)))
                    for part in self._parts
                ]
            )
        return float(np.sum(area * self.bezier_ordinates().mean(axis=-1).sum(axis=-1)))


def _components(z, sx, sy, sxy):
    """The contiguous ``(z, sx, sy, sxy)`` of each component (one for scalar values)."""
    if z.ndim == 2:
        yield z, sx, sy, sxy
        return
    for r in range(z.shape[2]):
        yield tuple(np.ascontiguousarray(a[..., r]) for a in (z, sx, sy, sxy))


def _check_closed(periodic) -> tuple[bool, bool]:
    if periodic is None:
        return (False, False)
    pair = (periodic, periodic) if isinstance(periodic, (bool, np.bool_)) else tuple(periodic)
    if len(pair) != 2 or not all(isinstance(p, (bool, np.bool_)) for p in pair):
        raise ValueError(f"`periodic` must be a pair of bools (closed along x, closed along y), got {periodic!r}")
    return bool(pair[0]), bool(pair[1])
