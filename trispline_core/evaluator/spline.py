"""The evaluator: :class:`TriSpline` (fitting entry point, evaluation, exact polynomials).

``TriSpline(x, y, z, method=...)`` delegates the fit: the recursion to
:func:`trispline_core.scheme.recursion.fit_recursion`, the global method to
:func:`trispline_core.fitting.global_fit.fit_global`; each validates its own options.
:meth:`TriSpline.from_parameters` builds the evaluator from ready node parameters.
"""

from __future__ import annotations

import numpy as np

from .._validation import as_axis, as_float_array, as_values, check_choice, check_fitted, check_scale
from ..fitting.global_fit import check_periodic, fit_global
from ..scheme import patches as _patches
from ..scheme import ringing as _ringing
from ..scheme.recursion import fit_recursion
from . import kernels as _kernels

__all__ = ["TriSpline", "METHODS", "DERIVATIVES"]

METHODS = ("recursion", "global")
DERIVATIVES = ((0, 0), (1, 0), (0, 1), (2, 0), (1, 1), (0, 2))

#: What only a global fit reports; None after a recursion fit or :meth:`TriSpline.from_parameters`.
_GLOBAL_REPORT = ("data", "residuals", "smoothing", "gcv", "slopes", "solver_info")


def _check_inside(name: str, q: np.ndarray, shape: tuple, nodes: np.ndarray) -> None:
    """ValueError naming the first point of ``q`` (flat, of ``shape``) outside the nodes; NaN passes."""
    outside = (q < nodes[0]) | (q > nodes[-1])
    if outside.any():
        p = int(np.flatnonzero(outside)[0])
        where = "[" + ", ".join(map(str, np.unravel_index(p, shape))) + "]" if shape else ""
        raise ValueError(f"`{name}` has a point outside the grid: {name}{where} = {float(q[p])!r} "
                         f"is not in [{float(nodes[0])!r}, {float(nodes[-1])!r}]; pass "
                         "extrapolate=True to use the nearest cell's patch")


def _is_uniform(t: np.ndarray) -> bool:
    steps = np.diff(t)
    return bool(np.ptp(steps) <= 1e-12 * abs(steps.mean()))


class TriSpline:
    """C¹ piecewise-cubic interpolant on the diagonal triangulation of a rectangular grid.

    Every cell ``[x_i, x_{i+1}] × [y_j, y_{j+1}]`` is cut by its diagonal from
    ``(x_i, y_j)`` to ``(x_{i+1}, y_{j+1})`` into triangle I (above) and triangle II
    (below); each carries the cubic patch of Li & Wang (2001), written with the
    ten basis functions φ1 … φ10.  The node parameters ∂S/∂x, ∂S/∂y and the twist
    ∂²S/∂x∂y follow from the paper's recursion, which needs boundary data on the
    bottom and left lines only, and make S globally C¹ without solving equations.

    Parameters
    ----------
    x : (m+1,) array_like
        Strictly increasing node abscissae; spacing may vary.  ``m >= 1``.
    y : (n+1,) array_like
        Strictly increasing node ordinates.  ``n >= 1``.
    z : (m+1, n+1) or (m+1, n+1, d) array_like
        Data, ``z[i, j] = f(x[i], y[j])`` (the convention of scipy's
        ``RectBivariateSpline``).  With a trailing axis the values are vectors
        (like scipy's ``make_interp_spline``): e.g. the x, y, z of a grid of 3-D
        points over parameters ``(x, y) = (u, v)`` from
        :func:`~trispline_core.grid_parameters`.  Every mode fits each component
        with the same operator (one factorisation on the direct path, one λ for
        all components with ``smoothing``, GCV summed over them), so the fit of
        ``z @ Q`` is the fit of ``z`` times ``Q`` for any matrix Q; evaluation
        returns the broadcast shape plus ``(d,)``.  ``boundary`` and ``slopes``
        arrays then carry the trailing axis too; ``weights`` stay one per node.
    boundary : 'auto', mapping or callable, optional
        The recursion's initial data.

        * a mapping with exactly the keys ``sx_bottom`` and ``sxy_bottom``
          (∂S/∂x and the twist on ``y = y[0]``, shape ``(m+1,)``) and ``sy_left``
          and ``sxy_left`` (∂S/∂y and the twist on ``x = x[0]``, shape ``(n+1,)``);
          the two twists at the corner must agree;
        * a callable ``(X, Y) -> (fx, fy, fxy)`` giving exact derivatives; it is
          called on the nodes of the bottom line and of the left line;
        * ``'auto'`` (default): estimated from the data by high-order 1-D splines
          near the two sides (see Notes).
    method : {'recursion', 'global'}, optional
        ``'recursion'``: the paper's scheme, exactly.  ``'global'``: the same
        patches and the same exact C¹ conditions (5)–(7), but the 3m + 3n + 2
        parameters they leave free are chosen all at once by minimising the
        energy E of Notes (one sparse KKT solve); stable on noisy data.  Needs
        ``m, n >= 2`` and ``boundary='auto'``.
    order : {'columns', 'rows'} or None, optional (method='recursion' only)
        Marching order of the recursion: column by column (left to right; the
        default, also for None) or row by row (bottom to top).  Both perform the
        same arithmetic and give identical numbers.  The global method takes no
        ``order`` (a ValueError says so).
    smoothing : None, float >= 0 or 'auto', optional (method='global' only)
        None: interpolate.  λ: minimise ``Σ w_ij (S(x_i, y_j) − z_ij)² + λ E(S)``
        over the same C¹ space, so node values move; E is measured in grid units
        (the mean cell is the unit square) and the weights are normalised to
        mean 1, so λ is a pure number: scaling x, y, z or the weights changes
        nothing but the scale.  λ = 0 is the interpolant.  ``'auto'``: λ by
        generalised cross-validation (see Notes).
    weights : (m+1, n+1) array_like, optional (method='global', smoothing only)
        Node weights >= 0 of the data term (None: all 1).  NaN in ``z`` marks a
        void: weight 0 there, and the surface fills it smoothly.  Both work with
        every smoothing solver (not when interpolating).
    periodic : (bool, bool), optional (method='global' only)
        Close the grid along x and/or y: the last node row (column) must repeat
        the first, as for scipy's ``CubicSpline(bc_type='periodic')``, and S is
        then C¹ across the seam ``x = x[0] ≡ x[-1]`` too (a tube, a ring).  Solved
        directly (within :data:`~trispline_core.DIRECT_MAX_NODES`).  On some uneven
        grids the closed C¹ conditions come near a resonance (the recursion's
        marginal stability) and the interpolant has no usable solution; the fit then
        raises and ``smoothing=1e-6`` (exactly C¹) fits instead.  Closed in
        both directions (a torus) the space interpolates on evenly spaced nodes,
        but on uneven ones its C¹ conditions leave m + n − 3 linear conditions on
        the node values themselves (measured as a rank deficit), so interpolation
        is refused there with the two ways out: evenly spaced parameters, or
        ``smoothing`` (e.g. 1e-6, a least-squares fit exactly C¹ across both seams).
    solver : {'auto', 'direct', 'iterative', 'local'}, optional (method='global' only)
        ``'direct'``: one sparse KKT factorisation (every option; size limits
        :data:`~trispline_core.DIRECT_MAX_NODES` and
        :data:`~trispline_core.DIRECT_SMOOTHING_MAX_NODES`).  ``'iterative'``: matrix-free conjugate gradients
        over the free side values of the march (interpolation, with or without
        ``slopes``; up to :data:`~trispline_core.ITERATIVE_MAX_NODES` = 2.1 M
        nodes).  ``'local'``: smoothing on evenly spaced nodes over the locally
        supported basis of :mod:`trispline_core.fitting.local_basis`, matrix-free, any
        size up to :data:`~trispline_core.LOCAL_MAX_NODES`.  ``'auto'``
        (default): smoothing on evenly spaced nodes without ``slopes`` uses
        ``'local'``; interpolation is iterative from
        :data:`~trispline_core.ITERATIVE_FROM` = 6 000 nodes on; else direct.
    tol : float, optional (method='global', iterative solver)
        Relative residual at which the conjugate gradients stop (default 1e-7).
    slopes : mapping, optional (method='global' only)
        Prescribed side derivatives, honoured exactly (to 1e-9) at the side's
        nodes: keys ``sx_left, sx_right, sx_bottom, sx_top, sy_left, sy_right,
        sy_bottom, sy_top`` (``sx`` = ∂S/∂x, ``sy`` = ∂S/∂y; left/right are
        ``x = x[0]``/``x[-1]``, bottom/top ``y = y[0]``/``y[-1]``); values are
        arrays of the side's node values or callables of the coordinate along the
        side (y for left/right, x for bottom/top), evaluated at its nodes.
        Between nodes the tangential derivative follows from z; the
        cross-boundary one (``sx`` on left/right, ``sy`` on bottom/top) is, on each
        side edge, a quadratic with the prescribed end values, and its middle is
        prescribed too (the target at the edge midpoint; node arrays are read there
        by the cubic spline through them), so a target that is a polynomial of
        degree <= 2 along the side (a plane or a cylinder as neighbour) is met along
        the whole seam, not only at the nodes; :meth:`seam_angles` reports the
        worst angle reached (scalar values; ``{}`` for vector values).  Where the C¹
        space cannot meet the midpoints (the direct solve then keeps the sides it can
        meet and falls back to the nodes on
        the others) the reason is a count: on the left and bottom sides conditions (6)
        and (5) at the side's nodes chain the edges, so the cross derivative there
        is a C¹ quadratic spline along the side with one parameter beyond its node
        values (the corner twist S11(0, 0), shared by both sides): a target that is
        one quadratic along the whole side is met, one that is not (or two sides
        whose targets ask different twists ∂²/∂x∂y at the lower-left corner) only
        at the nodes.  On the right and top sides every edge has its own cell
        twist.  The iterative solver (big grids) meets slopes at the nodes only.
        Two keys meeting at a
        corner must agree there; more values than free parameters, or values
        the C¹ space cannot meet, raise ValueError.  The iterative solver takes
        both derivatives on the left and bottom sides and one on the right and
        top (not ∂S/∂x and ∂S/∂y both at the top-right corner); other sets
        need ``solver='direct'`` (``'auto'`` falls back to it when the grid is
        small enough).  To meet a neighbour tangentially on a big grid, lay the
        grid out so that the shared sides are the left and bottom ones.

    Attributes
    ----------
    x, y, z : ndarray
        The validated grid and data (float64 copies).
    sx, sy, sxy : (m+1, n+1) ndarray
        Node parameters S10 = ∂S/∂x, S01 = ∂S/∂y and S11 (the twist).  The twist of
        cell ``(i, j)`` is ``sxy[i, j]``; twists on the last row and column belong to
        no cell and are the recursion's own values (they fix ``sy[m, :]`` and
        ``sx[:, n]``).
    method : str
        ``'recursion'``, ``'global'``, or ``'parameters'`` (:meth:`from_parameters`).
    order : str or None
        The recursion's marching order; None for the global method and
        :meth:`from_parameters`.
    periodic : (bool, bool)
        The closed directions ((False, False) unless ``periodic`` was given).
    value_shape : tuple
        ``()`` for scalar data, ``(d,)`` for vector data.
    boundary : dict of ndarray
        The boundary data actually used (method='global' and
        :meth:`from_parameters`: the parameters' values on the bottom and left
        lines, in the same four keys).

    The following attributes always exist; they are None after a recursion fit
    and after :meth:`from_parameters`, and carry the global fit's report after
    ``method='global'``:

    data : (m+1, n+1) ndarray or None
        The original z (``z`` holds the fitted node values).
    residuals : (m+1, n+1) ndarray or None
        ``data − z`` (zero when interpolating).
    smoothing : float or None
        The λ used (None when interpolating, 0.0 for ``smoothing=0``).
    gcv : float or None
        The GCV score at the chosen λ for ``smoothing='auto'``, else None.
    slopes : dict of ndarray or None
        The prescribed node values actually used (empty without ``slopes``).
    solver_info : SolverInfo or None
        What the solver did: solver, iterations, residual, tolerance, free
        parameters, seconds (:class:`~trispline_core.SolverInfo`).

    Notes
    -----
    The recursion (theorem of the paper), for i = 1…m, j = 1…n::

        S11(i,j) = 3 (f_ij − f_{i−1,j} + f_{i−1,j−1} − f_{i,j−1}) / (h_i k_j)
                   − S11(i−1,j−1) − ½ S11(i,j−1) − ½ S11(i−1,j)
        S01(i,j) = S01(i−1,j) + ½ h_i [S11(i,j) + S11(i−1,j)]
        S10(i,j) = S10(i,j−1) + ½ k_j [S11(i,j) + S11(i,j−1)]

    With exact boundary data the interpolant reproduces every polynomial of
    total degree ≤ 3 and converges at third order.  The recursion is only
    marginally stable (its characteristic polynomial ``1 + a/2 + b/2 + ab``
    vanishes on the unit torus): errors in the boundary data and noise in ``z``
    are carried across the grid without decay.  Use it on smooth data: a
    recursion fit whose surface overshoots the data range by more than
    ``RINGING_THRESHOLD`` (5 %, :meth:`overshoot`) issues
    :class:`~trispline_core.RecursionRingingWarning`, which names the remedy,
    ``method="global", smoothing="auto"``.

    **Global method.**  The unknowns are z, S10, S01 at the nodes; the cell
    twists follow from (7), and (5), (6) are kept as linear constraints.  The
    energy, integrated exactly triangle by triangle, is ::

        E(S) = Σ_T ∫∫_T |D³S|² dA + β Σ_e (1/ℓ_e) ∫_e |[D²S]|² ds,   β = 1,

    ``|D³S|² = Sxxx² + 3 Sxxy² + 3 Sxyy² + Syyy²`` (constant per triangle), e over
    the interior vertical, horizontal and diagonal edges, ``[D²S]`` the jump of the
    Hessian (on a C¹ spline ``[S_nn] n nᵀ``).  E = 0 exactly for one global
    quadratic, so planes and quadratics are reproduced by every mode (the
    least-squares quadratic of the data is split off first, which keeps this
    exact to rounding); E is positive definite on the constraint set when
    ``m, n >= 2``.  The KKT system ``[[H, Aᵀ], [A, 0]]`` (about 4N unknowns, 5N
    with smoothing) is put in nested-dissection order of the grid
    (:mod:`trispline_core.fitting.ordering`) and factorised by SuperLU; its time
    grows like N^1.5 (``benchmarks/bench_direct.py`` measures it).  It is
    refused above ``DIRECT_MAX_NODES`` (161 000 nodes;
    ``DIRECT_SMOOTHING_MAX_NODES`` = 91 000 with smoothing).
    On this path ``smoothing='auto'`` costs about 20 such factorisations and
    is refused above ``AUTO_MAX_NODES`` (12 000); evenly spaced grids smooth
    with the local solver instead (below).

    From ``ITERATIVE_FROM`` (6 000) nodes on, ``solver='auto'`` interpolates with
    the matrix-free solver of :mod:`trispline_core.fitting.cg` instead (when the cells are near
    square, aspect ratio <= ``ASPECT_ITERATIVE`` = 1.5, or the grid is beyond
    the direct limit; and falling back to the direct solve if it does not
    converge): the parameters are the
    paper's march from the 3m + 3n + 2 free side values (so every iterate is
    exactly C¹ and interpolating), and the same energy is minimised over those
    values by preconditioned conjugate gradients (stopping at relative residual
    ``tol``, default 1e-7).  Each iteration costs O(N) and their number barely
    grows with the grid, so the cost grows like N
    (``benchmarks/bench_noisy.py --iterative`` measures it).  ``slopes`` change
    the march's seeds and rules, not its cost (see
    :mod:`trispline_core.fitting.seeds`); it does not
    take ``smoothing`` (a ValueError says so).  ``s.solver_info`` reports the
    solver, iterations, residual and time.
    The last row and column of twists belong to no cell and are filled by (5)
    and (6) extended, ``S11(m,j) = 2 (S01(m,j) − S01(m−1,j)) / h_m − S11(m−1,j)``,
    ``S11(i,n) = 2 (S10(i,n) − S10(i,n−1)) / k_n − S11(i,n−1)`` (corner: the mean
    of both), exact for cubics.

    **Smoothing on evenly spaced grids** (``solver='local'``, the default
    there): every C¹ spline of the space is a combination of locally supported
    elements (:mod:`trispline_core.fitting.local_basis`: the biquadratic B-spline
    control points, with a twelfth of the mixed difference added to the node
    values so that (5)–(7) hold exactly).  The fit minimises the objective
    over the node elements (a subspace of codimension 2m + 2n + 1 that leaves
    out the side elements and ridges) by conjugate gradients preconditioned
    with the DCT of the interior operator and a coarse-grid correction
    (:mod:`trispline_core.fitting.smoothing`); cost grows like N
    (``benchmarks/bench_measured.py`` measures it against csaps).
    ``smoothing='auto'`` there minimises GCV(λ) = N ‖z − ẑ‖² / (N − tr M_λ)²
    of the Fourier model of the same operator on Hann-windowed data (a few
    FFTs per λ), over a range that extends until the optimum is inside it; on
    the direct path (uneven grids) it uses the exact operator, one
    factorisation per λ, with tr M_λ exact up to 300 nodes and a 24-probe
    Hutchinson estimate above.  GCV's λ grows as the grid is refined (the
    energy is in grid units).

    The ``'auto'`` boundary estimate differentiates, at the nodes, the
    interpolating spline of degree ``min(5, nodes − 1)`` (scipy's default knots) along the
    bottom and left lines; the normal derivative is that of the same kind of
    spline through the first ``min(8, nodes)`` rows (columns), and the twist is
    its derivative along the line.

    References
    ----------
    Li Xuanping, Wang Suming, "Interpolation spline function over triangles
    with C¹ continuity", J. Air Force Engineering University (Natural
    Science), 2001(4): 86–88.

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
    """

    def __init__(self, x, y, z, *, boundary="auto", method: str = "recursion",
                 order: str | None = None, smoothing=None, slopes=None, solver: str = "auto",
                 tol: float | None = None, weights=None, periodic=None):
        self.x = as_axis(x, "x")
        self.y = as_axis(y, "y")
        self.method = check_choice(method, "method", METHODS)
        voids = ("allow" if self.method == "global" else
                 "NaN marks a void: the recursion needs every node; method='global', smoothing='auto' "
                 "fills voids")
        self.z = as_values(z, "z", (self.x.size, self.y.size), voids, trailing=True)
        check_scale(self.x, self.y, self.z)
        for name in _GLOBAL_REPORT:
            setattr(self, name, None)
        self.periodic = (False, False)
        if self.method == "recursion":
            self._fit_recursion(boundary, order, smoothing=smoothing, slopes=slopes, tol=tol,
                                solver=None if solver == "auto" else solver, weights=weights,
                                periodic=periodic)
        else:
            if order is not None:
                raise ValueError(f"`order` is the recursion's marching order; method='global' takes "
                                 f"none (got order={order!r})")
            self._fit_global(boundary, smoothing, slopes, solver, tol, weights, periodic)
        self._init_lookup()

    def _fit_recursion(self, boundary, order, **global_only):
        """The paper's recursion (:mod:`trispline_core.scheme.recursion`): sets sx, sy, sxy
        (vector values: the same recursion for each component)."""
        for name, value in global_only.items():
            if value is not None:
                raise ValueError(f"`{name}` needs method='global'; the recursion "
                                 "interpolates and takes its slopes from `boundary`")
        if self.z.ndim == 2:
            self.order, self.boundary, self.sx, self.sy, self.sxy = fit_recursion(
                self.x, self.y, self.z, boundary=boundary, order=order)
        else:
            dims = self.z.shape[2]
            fits = [fit_recursion(self.x, self.y, np.ascontiguousarray(self.z[..., r]),
                                  boundary=_component_boundary(boundary, r, dims), order=order)
                    for r in range(dims)]
            self.order = fits[0][0]
            self.boundary = {key: np.stack([f[1][key] for f in fits], axis=-1) for key in fits[0][1]}
            self.sx, self.sy, self.sxy = (np.stack([f[a] for f in fits], axis=-1) for a in (2, 3, 4))
        check_fitted(self.x, self.y, self.z, self.sx, self.sy, self.sxy)
        for z, sx, sy, sxy in _components(self.z, self.sx, self.sy, self.sxy):
            _ringing.warn_if_ringing(self.x, self.y, z, sx, sy, sxy, stacklevel=3)

    def _fit_global(self, boundary, smoothing, slopes, solver, tol, weights, periodic):
        """The global method (:mod:`trispline_core.fitting.global_fit`): sets z, sx, sy, sxy and its report."""
        fit = fit_global(self.x, self.y, self.z, smoothing=smoothing, slopes=slopes, boundary=boundary,
                         solver=solver, tol=tol, weights=weights,
                         periodic=(False, False) if periodic is None else periodic)
        if periodic is not None:
            self.periodic = check_periodic(periodic, self.x, self.y)
        self._slopes_given = dict(slopes) if isinstance(slopes, dict) else None
        check_fitted(self.x, self.y, fit.z, fit.sx, fit.sy, fit.sxy)
        self.order = None
        self.solver_info = fit.solver_info
        self.data = self.z
        self.z, self.sx, self.sy, self.sxy = fit.z, fit.sx, fit.sy, fit.sxy
        self.smoothing = fit.smoothing
        self.gcv = fit.gcv
        self.residuals = self.data - self.z
        self.slopes = fit.slopes
        self.boundary = self._boundary_of_parameters()

    def _boundary_of_parameters(self) -> dict:
        return dict(sx_bottom=self.sx[:, 0].copy(), sxy_bottom=self.sxy[:, 0].copy(),
                    sy_left=self.sy[0, :].copy(), sxy_left=self.sxy[0, :].copy())

    @classmethod
    def from_parameters(cls, x, y, z, sx, sy, sxy) -> "TriSpline":
        """A spline from ready node parameters (no fitting; the evaluator alone).

        Parameters
        ----------
        x : (m+1,) array_like
            Strictly increasing node abscissae.
        y : (n+1,) array_like
            Strictly increasing node ordinates.
        z, sx, sy, sxy : (m+1, n+1) array_like
            Node values, ∂S/∂x, ∂S/∂y and twists; the twist of cell ``(i, j)`` is
            ``sxy[i, j]`` (the last row and column belong to no cell and are kept
            as given).

        Notes
        -----
        The patches are those of the paper whatever the parameters; the result is
        C¹ exactly when they satisfy conditions (5)–(7) (as the output of any
        fit does).  Use this to rebuild a spline from stored parameters or to
        study what other parameters do (``preview.c0_twin``).

        Examples
        --------
        >>> import numpy as np
        >>> from trispline_core import TriSpline
        >>> x = np.linspace(0, 1, 4); y = np.linspace(0, 1, 5)
        >>> s = TriSpline(x, y, np.add.outer(x, 2 * y))
        >>> t = TriSpline.from_parameters(s.x, s.y, s.z, s.sx, s.sy, s.sxy)
        >>> bool(np.array_equal(t.grid(x, y), s.grid(x, y)))
        True
        """
        self = cls.__new__(cls)
        self.x = as_axis(x, "x")
        self.y = as_axis(y, "y")
        self.z = as_values(z, "z", (self.x.size, self.y.size), trailing=True)
        shape = self.z.shape
        check_scale(self.x, self.y, self.z)
        self.sx = as_values(sx, "sx", shape)
        self.sy = as_values(sy, "sy", shape)
        self.sxy = as_values(sxy, "sxy", shape)
        self.method = "parameters"
        self.order = None
        self.periodic = (False, False)
        for name in _GLOBAL_REPORT:
            setattr(self, name, None)
        self.boundary = self._boundary_of_parameters()
        self._init_lookup()
        return self

    def _init_lookup(self):
        self._uniform = (_is_uniform(self.x), _is_uniform(self.y))
        # contiguous (z, sx, sy, sxy) of each component for the compiled kernels
        self._parts = list(_components(self.z, self.sx, self.sy, self.sxy))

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
        return (f"TriSpline({m}×{n} cells, {2 * m * n} triangles, x in [{x0:g}, {x1:g}], "
                f"y in [{y0:g}, {y1:g}]{values}, method={self.method!r}{closed})")

    # ------------------------------------------------------------------ evaluation
    def _points(self, xq, yq, extrapolate: bool):
        xq = as_float_array(xq, "xq")
        yq = as_float_array(yq, "yq")
        try:
            xq, yq = np.broadcast_arrays(xq, yq)
        except ValueError:
            raise ValueError(f"`xq` and `yq` must broadcast together; got shapes "
                             f"{xq.shape} and {yq.shape}") from None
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
            raise ValueError(f"unsupported `nu` {nu!r}; choose one of "
                             + ", ".join(map(str, DERIVATIVES)))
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
        for z, sx, sy, sxy in self._parts:
            out = np.empty(xf.shape)
            _kernels.evaluate(self.x, self.y, z, sx, sy, sxy, xf, yf,
                              nu_t[0], nu_t[1], self._uniform[0], self._uniform[1], out)
            outs.append(out.reshape(shape))
        return outs[0] if not self.value_shape else np.stack(outs, axis=-1)

    def value_and_gradient(self, xq, yq, *, extrapolate: bool = False) -> np.ndarray:
        """``S, ∂S/∂x, ∂S/∂y`` in one pass, stacked: shape ``(3,) + broadcast shape``
        (plus :attr:`value_shape`)."""
        xf, yf, shape = self._points(xq, yq, extrapolate)
        outs = []
        for z, sx, sy, sxy in self._parts:
            out = np.empty((3, xf.size))
            _kernels.evaluate_with_gradient(self.x, self.y, z, sx, sy, sxy,
                                            xf, yf, self._uniform[0], self._uniform[1], out)
            outs.append(out.reshape((3,) + shape))
        return outs[0] if not self.value_shape else np.stack(outs, axis=-1)

    def grid(self, xq, yq, *, nu=(0, 0), extrapolate: bool = False) -> np.ndarray:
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
            _kernels.evaluate_grid(self.x, self.y, z, sx, sy, sxy, xq, yq,
                                   nu[0], nu[1], self._uniform[0], self._uniform[1], out)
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

    def overshoot(self) -> float:
        """How far S leaves the range of the data, as a fraction of that range (an upper bound).

        ``max(min(data) − min S, max S − max(data), 0) / ptp(data)``, where the data
        are ``z`` (``data`` after a smoothing fit) and min S, max S are the extreme
        Bézier ordinates of :meth:`bezier_ordinates`, which bound the surface
        exactly (convex hull property); one compiled pass, no big arrays.  0 means
        S stays within the data's range.  A recursion fit warns
        (:class:`~trispline_core.RecursionRingingWarning`) above
        :data:`trispline_core.scheme.ringing.RINGING_THRESHOLD` (0.05).

        >>> import numpy as np
        >>> from trispline_core import TriSpline
        >>> x = np.linspace(0, 1, 9)
        >>> TriSpline(x, x, np.add.outer(x, x)).overshoot()          # a plane: S stays in range
        0.0
        """
        data = self.z if self.data is None else self.data
        if self.value_shape:           # vector values: the worst component
            return max(_ringing.overshoot(self.x, self.y, *part, data=data[..., r])
                       for r, part in enumerate(self._parts))
        return _ringing.overshoot(*self._params(), data=data)

    def seam_angles(self, samples: int = 16) -> dict:
        """Worst angle (radians) along each side with prescribed ``slopes`` between the
        surface's normal and the normal the slopes ask for, nodes and in between.

        The asked-for normal is ``(−Tx, −Ty, 1)`` with the prescribed derivatives where
        ``slopes`` give them and the surface's own otherwise (a neighbour sharing the side's
        heights); between nodes a prescribed array is read by the cubic spline through its
        node values.  ``samples`` points per edge.  Empty without ``slopes``.

        >>> import numpy as np
        >>> from trispline_core import TriSpline
        >>> x = np.linspace(0, 1, 7); y = np.linspace(0, 1, 6)
        >>> z = np.sin(np.pi * x)[:, None] ** 2 * y[None, :] ** 2       # flat (z = 0) at y = 0
        >>> s = TriSpline(x, y, z, method="global", slopes=dict(sy_bottom=np.zeros(7)))
        >>> bool(s.seam_angles()["bottom"] < 1e-9)                    # tangent along the whole side
        True
        """
        from ..fitting.global_fit import slope_functions
        if not self.slopes or self.value_shape:
            return {}
        given = getattr(self, "_slopes_given", None) or {}
        # the user's callables as they are; node arrays read by the cubic through them
        targets = slope_functions(self.x, self.y, {k: given.get(k, v) if callable(given.get(k)) else v
                                                   for k, v in self.slopes.items()})
        out = {}
        for side in ("left", "right", "bottom", "top"):
            keys = [k for k in targets if k.endswith("_" + side)]
            if not keys:
                continue
            along = self.y if side in ("left", "right") else self.x
            t = np.concatenate([np.linspace(a, b, samples, endpoint=False) for a, b in zip(along[:-1], along[1:])]
                               + [along[-1:]])
            fixed = {"left": self.x[0], "right": self.x[-1], "bottom": self.y[0], "top": self.y[-1]}[side]
            xq, yq = (np.full_like(t, fixed), t) if side in ("left", "right") else (t, np.full_like(t, fixed))
            _, sx, sy = self.value_and_gradient(xq, yq)
            tx = targets[f"sx_{side}"](t) if f"sx_{side}" in targets else sx
            ty = targets[f"sy_{side}"](t) if f"sy_{side}" in targets else sy
            ns = np.stack([-sx, -sy, np.ones_like(sx)], axis=-1)
            nt = np.stack(np.broadcast_arrays(-np.asarray(tx, float), -np.asarray(ty, float), 1.0), axis=-1)
            # arctan2 of |ns × nt| and ns · nt: accurate for tiny angles too
            cos = np.sum(ns * nt, axis=-1)
            sin = np.linalg.norm(np.cross(ns, nt), axis=-1)
            out[side] = float(np.arctan2(sin, cos).max())
        return out

    def integral(self):
        """Exact ∫∫ S dx dy over the grid (a cubic's integral over a triangle is its
        area times the mean of its ten Bézier ordinates); one per component for vector values."""
        area = 0.5 * np.outer(np.diff(self.x), np.diff(self.y))
        if self.value_shape:
            return np.array([float(np.sum(area * _patches.bezier_ordinates(self.x, self.y, *part)
                                          .mean(axis=-1).sum(axis=-1))) for part in self._parts])
        return float(np.sum(area * self.bezier_ordinates().mean(axis=-1).sum(axis=-1)))


def _components(z, sx, sy, sxy):
    """The contiguous ``(z, sx, sy, sxy)`` of each component (one for scalar values)."""
    if z.ndim == 2:
        yield z, sx, sy, sxy
        return
    for r in range(z.shape[2]):
        yield tuple(np.ascontiguousarray(a[..., r]) for a in (z, sx, sy, sxy))


def _component_boundary(boundary, r: int, dims: int):
    """The recursion's ``boundary`` for component ``r`` of vector values: mapping values and
    callable results carry a trailing axis of length ``dims``."""
    if isinstance(boundary, str) or boundary is None:
        return boundary
    if callable(boundary):
        def pick(X, Y):
            out = boundary(X, Y)
            try:
                parts = [np.asarray(a, dtype=float) for a in out]
            except (TypeError, ValueError):
                parts = []
            shape = np.shape(X) + (dims,)
            if len(parts) != 3 or any(p.shape != shape for p in parts):
                raise ValueError(f"for vector values the `boundary` callable must return (fx, fy, fxy), each of "
                                 f"shape {shape} (the points' shape plus {dims} components)")
            return tuple(p[..., r] for p in parts)
        return pick
    try:
        return {key: np.asarray(value, dtype=float)[..., r] for key, value in boundary.items()}
    except (AttributeError, TypeError, IndexError):
        raise ValueError(f"for vector values each `boundary` array needs a last axis of length {dims}, "
                         "e.g. sx_bottom of shape (m+1, d)") from None
